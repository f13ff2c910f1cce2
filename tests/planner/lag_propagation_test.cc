// planner/lag_propagation.h: the OMPL control-layer propagator reproduces dynamics::Simulate.
#include "planner/lag_propagation.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "dynamics/steady_state.h"

namespace trowel::planner {
namespace {

using dynamics::HeldCommand;
using dynamics::Machine;

// A transit as plan assembly would give it: turn in place, drive, turn, drive, idle to rest.
// Durations are not whole multiples of the 0.01 s step, so the shortened last step is used.
std::vector<HeldCommand> Transit(const Machine& m) {
  std::string error;
  const auto rotate = dynamics::Allocate(m, 0.0, 0.8 * dynamics::MaxYawRate(m), &error);
  const auto line = dynamics::Allocate(m, 0.9 * dynamics::MaxSpeed(m), 0.0, &error);
  const auto back = dynamics::Allocate(m, 0.0, -0.5 * dynamics::MaxYawRate(m), &error);
  EXPECT_TRUE(rotate && line && back) << error;
  return {{*rotate, 1.2345}, {dynamics::IdleCommand(m), 0.5}, {*line, 7.0071}, {*back, 0.333},
          {*line, 2.0},      {dynamics::IdleCommand(m), 3.0}};
}

TEST(PropagateLagModel, EqualsTheSimulatorAtEverySegmentBoundary) {
  const Machine m;
  dynamics::State start;
  start.x_m = 3.0;
  start.y_m = -2.0;
  start.heading_rad = 0.7;
  start.u_mps = 0.1;
  const auto schedule = Transit(m);
  const auto samples = PropagateLagModel(m, start, schedule);
  ASSERT_EQ(samples.size(), schedule.size() + 1);

  dynamics::SimulationOptions options;
  options.sample_period_s = 1000.0;  // boundaries only (no segment is that long)
  const auto reference = dynamics::Simulate(m, start, schedule, options);
  ASSERT_EQ(reference.size(), samples.size());
  for (size_t k = 0; k < samples.size(); ++k) {
    // Bit for bit: the propagator integrates each command exactly as the simulator does.
    EXPECT_EQ(samples[k].t_s, reference[k].t_s) << k;
    EXPECT_EQ(samples[k].state.x_m, reference[k].state.x_m) << k;
    EXPECT_EQ(samples[k].state.y_m, reference[k].state.y_m) << k;
    EXPECT_EQ(samples[k].state.heading_rad, reference[k].state.heading_rad) << k;
    EXPECT_EQ(samples[k].state.u_mps, reference[k].state.u_mps) << k;
    EXPECT_EQ(samples[k].state.w_mps, reference[k].state.w_mps) << k;
    EXPECT_EQ(samples[k].state.omega_radps, reference[k].state.omega_radps) << k;
    EXPECT_EQ(samples[k].command.theta1_rad, reference[k].command.theta1_rad) << k;
    EXPECT_EQ(samples[k].command.theta2_rad, reference[k].command.theta2_rad) << k;
  }
  // The machine really moved: about 8 m of line at 0.9 v_max, lag included.
  EXPECT_GT(std::hypot(samples.back().state.x_m - start.x_m, samples.back().state.y_m - start.y_m),
            5.0);
}

TEST(PropagateLagModel, RejectsWhatTheSimulatorRejectsWithItsMessage) {
  const Machine m;
  auto message = [&](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  std::vector<HeldCommand> bad = Transit(m);
  bad[2].command.theta1_rad = 1.0;  // beyond the tilt limit
  EXPECT_EQ(message([&] { PropagateLagModel(m, {}, bad); }),
            message([&] { dynamics::Simulate(m, {}, bad); }));
  EXPECT_NE(message([&] { PropagateLagModel(m, {}, bad); }).find("segment 2"), std::string::npos);
  bad = Transit(m);
  bad[1].duration_s = -1.0;
  EXPECT_EQ(message([&] { PropagateLagModel(m, {}, bad); }),
            message([&] { dynamics::Simulate(m, {}, bad); }));
  dynamics::SimulationOptions zero_step;
  zero_step.step_s = 0.0;
  EXPECT_EQ(message([&] { PropagateLagModel(m, {}, Transit(m), 0.0); }),
            message([&] { dynamics::Simulate(m, {}, Transit(m), zero_step); }));
}

TEST(PropagateLagModel, EmptyScheduleIsTheStartAtRest) {
  const Machine m;
  dynamics::State start;
  start.x_m = 1.0;
  const auto samples = PropagateLagModel(m, start, {});
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].t_s, 0.0);
  EXPECT_EQ(samples[0].state.x_m, 1.0);
}

}  // namespace
}  // namespace trowel::planner
