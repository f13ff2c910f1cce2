#include "dynamics/steady_state.h"

#include <gtest/gtest.h>

#include <cmath>

#include "dynamics/simulator.h"

namespace trowel::dynamics {
namespace {

constexpr double kDeg = kPi / 180.0;

TEST(SteadyState, MaxSpeedIsSaturationAtTheTiltLimit) {
  const Machine m;
  EXPECT_DOUBLE_EQ(MaxSpeed(m), SaturationSpeed(m, m.tilt_limit_rad, kPi));
  EXPECT_DOUBLE_EQ(MaxYawRate(m), MaxSpeed(m) / 0.45);
  EXPECT_TRUE(InsideDiamond(m, MaxSpeed(m), 0.0));
  EXPECT_FALSE(InsideDiamond(m, MaxSpeed(m) * 1.001, 0.0));
  EXPECT_FALSE(InsideDiamond(m, 0.5 * MaxSpeed(m), 0.51 * MaxYawRate(m)));
}

// |V1| + |V2|: the speeds of the two disc centres, body velocities (u ∓ Ω·L, w).
double DiscSpeedSum(const Machine& m, const State& s) {
  const double l = m.disc_half_spacing_m;
  return std::hypot(s.u_mps - s.omega_radps * l, s.w_mps) +
         std::hypot(s.u_mps + s.omega_radps * l, s.w_mps);
}

// The bound against a direct search: the simulated steady state (30 s from rest, lateral slip
// kept) of every command on a grid of tilts. The line and the rotation at the tilt limit reach
// 2·v_max, and nothing exceeds the bound; also with other yaw inertias, partial slip and
// unequal disc speeds. For the reference profile the bound is within 25 % of what the search
// finds (measured 1.223), for the others within 50 %.
TEST(DiscSpeedSumBound, NoSteadyStateExceedsIt) {
  struct Variant {
    const char* name;
    double inertia_factor;  // of m·L²; 0: the default m·(L² + R2²/2)
    double stick_ratio;
    double right_disc_speed_radps;
    double slack;
  };
  for (const Variant& variant : {Variant{"reference", 0.0, 1.0, -kPi, 1.25},
                                 Variant{"yaw inertia m L^2", 1.0, 1.0, -kPi, 1.5},
                                 Variant{"yaw inertia 2.5 m L^2", 2.5, 1.0, -kPi, 1.5},
                                 Variant{"partial slip", 0.0, 0.9, -kPi, 1.5},
                                 Variant{"unequal disc speeds", 0.0, 1.0, -0.8 * kPi, 1.5}}) {
    Machine m;
    if (variant.inertia_factor > 0.0)
      m.yaw_inertia_kg_m2 = variant.inertia_factor * m.mass_kg * std::pow(m.disc_half_spacing_m, 2);
    m.mortar.stick_ratio = variant.stick_ratio;
    m.disc_speed_radps[1] = variant.right_disc_speed_radps;
    const double bound = DiscSpeedSumBound(m);
    ASSERT_TRUE(std::isfinite(bound)) << variant.name;
    double highest = 0.0;
    const int n = 15;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double t1 = m.tilt_limit_rad * (2.0 * i / (n - 1) - 1.0);
        const double t2 = m.tilt_limit_rad * (2.0 * j / (n - 1) - 1.0);
        const DiscCommand c{t1, t2, m.disc_speed_radps[0], m.disc_speed_radps[1]};
        const double sum = DiscSpeedSum(m, Propagate(m, State{}, c, 30.0));
        EXPECT_LE(sum, bound) << variant.name << ", tilts " << t1 << ", " << t2;
        highest = std::max(highest, sum);
      }
    EXPECT_GE(highest, 2.0 * MaxSpeed(m) * (1.0 - 1e-6)) << variant.name;
    EXPECT_LT(bound, variant.slack * highest) << variant.name << ": " << bound / highest;
  }
}

// Transients too: from the steady state of one extreme command, the next one held for 6 s
// (rotation to line, line to the other disc's rotation, ...) never takes the sum past the bound.
TEST(DiscSpeedSumBound, NoSwitchBetweenExtremeCommandsExceedsIt) {
  const Machine m;
  const double bound = DiscSpeedSumBound(m), tl = m.tilt_limit_rad;
  const double tilts[] = {-tl, -0.5 * tl, 0.0, 0.5 * tl, tl};
  double highest = 0.0;
  for (double a1 : tilts)
    for (double a2 : tilts)
      for (double b1 : {-tl, tl})
        for (double b2 : {-tl, 0.0, tl}) {
          State s = Propagate(m, State{}, {a1, a2, kPi, -kPi}, 20.0);
          for (int k = 0; k < 300; ++k) {
            s = Propagate(m, s, {b1, b2, kPi, -kPi}, 0.02);
            highest = std::max(highest, DiscSpeedSum(m, s));
          }
        }
  EXPECT_LE(highest, bound);
  EXPECT_GT(highest, 0.99 * 2.0 * MaxSpeed(m));
}

TEST(SteadyState, TimeConstantsFollowDamping) {
  const Machine m;
  const DiscCommand line{3 * kDeg, -3 * kDeg, kPi, -kPi};
  const TimeConstants tc = TimeConstantsOf(m, line);
  EXPECT_NEAR(tc.surge_s, 0.7306, 1e-4);
  EXPECT_NEAR(tc.yaw_s, tc.surge_s * m.YawInertia() / (m.mass_kg * 0.45 * 0.45), 1e-12);
  // μ sets the rise time, and cancels out of the saturation speed (docs/dynamics-model.md).
  Machine slippery = m;
  slippery.mortar.friction = 0.15;
  EXPECT_NEAR(TimeConstantsOf(slippery, line).surge_s, 2.0 * tc.surge_s, 1e-12);
  EXPECT_NEAR(SaturationSpeed(slippery, 3 * kDeg, kPi), SaturationSpeed(m, 3 * kDeg, kPi), 1e-12);
}

// Every (u, Ω) on a grid inside the diamond → tilts → steady state gives back (u, Ω) to 1e-9.
TEST(Allocation, RoundTripOverTheDiamond) {
  for (double stick : {1.0, 0.8}) {
    Machine m;
    m.mortar.stick_ratio = stick;
    const double v_max = MaxSpeed(m), l = m.disc_half_spacing_m;
    int checked = 0;
    for (int i = -20; i <= 20; ++i) {
      for (int j = -20; j <= 20; ++j) {
        const double u = v_max * i / 20.0, omega = v_max / l * j / 20.0;
        if (std::fabs(u) + l * std::fabs(omega) > v_max) continue;
        std::string error;
        const auto command = Allocate(m, u, omega, &error);
        if (stick < 1.0 && !command) continue;  // the dead band is checked below
        ASSERT_TRUE(command) << u << ", " << omega << ": " << error;
        EXPECT_LE(std::fabs(command->theta1_rad), m.tilt_limit_rad * (1 + 1e-12));
        EXPECT_LE(std::fabs(command->theta2_rad), m.tilt_limit_rad * (1 + 1e-12));
        std::string invalid;
        EXPECT_TRUE(ValidateCommand(m, *command, &invalid)) << invalid;
        const SteadyMotion s = SteadyStateOf(m, *command);
        EXPECT_NEAR(s.u_mps, u, 1e-9) << u << ", " << omega;
        EXPECT_NEAR(s.omega_radps, omega, 1e-9) << u << ", " << omega;
        ++checked;
      }
    }
    EXPECT_GT(checked, stick < 1.0 ? 100 : 800);
  }
}

TEST(Allocation, PrimitivesMapToThePapersTilts) {
  const Machine m;
  std::string error;
  const double v = SaturationSpeed(m, 3 * kDeg, kPi);
  const auto line = Allocate(m, v, 0.0, &error);
  ASSERT_TRUE(line) << error;
  EXPECT_NEAR(line->theta1_rad, 3 * kDeg, 1e-12);
  EXPECT_NEAR(line->theta2_rad, -3 * kDeg, 1e-12);
  const auto rotate = Allocate(m, 0.0, -v / 0.45, &error);
  ASSERT_TRUE(rotate) << error;
  EXPECT_NEAR(rotate->theta1_rad, 3 * kDeg, 1e-12);
  EXPECT_NEAR(rotate->theta2_rad, 3 * kDeg, 1e-12);
  EXPECT_EQ(SteadyStateOf(m, *line).primitive, Primitive::kLine);
  EXPECT_EQ(SteadyStateOf(m, *rotate).primitive, Primitive::kRotate);
}

TEST(Allocation, OutsideTheDiamondIsAnError) {
  const Machine m;
  std::string error;
  EXPECT_FALSE(Allocate(m, 1.2, 0.0, &error));
  EXPECT_EQ(error,
            "cannot hold u = 1.2 m/s, omega = 0 rad/s: outside the reachable diamond |u| + "
            "L*|omega| <= v_max = 1.1289 m/s (L = 0.45 m)");
  EXPECT_FALSE(Allocate(m, 0.6, 1.5, &error));
  EXPECT_NE(error.find("outside the reachable diamond"), std::string::npos);
  EXPECT_FALSE(Allocate(m, std::nan(""), 0.0, &error));
  EXPECT_NE(error.find("not a finite number"), std::string::npos);
}

TEST(Allocation, DeadBandWithPartialSlip) {
  Machine m;
  m.mortar.stick_ratio = 0.8;
  std::string error;
  // The tangential term alone is |ω|(R1 + R2)(1 − 0.512) = 0.843 m/s: far beyond a slow lane.
  EXPECT_FALSE(Allocate(m, 0.05, 0.0, &error));
  EXPECT_NE(error.find("dead band"), std::string::npos) << error;
  EXPECT_TRUE(Allocate(m, 0.0, 0.0, &error)) << error;
}

TEST(ValidateCommand, NamesTheOffendingField) {
  const Machine m;
  std::string error;
  EXPECT_TRUE(ValidateCommand(m, {3 * kDeg, -3 * kDeg, kPi, -kPi}, &error)) << error;
  EXPECT_FALSE(ValidateCommand(m, {4 * kDeg, -3 * kDeg, kPi, -kPi}, &error));
  EXPECT_EQ(error,
            "theta1_rad = 0.0698132 rad (4 deg) exceeds the push-rod tilt limit of 0.0610865 rad "
            "(3.5 deg)");
  EXPECT_FALSE(ValidateCommand(m, {0.0, -0.2, kPi, -kPi}, &error));
  EXPECT_EQ(error.rfind("theta2_rad = -0.2 rad", 0), 0u) << error;
  EXPECT_FALSE(ValidateCommand(m, {std::nan(""), 0.0, kPi, -kPi}, &error));
  EXPECT_EQ(error, "theta1_rad must be a finite number");
  EXPECT_FALSE(ValidateCommand(m, {0.0, 0.0, 0.0, -kPi}, &error));
  EXPECT_EQ(error, "omega1_radps must be a finite, non-zero disc speed");
  EXPECT_FALSE(ValidateCommand(m, {0.0, 0.0, kPi, kPi}, &error));
  EXPECT_EQ(error.rfind("omega1_radps and omega2_radps must have opposite signs", 0), 0u) << error;
}

TEST(ValidateCommand, ModelLimitWhenThePushRodsReachFurther) {
  // A softer profile check: with the push-rod limit just under θ_max, a tilt between the two
  // passes the limit check only if it is under both.
  Machine m;
  m.tilt_limit_rad = MaxModelTilt(m, m.mortar.stiffness_n_per_m3) * 0.999;
  std::string error;
  EXPECT_TRUE(ValidateCommand(m, {m.tilt_limit_rad, 0.0, kPi, -kPi}, &error)) << error;
}

TEST(Footprint, DiscCentresFollowHeading) {
  const Machine m;
  const DiscCentres east = DiscCentresAt(m, 1.0, 2.0, 0.0);
  EXPECT_NEAR(east.left_x_m, 1.0, 1e-12);
  EXPECT_NEAR(east.left_y_m, 2.45, 1e-12);  // left of an east-facing machine is north
  EXPECT_NEAR(east.right_y_m, 1.55, 1e-12);
  const DiscCentres north = DiscCentresAt(m, 0.0, 0.0, kPi / 2);
  EXPECT_NEAR(north.left_x_m, -0.45, 1e-12);  // left of a north-facing machine is west
  EXPECT_NEAR(north.right_x_m, 0.45, 1e-12);
}

}  // namespace
}  // namespace trowel::dynamics
