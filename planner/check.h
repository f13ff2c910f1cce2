// Checks a plan without trusting it: what `trowel check` runs.
//
// A plan file carries commands (segments) and the trajectory its writer says they give. The check
// plays the commands itself and judges what comes out, with geometry of its own
// (planner/internal/check_geometry.h), none of the planner's:
//  - replay: the commands are played one after another through the model's simulator
//    (dynamics::Propagate, the plan's step: full steps, each segment's last one shortened),
//    chained from the start pose (the first sample, at the first segment's start, at rest); the
//    segments must follow each other without gaps. Every sample is compared with the replay at
//    its time (a sample between two steps with a part step from the one before), in position
//    (`replay_tolerance_m`) and heading (`replay_heading_tolerance_rad`); samples before the
//    start, out of time order or after the last command are refused, and so are commands whose
//    disc speeds are not the machine's. Samples must be no more than 0.1 s apart, with one at
//    every segment boundary (docs/formats.md);
//  - contact: at every step of the replay, and along the straight move between steps, both
//    discs (radius R2) stay on the slab (inside the pour, off its blockouts) and off every
//    obstacle grown by its clearance; circles are judged as circles. Only actual touching fails
//    (1 µm tolerance); min_clearance_m says how close the discs came, to compare with the plan's
//    planned clearance;
//  - turning: a plan made without turns in place (PlanOptions::rotation_in_place false) has no
//    command whose steady turn radius is below L (dynamics::SteadyStateOf): none drives the
//    discs' centres opposite ways;
//  - coverage: the discs' sweep in the replay (not the samples) covers at least
//    `min_coverage_ratio` of the reachable region on every pass, that region derived anew from
//    the site, the machine and the plan's clearance margin (check_geometry::ReachableRows),
//    measured on rows `coverage_row_spacing_m` apart, exact along each row;
//  - labels: every segment's pass is one of the plan's, and a segment labelled a line or a
//    rotation holds a command whose steady motion is one (dynamics::SteadyStateOf: no yaw, no
//    forward speed); an arc may be anything;
//  - figures: where the plan states its metrics (PlanRecord::claims), each figure the check
//    measures too (duration, path length, reachable and covered areas and ratios overall and
//    per pass, lifts) agrees with the check's own, to rounding.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "coverage/site.h"
#include "dynamics/machine.h"
#include "dynamics/simulator.h"
#include "planner/primitives.h"

namespace trowel::planner {

// The figures a plan file states of itself (its `metrics`) that the check measures again; a
// figure the file does not hold is not stated.
struct PlanClaims {
  struct Pass {
    int pass = 0;
    double covered_area_m2 = 0.0;
    double coverage_ratio = 0.0;
    // A plan of the rest of a run: the pass's coverage before it, and by it alone.
    std::optional<double> covered_before_m2;
    std::optional<double> covered_by_rest_m2;
  };
  std::optional<double> duration_s;
  std::optional<double> path_length_m;  // of the samples, lifts included as straight jumps
  std::optional<double> reachable_area_m2;
  std::optional<double> covered_area_m2;
  std::optional<double> coverage_ratio;
  std::optional<std::vector<Pass>> passes;
  std::optional<double> lift_count;
};

// A pose of the machine as a tracking system logged it during an executed run (trowel resume):
// its discs swept the slab between one pose and the next of the same pass, unless the next comes
// after a gap (a stretch of the log with no trustworthy pose), where nothing is swept.
struct LoggedPose {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
  int pass = 0;
  bool after_gap = false;
};

// What a plan that takes over from an interrupted run counts as finished before its first
// command: the discs' sweep along the logged poses, pass by pass, and polygons finished by other
// means (by hand, by an edger), in every pass.
struct CoveredBefore {
  std::vector<LoggedPose> logged;
  std::vector<coverage::PolygonWithHoles> done;
};

// What a plan file holds that the check needs.
struct PlanRecord {
  dynamics::Machine machine;
  double step_s = 0.01;
  int passes = 1;
  std::vector<PlanSegment> segments;
  std::vector<dynamics::Sample> trajectory;
  bool rotation_in_place = true;  // as the plan's options say
  // Planned clearance: every disc stays at least this far from every edge, hole and grown
  // obstacle; the reachable region is the slab less this margin (the plan's
  // options.clearance_m; plans without it were made for 0.01 m).
  double clearance_m = 0.01;
  // The metrics a plan file states; none for a plan being made (the planner takes its figures
  // from the check).
  std::optional<PlanClaims> claims;
  // A plan of the rest of an interrupted run: each pass is judged on what was covered before
  // and what the plan covers, together. Such a plan may have no command at all (nothing left):
  // then it is one sample at rest, where the machine stands.
  std::optional<CoveredBefore> before;
  // What such a plan says of where it takes over (its file's `resumed` header), held by the
  // check against the logged poses and its own first sample: the interrupted plan's time at the
  // last logged pose, the pass it was on, and where the machine stands.
  struct Resumed {
    double resumed_at_s = 0.0;
    int first_pass = 0;
    double x_m = 0.0, y_m = 0.0, heading_rad = 0.0;
  };
  std::optional<Resumed> resumed;
};

struct CheckOptions {
  double min_coverage_ratio = 0.995;  // per pass
  double replay_tolerance_m = 0.01;
  double replay_heading_tolerance_rad = 0.01;
  double max_sample_spacing_s = 0.1;
  // Every command must run the discs at the machine's disc_speed_radps (the speeds its profile
  // says the discs turn at; the planner's commands always do).
  bool require_machine_disc_speeds = true;
  // Segments must start where the one before ends, and the first at the first sample, to this.
  double time_tolerance_s = 1e-6;
  // Coverage rows: 2 mm apart (the area is exact along a row, so the error is in y only: at
  // most half a row along an uncovered edge parallel to the rows, 1 mm); more rows than
  // coverage_max_rows widen the spacing.
  double coverage_row_spacing_m = 0.002;
  int coverage_max_rows = 200000;
  // A disc's steps are joined into one straight capsule while its centres stay within this of
  // the chord; the capsule's radius is R2 less the deviation, so joining can only under-claim.
  double merge_deviation_m = 0.001;
};

// A run of one coverage row that no disc covered: y and the x range.
struct UncoveredRun {
  double y_m = 0.0, x0_m = 0.0, x1_m = 0.0;
};

struct CheckPassCoverage {
  double covered_area_m2 = 0.0;
  double uncovered_area_m2 = 0.0;  // reachable less covered
  double coverage_ratio = 0.0;
  std::vector<UncoveredRun> widest_gaps;  // the widest uncovered runs, each from another place
};

struct CheckReport {
  bool replay_ok = false;
  double max_replay_error_m = 0.0;
  double max_replay_heading_error_rad = 0.0;
  int samples_compared = 0;     // samples compared with the replay
  int samples_differing = 0;    // of them, beyond a tolerance
  double commands_end_s = 0.0;  // when the last command ends
  bool sampling_ok = false;
  double max_sample_spacing_s = 0.0;
  bool contact_ok = false;
  int contact_violations = 0;
  double min_clearance_m = 0.0;  // smallest distance from a disc's rim to a boundary (≥ 0 is fine)
  std::string first_violation;   // where and what, if any
  bool turning_ok = false;
  int turns_in_place = 0;          // segments turning tighter than radius L
  int lifts = 0;                   // segments of role lift: the machine carried, not driven
  double min_turn_radius_m = 0.0;  // smallest |steady turn radius| of any segment
  bool coverage_ok = false;
  std::vector<double> pass_coverage_ratio;
  double coverage_ratio = 0.0;  // covered by any pass
  double reachable_area_m2 = 0.0;
  double covered_area_m2 = 0.0;    // by any pass
  double uncovered_area_m2 = 0.0;  // by every pass
  std::vector<CheckPassCoverage> passes;
  // For a plan of the rest of a run (PlanRecord::before): `passes` and the figures above are of
  // what was covered before and by the plan together; these of each alone.
  bool resumed = false;
  std::vector<CheckPassCoverage> passes_before, passes_by_rest;
  double margin_m = 0.0;                // the plan's clearance, taken off the reachable region
  double coverage_row_spacing_m = 0.0;  // in force
  bool labels_ok = false;
  int mislabelled_segments = 0;  // of a pass the plan has not, or a line or rotation that is not
  bool figures_ok = false;
  bool figures_claimed = false;  // the plan stated its metrics
  int figures_differing = 0;     // stated figures the check measured otherwise
  // Which: "metrics.duration_s", "metrics.pass_coverage[1].covered_area_m2", "resumed".
  std::vector<std::string> figures_differing_names;
  double path_length_m = 0.0;  // of the plan's samples
  // One line per failing part (replay, sampling, contact, turning, coverage, labels, figures), in
  // that order; first_violation is the first of them.
  std::vector<std::string> problems;
  bool ok() const {
    return replay_ok && sampling_ok && contact_ok && turning_ok && coverage_ok && labels_ok &&
           figures_ok;
  }
};

CheckReport CheckPlan(const coverage::Site& site, const PlanRecord& plan,
                      const CheckOptions& options = {});

}  // namespace trowel::planner
