// The cross-check values of docs/dynamics-model.md ("Cross-check values"), reproduced to 1e-3
// relative through the closed forms and through the simulator.
#include "dynamics/model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "dynamics/simulator.h"
#include "dynamics/steady_state.h"

namespace trowel::dynamics {
namespace {

constexpr double kDeg = kPi / 180.0;

// |actual/expected − 1| ≤ 1e-3.
void ExpectRelative(double actual, double expected, const char* what) {
  EXPECT_NEAR(actual / expected, 1.0, 1e-3) << what << ": " << actual << " vs " << expected;
}

DiscCommand Tilts(double theta1_deg, double theta2_deg) {
  return {theta1_deg * kDeg, theta2_deg * kDeg, kPi, -kPi};
}

// The paper's runs: 10 s at a 0.01 s step from rest.
std::vector<Sample> PaperRun(const DiscCommand& command) {
  return Simulate(Machine{}, State{}, {{command, 10.0}}, {});
}

TEST(ModelCrossCheck, SinkTiltLimitAndAdhesion) {
  const Machine m;
  ExpectRelative(UntiltedSink(m, m.mortar.stiffness_n_per_m3), 0.0202768, "delta0");
  ExpectRelative(MaxModelTilt(m, m.mortar.stiffness_n_per_m3) / kDeg, 5.0405, "theta_max deg");
  // Shown to three significant digits only: 0.0025464 rounds to 0.00255.
  EXPECT_NEAR(AdhesionForce(m), 0.00255, 0.000005);
}

TEST(ModelCrossCheck, StraightLine) {
  const Machine m;
  const DiscCommand line = Tilts(3.0, -3.0);
  ExpectRelative(SaturationSpeed(m, line.theta1_rad, line.omega1_radps), 0.86650, "v_s (P18)");
  ExpectRelative(TimeConstantsOf(m, line).surge_s, 0.7306, "tau_u");

  const auto samples = PaperRun(line);
  ASSERT_EQ(samples.size(), 1001u);
  EXPECT_NEAR(samples.back().t_s, 10.0, 1e-12);
  ExpectRelative(samples.back().state.u_mps, 0.86650, "simulated u(10 s)");
  EXPECT_NEAR(samples.back().state.omega_radps, 0.0, 1e-12);
  EXPECT_NEAR(samples.back().state.w_mps, 0.0, 1e-12);
  EXPECT_NEAR(samples.back().state.y_m, 0.0, 1e-12);

  // The 98 % crossing, interpolated between samples. The page shows it as 2.85 s (two digits),
  // so the crossing must lie in [2.85, 2.86); it must also agree with a first-order lag,
  // τ_u·ln 50, to 1e-3.
  const double target = 0.98 * samples.back().state.u_mps;
  double crossing = -1.0;
  for (size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].state.u_mps > target) {
      const double u0 = samples[i - 1].state.u_mps, u1 = samples[i].state.u_mps;
      crossing =
          samples[i - 1].t_s + (target - u0) / (u1 - u0) * (samples[i].t_s - samples[i - 1].t_s);
      break;
    }
  }
  EXPECT_GE(crossing, 2.85);
  EXPECT_LT(crossing, 2.86);
  ExpectRelative(crossing, TimeConstantsOf(m, line).surge_s * std::log(50.0), "98 % rise time");
}

TEST(ModelCrossCheck, RotationInPlace) {
  const Machine m;
  const DiscCommand rotate = Tilts(3.0, 3.0);
  ExpectRelative(SteadyStateOf(m, rotate).omega_radps, -1.9256, "steady Omega");
  EXPECT_EQ(SteadyStateOf(m, rotate).primitive, Primitive::kRotate);
  const auto samples = PaperRun(rotate);
  ExpectRelative(samples.back().state.omega_radps, -1.9254, "simulated Omega(10 s)");
  EXPECT_NEAR(samples.back().state.u_mps, 0.0, 1e-12);
  EXPECT_NEAR(std::hypot(samples.back().state.x_m, samples.back().state.y_m), 0.0, 1e-12);
}

TEST(ModelCrossCheck, Arc) {
  const Machine m;
  const DiscCommand arc = Tilts(-1.5, -3.0);
  const SteadyMotion steady = SteadyStateOf(m, arc);
  EXPECT_EQ(steady.primitive, Primitive::kArc);
  ExpectRelative(steady.u_mps, 0.2509, "steady u");
  ExpectRelative(steady.omega_radps, 1.3680, "steady Omega");

  const State end = PaperRun(arc).back().state;
  ExpectRelative(end.u_mps, 0.1547, "simulated u");
  ExpectRelative(end.w_mps, -0.1158, "simulated w");
  ExpectRelative(end.omega_radps, 1.1207, "simulated Omega");
  ExpectRelative(std::hypot(end.u_mps, end.w_mps) / end.omega_radps, 0.1724, "path radius");
}

// The simulator must be the model's steady state when lateral slip vanishes: on a line the two
// agree, and the spin torques of equal tilts cancel (the paper's T_m = 0).
TEST(Model, EqualTiltMagnitudesCancelSpinTorque) {
  const Machine m;
  for (double deg : {0.5, 1.0, 2.0, 3.0, 3.5}) {
    const auto discs = ContactsOf(m, MortarFitOf(m), Tilts(deg, -deg));
    EXPECT_NEAR(discs[0].spin_torque_n_m + discs[1].spin_torque_n_m, 0.0, 1e-9) << deg;
    EXPECT_GT(std::fabs(discs[0].spin_torque_n_m), 1.0);
  }
  // Unequal tilts leave a net torque, which the simulator keeps.
  const auto unequal = ContactsOf(m, MortarFitOf(m), Tilts(-1.5, -3.0));
  EXPECT_GT(std::fabs(unequal[0].spin_torque_n_m + unequal[1].spin_torque_n_m), 1.0);
}

TEST(Model, PartialSlipAddsTangentialDrive) {
  Machine m;
  m.mortar.stick_ratio = 0.5;
  const auto discs = ContactsOf(m, MortarFitOf(m), Tilts(2.0, -2.0));
  const auto full = ContactsOf(Machine{}, MortarFitOf(Machine{}), Tilts(2.0, -2.0));
  EXPECT_GT(discs[0].drive_n, full[0].drive_n);
  // A flat disc does not drive, whatever the stick ratio.
  const auto flat = ContactsOf(m, MortarFitOf(m), Tilts(0.0, 0.0));
  EXPECT_EQ(flat[0].drive_n, 0.0);
  EXPECT_EQ(flat[1].drive_n, 0.0);
}

}  // namespace
}  // namespace trowel::dynamics
