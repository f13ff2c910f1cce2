// libFuzzer target: the whole pipeline, site text → coverage → plan → independent check.
//
// The bytes are read as a site file (GeoJSON); sites the reader rejects stop there (the site
// reader target covers them). Accepted sites larger than a few metres, or with more than a few
// dozen vertices, are skipped too: a plan of such a site takes seconds, and a fuzzer needs
// thousands of cheap runs. Every small valid site must then plan without an exception (a site
// that cannot be covered is a plan with issues, not a failure; only an entry where the machine
// does not fit, a slab it fits nowhere on, and, without rotation in place (half the inputs),
// a slab with no headland layout are refused), and the plan must keep the promise of
// docs/design.md as `trowel check` judges it: its commands replay to its trajectory, samples
// are dense enough, no disc leaves the slab or touches an obstacle, and a plan made without
// rotation in place has none. A broken promise aborts.
//
// Planning is not given a time budget here on purpose: a site that makes it loop or crawl must
// show up as a libFuzzer timeout (-timeout), not be cut short and pass.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

#include "coverage/site.h"
#include "planner/check.h"
#include "planner/plan.h"

namespace {

using trowel::coverage::Point2;
using trowel::coverage::Ring;
using trowel::coverage::Site;

// A site is planned only if everything of it fits in this square and has at most this many
// vertices (a round column counts its polygon's sides) and obstacles.
constexpr double kMaxSide_m = 8.0;
constexpr size_t kMaxVertices = 48;
constexpr size_t kMaxObstacles = 6;

void Require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "pipeline broke its promise: %s\n", what);
  std::abort();
}

struct Bounds {
  double min_x = std::numeric_limits<double>::infinity(), min_y = min_x;
  double max_x = -min_x, max_y = -min_x;
  void Add(Point2 p) {
    min_x = std::min(min_x, p.x_m);
    max_x = std::max(max_x, p.x_m);
    min_y = std::min(min_y, p.y_m);
    max_y = std::max(max_y, p.y_m);
  }
  void Add(const Ring& ring) {
    for (const Point2& p : ring.points) Add(p);
  }
};

bool SmallEnough(const Site& site) {
  if (site.obstacles.size() > kMaxObstacles) return false;
  Bounds bounds;
  size_t vertices = site.pour.outer.points.size();
  bounds.Add(site.pour.outer);
  for (const Ring& hole : site.pour.holes) vertices += hole.points.size();
  for (const auto& obstacle : site.obstacles) {
    const auto shape = trowel::coverage::ObstacleShape(obstacle);
    bounds.Add(shape.outer);
    vertices += shape.outer.points.size();
    for (const Ring& hole : shape.holes) vertices += hole.points.size();
  }
  if (site.exit) bounds.Add(*site.exit);
  return vertices <= kMaxVertices && bounds.max_x - bounds.min_x <= kMaxSide_m &&
         bounds.max_y - bounds.min_y <= kMaxSide_m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  const auto site = trowel::coverage::ReadSite(text, &error);
  if (!site || !SmallEnough(*site)) return 0;

  const trowel::dynamics::Machine machine;  // the paper reference
  // One pass: a second is the same code at 90° (the direction search already tries many
  // angles), and halving each run's cost doubles what the fuzzer gets to try.
  trowel::planner::PlanOptions options;
  options.passes = 1;
  // Half the inputs (by the parity of their length) are planned without rotation in place.
  options.rotation_in_place = size % 2 == 0;
  trowel::planner::Plan plan;
  try {
    plan = trowel::planner::PlanSite(*site, machine, options);
  } catch (const std::invalid_argument& e) {
    // The refusals a valid site can still get: an entry where this machine does not fit, or a
    // slab where it fits nowhere. (A slab in pieces is planned piece by piece, lifted between
    // them, in both modes, not refused.)
    const std::string why = e.what();
    Require(why.find("entry") != std::string::npos || why.find("fits nowhere") != std::string::npos,
            "a valid site is refused only for its entry or for having no room for the machine");
    return 0;
  }

  const auto& m = plan.metrics;
  Require(std::isfinite(m.duration_s) && m.duration_s >= 0.0, "finite duration");
  Require(std::isfinite(m.path_length_m) && m.path_length_m >= 0.0, "finite path length");
  Require(m.coverage_ratio >= 0.0 && m.coverage_ratio <= 1.0 + 1e-9, "coverage ratio in [0, 1]");
  Require(!plan.trajectory.empty(), "a plan has a trajectory");

  const trowel::planner::CheckReport report =
      trowel::planner::CheckPlan(*site, trowel::planner::RecordOf(plan));
  if (!report.replay_ok || !report.sampling_ok || !report.contact_ok)
    std::fprintf(stderr, "check: replay %d (%g m), sampling %d (%g s), contact %d: %s\n",
                 report.replay_ok, report.max_replay_error_m, report.sampling_ok,
                 report.max_sample_spacing_s, report.contact_ok, report.first_violation.c_str());
  // A plan with no segment (a machine set down where, without turning in place, no move fits)
  // has nothing for the check to replay, and it must say it is incomplete; its start pose is an
  // entry the planner has already found admissible (or it would have been refused above).
  Require(!plan.segments.empty() || plan.status == trowel::planner::PlanStatus::kIncomplete,
          "a plan without segments is incomplete");
  Require(plan.segments.empty() || report.replay_ok, "the commands replay to the trajectory");
  Require(plan.segments.empty() || report.sampling_ok,
          "samples at most 0.1 s apart and at every boundary");
  Require(plan.segments.empty() || report.contact_ok,
          "no disc leaves the slab or touches an obstacle");
  Require(report.turning_ok, "no turn in place in a plan made without them");
  // A complete plan is one the check passes (with the plan's own threshold, the default here).
  Require(plan.status != trowel::planner::PlanStatus::kComplete || report.ok(),
          "a plan said complete passes the check");
  Require(plan.status != trowel::planner::PlanStatus::kComplete ||
              m.duration_s >= m.lower_bound_duration_s,
          "no complete plan takes less than the lower bound");
  return 0;
}
