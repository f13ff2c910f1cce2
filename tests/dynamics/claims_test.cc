// The seed paper's five claims (abstract and conclusion of Zhang, Cai, Xiao 2023) as property
// tests of the model, over ranges of tilt and disc speed, measured through the simulator.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dynamics/simulator.h"
#include "dynamics/steady_state.h"

namespace trowel::dynamics {
namespace {

constexpr double kDeg = kPi / 180.0;

// State after holding a command long enough to saturate (40 s: over 25 of the slowest time
// constant here, 1.5 s at twice the paper's disc speed).
State Saturated(const DiscCommand& c) { return Propagate(Machine{}, State{}, c, 40.0); }

DiscCommand At(double theta1_rad, double theta2_rad, double spin_radps) {
  return {theta1_rad, theta2_rad, spin_radps, -spin_radps};
}

std::vector<double> TiltsDeg() {
  std::vector<double> tilts;
  for (double d = 0.25; d <= 3.5 + 1e-9; d += 0.25) tilts.push_back(d);
  return tilts;
}

// Claim 1: line saturation speed rises with tilt, linearly to first order. With the tilted sink
// of (P7) the speed per unit tilt grows slightly with tilt: test that shape.
TEST(PaperClaims, LineSpeedRisesWithTilt) {
  for (double spin : {0.5 * kPi, kPi, 1.5 * kPi}) {
    double previous_speed = 0.0, previous_slope = 0.0, first_slope = 0.0;
    for (double deg : TiltsDeg()) {
      const double th = deg * kDeg;
      const State s = Saturated(At(th, -th, spin));
      EXPECT_NEAR(s.u_mps, SaturationSpeed(Machine{}, th, spin), 1e-6 * s.u_mps) << deg;
      EXPECT_NEAR(s.omega_radps, 0.0, 1e-12);
      const double slope = s.u_mps / th;
      EXPECT_GT(s.u_mps, previous_speed) << deg;
      EXPECT_GT(slope, previous_slope) << "speed per tilt must grow with tilt, at " << deg;
      if (first_slope == 0.0) first_slope = slope;
      // Still close to linear: within 40 % of the small-tilt slope up to the push-rod limit.
      EXPECT_LT(slope / first_slope, 1.4) << deg;
      previous_speed = s.u_mps;
      previous_slope = slope;
    }
  }
}

// Claim 2: line saturation speed is proportional to disc speed at fixed tilt.
TEST(PaperClaims, LineSpeedProportionalToDiscSpeed) {
  for (double deg : {1.0, 2.0, 3.0}) {
    const double th = deg * kDeg;
    const double reference = Saturated(At(th, -th, kPi)).u_mps;
    for (double scale : {0.25, 0.5, 0.75, 1.25, 1.5, 2.0}) {
      const double speed = Saturated(At(th, -th, scale * kPi)).u_mps;
      EXPECT_NEAR(speed / reference, scale, 1e-6 * scale) << deg << " deg, x" << scale;
    }
  }
}

// Claim 3: rotation saturation angular speed rises with tilt (|Ω| = v_s/L, same shape as claim 1).
TEST(PaperClaims, RotationRateRisesWithTilt) {
  double previous = 0.0;
  for (double deg : TiltsDeg()) {
    const double th = deg * kDeg;
    const State s = Saturated(At(th, th, kPi));
    EXPECT_NEAR(s.u_mps, 0.0, 1e-12);
    EXPECT_NEAR(std::fabs(s.omega_radps), SaturationSpeed(Machine{}, th, kPi) / 0.45,
                1e-4 * std::fabs(s.omega_radps))
        << deg;
    EXPECT_GT(std::fabs(s.omega_radps), previous) << deg;
    previous = std::fabs(s.omega_radps);
  }
}

// Claim 4: θ1 = −θ2 gives a line, θ1 = θ2 a rotation in place, and in between arcs whose radius
// moves monotonically from one to the other — in the steady model and in the simulator.
TEST(PaperClaims, ArcRadiusMovesMonotonicallyBetweenLineAndRotation) {
  for (double ref_deg : {1.0, 2.0, 3.0}) {
    const double th2 = -ref_deg * kDeg;
    double previous_steady = INFINITY, previous_simulated = INFINITY;
    const int steps = 12;
    for (int k = 0; k <= steps; ++k) {
      const double th1 = ref_deg * kDeg * (1.0 - 2.0 * k / steps);  // +ref (line) → −ref (rotation)
      const DiscCommand c = At(th1, th2, kPi);
      const SteadyMotion steady = SteadyStateOf(Machine{}, c);
      const State s = Saturated(c);
      const double simulated = std::fabs(s.omega_radps) < 1e-12
                                   ? INFINITY
                                   : std::hypot(s.u_mps, s.w_mps) / std::fabs(s.omega_radps);
      if (k == 0) {
        EXPECT_EQ(steady.primitive, Primitive::kLine);
        EXPECT_NEAR(s.omega_radps, 0.0, 1e-12);
      } else if (k == steps) {
        EXPECT_EQ(steady.primitive, Primitive::kRotate);
        EXPECT_NEAR(std::hypot(s.u_mps, s.w_mps), 0.0, 1e-9);
      } else {
        EXPECT_EQ(steady.primitive, Primitive::kArc);
        EXPECT_LT(std::fabs(steady.radius_m), previous_steady) << ref_deg << " deg, step " << k;
        EXPECT_LT(simulated, previous_simulated) << ref_deg << " deg, step " << k;
      }
      previous_steady = std::fabs(steady.radius_m);
      previous_simulated = simulated;
    }
  }
}

// Claim 5: lower disc speed lowers the line speed, the rotation rate, and the arc's linear speed
// and radius; the paper adds that the arc's angular velocity rises. What the model shows, for
// disc speeds from π/4 up to the paper's π:
//  - line speed and rotation rate fall with disc speed (they are proportional to it);
//  - the arc's linear speed falls with disc speed;
//  - the arc's steady radius does not depend on disc speed at all (both disc saturation speeds
//    scale with it), and in the simulator, which keeps lateral slip, the path radius *grows* as
//    disc speed drops: the opposite of the paper;
//  - the arc's angular velocity falls with disc speed (steady model: proportional), not rises.
// These are asserted as measured so a change to the model that alters them shows up here.
TEST(PaperClaims, LowerDiscSpeedEffects) {
  const std::vector<double> spins = {0.25 * kPi, 0.5 * kPi, 0.75 * kPi, kPi};
  for (const auto& arc :
       std::vector<std::pair<double, double>>{{-1.5, -3.0}, {1.0, -3.0}, {-0.5, -2.0}}) {
    State previous_arc;
    double previous_line = 0.0, previous_rotation = 0.0, previous_radius = INFINITY;
    double steady_radius = 0.0;
    for (size_t i = 0; i < spins.size(); ++i) {
      const double spin = spins[i];
      const double line = Saturated(At(3 * kDeg, -3 * kDeg, spin)).u_mps;
      const double rotation = std::fabs(Saturated(At(3 * kDeg, 3 * kDeg, spin)).omega_radps);
      const DiscCommand c = At(arc.first * kDeg, arc.second * kDeg, spin);
      const State s = Saturated(c);
      const double speed = std::hypot(s.u_mps, s.w_mps);
      const double radius = speed / std::fabs(s.omega_radps);
      const SteadyMotion steady = SteadyStateOf(Machine{}, c);
      if (i == 0) steady_radius = steady.radius_m;
      EXPECT_NEAR(steady.radius_m, steady_radius, 1e-9 * std::fabs(steady_radius))
          << "steady arc radius is independent of disc speed";
      if (i > 0) {
        // Rising disc speed (so, read backwards, lowering it):
        EXPECT_GT(line, previous_line);
        EXPECT_GT(rotation, previous_rotation);
        EXPECT_GT(speed, std::hypot(previous_arc.u_mps, previous_arc.w_mps))
            << arc.first << " deg at " << spin;
        EXPECT_GT(std::fabs(s.omega_radps), std::fabs(previous_arc.omega_radps))
            << "arc angular velocity";
        EXPECT_LT(radius, previous_radius) << "simulated arc radius shrinks as disc speed rises, "
                                           << arc.first << " deg at " << spin;
      }
      previous_line = line;
      previous_rotation = rotation;
      previous_arc = s;
      previous_radius = radius;
    }
  }
}

}  // namespace
}  // namespace trowel::dynamics
