// Checks a plan without trusting it: what `trowel check` runs.
//
// A plan file carries commands (segments) and the trajectory its writer says they give. The check
// replays the commands through the model's simulator and judges what comes out:
//  - replay: each segment, played from the sampled state at its start, must reach the sampled
//    state at its end (to `replay_tolerance_m`), and the trajectory must have a sample at every
//    segment boundary and samples no more than 0.1 s apart;
//  - contact: at every simulator step, and along the straight move between steps, both discs
//    stay on the slab (inside the pour, off its blockouts) and off every obstacle grown by its
//    clearance; circles are judged as circles;
//  - turning: a plan made without turns in place (PlanOptions::rotation_in_place false) has no
//    command whose steady turn radius is below L (dynamics::SteadyStateOf): none drives the
//    discs' centres opposite ways;
//  - coverage: the trajectory's footprint covers at least `min_coverage_ratio` of the reachable
//    region on every pass (coverage/verification.h), the reachable region being derived anew
//    from the site and the plan's machine.
#pragma once

#include <string>
#include <vector>

#include "coverage/site.h"
#include "dynamics/machine.h"
#include "dynamics/simulator.h"
#include "planner/primitives.h"

namespace trowel::planner {

// What a plan file holds that the check needs.
struct PlanRecord {
  dynamics::Machine machine;
  double step_s = 0.01;
  int passes = 1;
  std::vector<PlanSegment> segments;
  std::vector<dynamics::Sample> trajectory;
  std::vector<int> sample_pass;   // pass of each sample (from the segments)
  bool rotation_in_place = true;  // as the plan's options say
};

struct CheckOptions {
  double min_coverage_ratio = 0.995;  // per pass
  double replay_tolerance_m = 0.01;
  double max_sample_spacing_s = 0.1;
};

struct CheckReport {
  bool replay_ok = false;
  double max_replay_error_m = 0.0;
  double max_replay_heading_error_rad = 0.0;
  bool sampling_ok = false;
  double max_sample_spacing_s = 0.0;
  bool contact_ok = false;
  int contact_violations = 0;
  double min_clearance_m = 0.0;  // smallest distance from a disc's rim to a boundary (≥ 0 is fine)
  std::string first_violation;   // where and what, if any
  bool turning_ok = false;
  int turns_in_place = 0;          // segments turning tighter than radius L
  double min_turn_radius_m = 0.0;  // smallest |steady turn radius| of any segment
  bool coverage_ok = false;
  std::vector<double> pass_coverage_ratio;
  double coverage_ratio = 0.0;
  bool ok() const { return replay_ok && sampling_ok && contact_ok && turning_ok && coverage_ok; }
};

// Assigns each sample the pass of the segment in force over the step that led to it.
std::vector<int> SamplePasses(const std::vector<PlanSegment>& segments,
                              const std::vector<dynamics::Sample>& trajectory);

CheckReport CheckPlan(const coverage::Site& site, const PlanRecord& plan,
                      const CheckOptions& options = {});

}  // namespace trowel::planner
