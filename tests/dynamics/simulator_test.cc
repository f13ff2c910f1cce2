#include "dynamics/simulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "dynamics/steady_state.h"

namespace trowel::dynamics {
namespace {

constexpr double kDeg = kPi / 180.0;

DiscCommand Tilts(double a_deg, double b_deg) { return {a_deg * kDeg, b_deg * kDeg, kPi, -kPi}; }

std::vector<HeldCommand> MixedSchedule() {
  return {{Tilts(3, -3), 2.345}, {Tilts(-1.5, -3), 1.5}, {Tilts(2, 2), 0.777}, {Tilts(0, 0), 3.0}};
}

TEST(Simulator, SamplesEveryStepAndAtEveryBoundary) {
  const auto schedule = MixedSchedule();
  const auto samples = Simulate(Machine{}, State{}, schedule, {});
  double t = 0.0;
  for (const HeldCommand& h : schedule) {
    t += h.duration_s;
    bool found = false;
    for (const Sample& s : samples) found |= (s.t_s == t);
    EXPECT_TRUE(found) << "no sample at the boundary t = " << t;
  }
  EXPECT_DOUBLE_EQ(samples.back().t_s, 2.345 + 1.5 + 0.777 + 3.0);
  for (size_t i = 1; i < samples.size(); ++i) {
    EXPECT_GT(samples[i].t_s, samples[i - 1].t_s);
    EXPECT_LE(samples[i].t_s - samples[i - 1].t_s, 0.01 + 1e-12);
  }
}

TEST(Simulator, ReplayingASegmentReproducesItsEndExactly) {
  const Machine m;
  const auto schedule = MixedSchedule();
  const auto samples = Simulate(m, State{}, schedule, {});
  double t0 = 0.0;
  for (const HeldCommand& h : schedule) {
    const Sample* start = nullptr;
    const Sample* end = nullptr;
    for (const Sample& s : samples) {
      if (s.t_s == t0) start = &s;
      if (s.t_s == t0 + h.duration_s) end = &s;
    }
    ASSERT_TRUE(start && end);
    EXPECT_EQ(start->command.theta1_rad, h.command.theta1_rad);
    const State replayed = Propagate(m, start->state, h.command, h.duration_s);
    EXPECT_EQ(replayed.x_m, end->state.x_m);
    EXPECT_EQ(replayed.y_m, end->state.y_m);
    EXPECT_EQ(replayed.heading_rad, end->state.heading_rad);
    EXPECT_EQ(replayed.u_mps, end->state.u_mps);
    EXPECT_EQ(replayed.omega_radps, end->state.omega_radps);
    t0 += h.duration_s;
  }
}

TEST(Simulator, SamplePeriodThinsTheRecord) {
  SimulationOptions o;
  o.sample_period_s = 0.1;
  const auto samples = Simulate(Machine{}, State{}, {{Tilts(3, -3), 20.0}}, o);
  ASSERT_EQ(samples.size(), 201u);
  EXPECT_NEAR(samples[10].t_s, 1.0, 1e-12);
  const auto dense = Simulate(Machine{}, State{}, {{Tilts(3, -3), 20.0}}, {});
  EXPECT_EQ(samples[10].state.x_m, dense[100].state.x_m);
}

// A schedule played in pieces, each from the last sample of the one before and at its time, gives
// the samples of playing it whole, bit for bit (the planner simulates its plan that way).
TEST(Simulator, PlayingInPiecesGivesTheWholeSimulation) {
  const Machine m;
  SimulationOptions o;
  o.sample_period_s = 0.1;
  const auto schedule = MixedSchedule();
  const auto whole = Simulate(m, State{}, schedule, o);
  for (size_t cut = 0; cut <= schedule.size(); ++cut) {
    const std::vector<HeldCommand> head(schedule.begin(), schedule.begin() + cut);
    const std::vector<HeldCommand> tail(schedule.begin() + cut, schedule.end());
    auto pieces = Simulate(m, State{}, head, o);
    const auto more = Simulate(m, pieces.back().state, tail, o, pieces.back().t_s);
    EXPECT_EQ(more.front().t_s, pieces.back().t_s);
    if (!tail.empty()) pieces.back().command = more.front().command;
    pieces.insert(pieces.end(), more.begin() + 1, more.end());
    ASSERT_EQ(pieces.size(), whole.size()) << "cut at " << cut;
    for (size_t i = 0; i < whole.size(); ++i) {
      EXPECT_EQ(pieces[i].t_s, whole[i].t_s) << "cut at " << cut << ", sample " << i;
      EXPECT_EQ(pieces[i].state.x_m, whole[i].state.x_m) << "cut at " << cut << ", sample " << i;
      EXPECT_EQ(pieces[i].state.heading_rad, whole[i].state.heading_rad) << "cut at " << cut;
      EXPECT_EQ(pieces[i].state.u_mps, whole[i].state.u_mps) << "cut at " << cut;
      EXPECT_EQ(pieces[i].command.theta1_rad, whole[i].command.theta1_rad) << "cut at " << cut;
      EXPECT_EQ(pieces[i].command.theta2_rad, whole[i].command.theta2_rad) << "cut at " << cut;
    }
  }
}

// Fourth order: halving the step cuts the error at 2 s by about 16.
TEST(Simulator, Rk4ConvergesAtFourthOrder) {
  const Machine m;
  const DiscCommand arc = Tilts(-1.5, -3);
  const State fine = Propagate(m, State{}, arc, 2.0, 0.0005);
  const State coarse = Propagate(m, State{}, arc, 2.0, 0.04);
  const State half = Propagate(m, State{}, arc, 2.0, 0.02);
  const double e1 = std::hypot(coarse.x_m - fine.x_m, coarse.y_m - fine.y_m);
  const double e2 = std::hypot(half.x_m - fine.x_m, half.y_m - fine.y_m);
  EXPECT_GT(e1 / e2, 12.0);
  EXPECT_LT(e1 / e2, 20.0);
}

TEST(Simulator, StartPoseRotatesThePath) {
  State start;
  start.x_m = 5.0;
  start.y_m = -2.0;
  start.heading_rad = kPi / 2;
  const auto end = Simulate(Machine{}, start, {{Tilts(3, -3), 4.0}}, {}).back().state;
  const auto ref = Simulate(Machine{}, State{}, {{Tilts(3, -3), 4.0}}, {}).back().state;
  EXPECT_NEAR(end.x_m, 5.0, 1e-12);
  EXPECT_NEAR(end.y_m, -2.0 + ref.x_m, 1e-12);
  EXPECT_NEAR(end.u_mps, ref.u_mps, 1e-12);
}

TEST(Simulator, IdleMachineStaysPut) {
  const auto end = Simulate(Machine{}, State{}, {{Tilts(0, 0), 5.0}}, {}).back().state;
  EXPECT_EQ(end.x_m, 0.0);
  EXPECT_EQ(end.u_mps, 0.0);
  EXPECT_EQ(end.omega_radps, 0.0);
}

TEST(Simulator, RejectsBadScheduleAndOptions) {
  const Machine m;
  try {
    Simulate(m, State{}, {{Tilts(3, -3), 1.0}, {Tilts(5, -3), 1.0}}, {});
    FAIL() << "an impossible tilt was simulated";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "segment 1: theta1_rad = 0.0872665 rad (5 deg) exceeds the push-rod tilt limit of "
                 "0.0610865 rad (3.5 deg)");
  }
  try {
    Simulate(m, State{}, {{Tilts(3, -3), -1.0}}, {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "segment 0: duration_s must be a non-negative number");
  }
  std::string error;
  EXPECT_TRUE(ValidateSchedule(m, {{Tilts(3, -3), 1.0}, {Tilts(3, -3), 0.0}}, &error));
  EXPECT_FALSE(ValidateSchedule(m, {{Tilts(3, -3), 1.0}, {Tilts(3, -3), std::nan("")}}, &error));
  EXPECT_EQ(error, "segment 1: duration_s must be a non-negative number");
  SimulationOptions o;
  o.sample_period_s = 0.015;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "sample_period_s must be a whole multiple of step_s");
  EXPECT_THROW(Simulate(m, State{}, {}, o), std::invalid_argument);
  o = SimulationOptions{};
  o.step_s = 0.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "step_s must be a positive number");
}

}  // namespace
}  // namespace trowel::dynamics
