// The coverage pipeline in one call: site -> reachable region -> cells -> lanes, per pass.
//
//   r = ReachableRegion(site, footprint)                        region.h
//   s = BestSweepAngle(r.reachable, r.admissible_centres, ...)   sweep_direction.h
//   for each pass k (lanes at 90° to pass k-1 by default, site practice):
//     d      = DecomposeRegion(r.reachable, angle_k, {swath})     decomposition.h
//     lanes += LayLanes(d, r.admissible_centres, footprint, ...)  lanes.h
//     links += LinkLanes(lanes, r.admissible_centres)             lanes.h
//     runs  += PerimeterRuns(r.admissible_centres, k)             lanes.h
//   c = LaneCoverage(r.reachable, lanes, links, runs, footprint)  verification.h
//
// Each stage is a free function on plain values and can be called on its own; PlanCoverage only
// strings them together for the CLI and the planner.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "coverage/decomposition.h"
#include "coverage/footprint.h"
#include "coverage/lanes.h"
#include "coverage/region.h"
#include "coverage/site.h"
#include "coverage/sweep_direction.h"
#include "coverage/verification.h"

namespace trowel::coverage {

struct CoverageOptions {
  // Finishing passes over the slab. Default 2: a float pass and a finish pass, as on site.
  int passes = 2;
  // Lane overlap as a fraction of the swath width (LaneOptions). Default 0.5.
  double overlap = 0.5;
  // Default true: pass k runs at 90° to pass k-1 (cross-trowelling, site practice). False: every
  // pass runs in the first pass's direction.
  bool cross_passes = true;
  // Lane direction of pass 0, radians in the site frame. Unset (default): BestSweepAngle.
  std::optional<double> sweep_angle_rad;
  // Default true: each pass also drives once around every ring of the admissible centres
  // (PerimeterRuns, the edging run), finishing the scallops that lane ends leave along edges.
  bool perimeter_runs = true;
  // Default true: fill lane_coverage and lanes_only_coverage (two raster passes over the
  // region). The planner, which verifies the driven trajectory instead, turns this off.
  bool verify_lanes = true;
  // Planned clearance (ReachableRegion's margin_m): every disc of a machine on the admissible
  // centres stays at least this far from the slab's edges, blockouts and grown obstacles.
  // Default 0: the region as the machine's geometry allows it.
  double clearance_m = 0.0;
  // Called between stages (each direction tried, each pass); it may throw to abandon the run,
  // which is how a cancelled plan stops promptly. Unset: never called.
  std::function<void()> checkpoint;

  bool IsValid(std::string* error) const;  // 1 <= passes <= 32, overlap in [0, 1), finite angle,
                                           // clearance in [0, 1] m
};

struct PassPlan {
  int pass = 0;
  double sweep_angle_rad = 0.0;  // in (−π, π] (WrapAngle)
  Decomposition decomposition;
  std::vector<Lane> lanes;
  std::vector<Link> links;                   // LinkLanes(lanes, admissible centres)
  std::vector<PerimeterRun> perimeter_runs;  // empty unless options.perimeter_runs
};

struct CoveragePlan {
  Reachability region;
  // Set when options.sweep_angle_rad was unset.
  std::optional<SweepSearch> sweep_search;
  std::vector<PassPlan> passes;
  // Raster coverage of all lanes', links' and perimeter runs' swaths, per pass and overall.
  CoverageReport lane_coverage;
  // The same for the lanes alone, without links.
  CoverageReport lanes_only_coverage;

  int cell_count() const;  // over all passes
  int lane_count() const;  // over all passes
};

// @throws std::invalid_argument if the footprint or options are not valid.
CoveragePlan PlanCoverage(const Site& site, const Footprint& footprint,
                          const CoverageOptions& options);

}  // namespace trowel::coverage
