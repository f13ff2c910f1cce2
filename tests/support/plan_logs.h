// A plan as the log maker and PlanRest take it, for the tests and benchmarks of resuming: what
// the log maker needs of it (tests/support/run_logs.h), and the plan as interrupted, as `trowel
// resume` reads it from the plan file.
#pragma once

#include <vector>

#include "planner/plan.h"
#include "planner/resume.h"
#include "tests/support/run_logs.h"

namespace trowel::testing {

inline PlanForLog ForLog(const planner::Plan& plan) {
  PlanForLog out;
  for (const planner::PlanSegment& s : plan.segments)
    out.segments.push_back({s.start_s, s.pass, s.command.theta1_rad, s.command.theta2_rad,
                            s.command.omega1_radps, s.command.omega2_radps});
  for (const dynamics::Sample& q : plan.trajectory)
    out.samples.push_back({q.t_s, q.state.x_m, q.state.y_m, q.state.heading_rad});
  return out;
}

// Its segments with their start states, its samples and its passes' coverage ratios.
inline planner::InterruptedPlan InterruptedOf(const planner::Plan& plan, int passes) {
  std::vector<double> pass_ratios;
  for (const planner::PassMetrics& p : plan.metrics.passes) pass_ratios.push_back(p.coverage_ratio);
  return {passes,
          plan.segments,
          plan.metrics.duration_s,
          planner::SegmentStartStates(plan.segments, plan.trajectory),
          plan.trajectory,
          pass_ratios};
}

}  // namespace trowel::testing
