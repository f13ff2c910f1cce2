// The plan: a site in, an executable and verified sequence of disc commands out.
//
//   CoveragePlan  c = coverage::PlanCoverage(site, footprint, ...)   // cells and lanes per pass
//   RoutePlanner  r(c.region.admissible_centres, ...)                 // routes.h
//   for each pass:  Tour t = OrderCells(...)                          // ordering.h, route times
//     for each cell: transit (route) → lanes, with turns between them // primitives.h Executor
//   trajectory = dynamics::Simulate(segments from the start pose)
//   metrics    = coverage::VerifyCoverage(trajectory) ...
//   status     = complete iff every pass covers options.min_coverage and CheckPlan passes
//
// The commands are the plan; the trajectory is their outcome under the model's simulator, so a
// plan is checked by replaying it, not by trusting it (`trowel check`).
//
// Turns: a lane ends at the edge of the admissible centres, so the machine turns in place there
// (a full turn in place sweeps the disc of radius L + R2 about the centre, which finishes the
// lane's end: coverage/verification.h), drives the link along the cell's end and turns in place
// again. Each of the three moves is rest to rest and bang-bang (primitives.h). Where the
// admissible centres are one piece with few holes, each pass is also planned in the headland
// layout: edging runs round the admissible centres and round each of their holes finish the
// edges, and the lanes, laid a reach short of them, are joined by U-turns at speed
// (Executor::UTurn); the faster layout that finishes the pass is kept, pass by pass. See
// docs/benchmarks.md for the measured comparison. Without rotation in place
// (PlanOptions::rotation_in_place false) only the headland layout is planned, whatever the
// holes, and every turn in place becomes a three-point turn (Executor::ForbidTurnsInPlace).
#pragma once

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "coverage/plan.h"
#include "coverage/site.h"
#include "dynamics/machine.h"
#include "dynamics/simulator.h"
#include "planner/check.h"
#include "planner/primitives.h"

namespace trowel::planner {

struct PlanOptions {
  int passes = 2;                         // finishing passes (float, finish)
  double overlap = 0.5;                   // of the swath width; site practice: half the width
  bool cross_passes = true;               // pass k at 90° to pass k−1
  std::optional<double> sweep_angle_rad;  // lane direction of pass 0; unset: best direction
  // Cruise speed on lanes and links; unset: v_max of the machine (the fastest finish the model
  // allows). Finishing passes often run slower.
  std::optional<double> lane_speed_mps;
  // Whether the machine may turn on the spot (its discs' centres driven opposite ways). Where it
  // may not, every command's steady turn radius is at least L (the tightest pivots about the
  // inner disc): turns are three-point turns and U-turns (Executor::ForbidTurnsInPlace), and
  // only the headland layout is planned, so the slab's admissible centres must be one piece
  // (holes are fine: each gets an edging run; a slab in pieces is refused). A pass with no room
  // for the turns it needs is shuttled where the admissible centres are a corridor, and is
  // otherwise not planned; `issues` says so.
  bool rotation_in_place = true;
  // Each pass must cover at least this fraction of the reachable region, in (0, 1]; a plan that
  // does not, or that `CheckPlan` (with this as its min_coverage_ratio) fails, is incomplete.
  double min_coverage = 0.995;
  // Planned clearance: the least distance every disc keeps from the slab's edges, its blockouts
  // and every obstacle grown by its own clearance, in [0.01, 0.5] m. The machine's centres are
  // kept on the admissible centres inset by it (coverage::ReachableRegion's margin_m), so
  // rounding and the small deviations of executed moves cannot turn a plan into contact; the
  // reachable region, and so the coverage a plan is measured by, stops this far short of those
  // boundaries (the strip is edge band, for the edger).
  double clearance_m = 0.01;
  double step_s = 0.01;          // simulator step
  double sample_period_s = 0.1;  // trajectory sample spacing (docs/formats.md: ≤ 0.1 s)

  // The options IsValid checks, for callers to name them as they were given (a CLI flag, a
  // request field).
  enum class Option {
    kPasses,
    kOverlap,
    kSweepAngle,
    kLaneSpeed,
    kMinCoverage,
    kClearance,
    kStep,
    kSamplePeriod
  };
  // The first option out of its range and what it must be, without the option's name: "must be
  // in [0, 1), got 1.2".
  struct Fault {
    Option option = Option::kPasses;
    std::string what;
  };
  // The one check of the options. On failure writes "<field> <what>" to *error (the field's name
  // here: "overlap must be in [0, 1), got 1.2") and the fault to *fault, when given.
  bool IsValid(std::string* error, Fault* fault = nullptr) const;
};

struct PassMetrics {
  int pass = 0;
  double covered_area_m2 = 0.0;
  double coverage_ratio = 0.0;
  // A plan of the rest of an interrupted run (PlanRest): covered_area_m2 and coverage_ratio are
  // of what was covered before and by the plan together; these of each alone.
  double covered_before_m2 = 0.0;
  double covered_by_rest_m2 = 0.0;
};

struct PlanMetrics {
  double pour_area_m2 = 0.0;
  double reachable_area_m2 = 0.0;
  double edge_band_area_m2 = 0.0;
  double covered_area_m2 = 0.0;
  double coverage_ratio = 0.0;
  std::vector<PassMetrics> passes;
  double path_length_m = 0.0;
  double duration_s = 0.0;
  int lane_count = 0;
  int turn_count = 0;
  // Segments of role lift (the slab in pieces the machine cannot drive between).
  int lift_count = 0;
  // A true lower bound on the duration of any complete plan (each pass sweeping min_coverage of
  // the reachable region): per pass, (min_coverage × reachable area − the discs' standing
  // footprint) / (2·R2·S), S the bound on the disc centres' speed sum
  // (dynamics::DiscSpeedSumBound); summed over passes. docs/design.md, "Ideal and lower bound".
  double lower_bound_duration_s = 0.0;
  // Overlap-aware ideal: reachable area / (lane spacing × v_max) per pass, summed; an estimate
  // of a good plan's duration, not a bound (a plan may beat it: an edging run sweeps a full
  // swath, not a half-overlapped one).
  double ideal_duration_s = 0.0;
  double planning_time_s = 0.0;
};

// Where a plan takes over from an interrupted run (`trowel resume`; planner/resume.h reads the
// run's log into one).
struct Resumption {
  dynamics::State start;      // where the machine stands: the rest starts there, at rest
  int first_pass = 0;         // the pass it was on; earlier passes are not driven again
  double resumed_at_s = 0.0;  // the interrupted plan's clock at the log's last pose
  CoveredBefore before;       // what its discs swept, and what was finished by other means
  // The interrupted plan from the last pose on (from the last where the machine still followed
  // it, within 10 cm, if it was pushed aside after): its segments that start then or later, each
  // with the state it starts in (the plan's sample there). Where one of them starts at rest in
  // the interrupted pass, the rest may go there and play the plan on (PlanRest); empty: not.
  std::vector<PlanSegment> continuation;
  std::vector<dynamics::State> continuation_starts;
  // What the interrupted plan says each pass covers; empty: not known. A pass it had done with
  // (no segment of it in `continuation`) short of the target (a corridor's ends without turns in
  // place) is not driven again where the log holds about as much of it.
  std::vector<double> plan_pass_ratios;
};

// A part of the site the plan leaves out, and why.
struct PlanIssue {
  int pass = 0;   // −1: about the whole plan (the check's verdict)
  int cell = -1;  // −1: not about one cell
  std::string message;
};

// Whether a plan does what it was asked: complete iff it has at least one segment, every pass
// covers at least PlanOptions::min_coverage of the reachable region, and CheckPlan with that
// threshold passes it. An incomplete plan is still a plan (written, returned); its `issues` say
// what falls short.
enum class PlanStatus { kComplete, kIncomplete };
const char* PlanStatusName(PlanStatus s);  // "complete", "incomplete"

struct Plan {
  std::string site_name;
  PlanStatus status = PlanStatus::kIncomplete;
  std::string status_message;  // one line: why complete, or the first shortfall and their count
  dynamics::Machine machine;
  PlanOptions options;
  double lane_speed_mps = 0.0;  // in force
  dynamics::State start;
  PlanMetrics metrics;
  std::vector<PlanSegment> segments;
  std::vector<dynamics::Sample> trajectory;
  std::vector<int> sample_pass;     // pass of the segment each trajectory sample belongs to
  coverage::CoveragePlan coverage;  // region, edge bands, cells, lanes (for pictures and checks)
  std::vector<PlanIssue> issues;
  // Set for a plan of the rest of an interrupted run (PlanRest): what it takes over from. Its
  // clock starts at 0 at the resumption.
  std::optional<Resumption> resumed;
};

// Progress of a long plan: fraction in [0, 1] and the stage. Return false to cancel.
//
// PlanSite calls it at the start of each stage ("coverage", "routes", "pass k of n",
// "simulation", "verification", "done") and polls it again before each unit of work inside
// them: each sweep direction coverage decomposes and each pass it lays lanes on
// (CoverageOptions::checkpoint), each route-time query of cell ordering and of strip joining,
// each stop of a pass's tour, each lane driven, each mop-up target, each update of a pass's
// coverage raster. Every poll is a call (no clock decides), so the sequence of calls depends on
// the inputs alone. The call that returns false is the last: PlanSite throws PlanCancelled from
// it, before any further unit of work. Not polled inside: the reachable region, the route
// graph's construction and the final verification raster, each one step of its stage.
using PlanProgress = std::function<bool(double fraction, const std::string& stage)>;

class PlanCancelled : public std::runtime_error {
 public:
  PlanCancelled() : std::runtime_error("planning cancelled") {}
};

// Plans a validated site. Parts that cannot be covered become issues, not errors.
// @throws std::invalid_argument for invalid options or machine, or an entry where the machine
// does not fit (its centre outside the admissible region: a disc would be off the slab or over an
// obstacle); PlanCancelled if progress said so.
Plan PlanSite(const coverage::Site& site, const dynamics::Machine& machine,
              const PlanOptions& options, const PlanProgress& progress = {});

// Plans the rest of an interrupted run: from where the machine stands (resume.start, at rest;
// a logged pose up to 1 cm outside the admissible centres, tracking noise at a lane's end, is
// moved onto them), the passes from resume.first_pass on, each without what resume.before
// covered of it already; passes before it are not driven again. In the interrupted pass the
// interrupted plan itself, taken up again where the machine can join it (resume.continuation),
// is one more layout, kept where it is the fastest that finishes the pass. The same layouts, checks
// and status as PlanSite, each pass judged on what was covered before and by the rest together. A
// (piece, pass) finished before is not driven; with nothing left the plan has no segment, one
// sample where the machine stands, and is complete.
// @throws as PlanSite, and std::invalid_argument where the machine stands off the admissible
// centres (a disc off the slab or over an obstacle) or resume.first_pass is not a pass.
Plan PlanRest(const coverage::Site& site, const dynamics::Machine& machine,
              const PlanOptions& options, const Resumption& resume,
              const PlanProgress& progress = {});

// What `CheckPlan` (check.h) needs of a plan, taken from the plan itself.
PlanRecord RecordOf(const Plan& plan);

// PlanMetrics::lower_bound_duration_s: no plan of this machine sweeps `area_m2` (the part of the
// reachable region each pass must cover) `passes` times in less (0 if the speed bound is not
// finite).
double LowerBoundDuration_s(const dynamics::Machine& machine, double area_m2, int passes);

// Coverage footprint of a machine.
coverage::Footprint CoverageFootprintOf(const dynamics::Machine& machine);

}  // namespace trowel::planner
