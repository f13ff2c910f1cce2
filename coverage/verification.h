// Coverage verification: how much of the reachable region a motion actually finishes.
//
// The planner's promise is "every reachable point is trowelled on every pass"; this checks it
// independently of how lanes were laid, from the motion alone: a trajectory (poses over time)
// swept by the footprint, or a set of lanes swept by their swaths. The default is a raster of at
// most 5 cm cells, which is fast enough to check a whole pour (a 72 × 48 m bay pass is ~10^5
// poses) and, as a test shows, within 0.5 % of the exact area; VerifyCoverageExact computes
// the same with CGAL's exact booleans on polygonal swaths, for small inputs and for that test.
//
// Swept shapes: between consecutive poses each disc moves straight from one centre to the next
// (samples are ≤ 0.1 s apart, docs/formats.md), sweeping a capsule of radius R2; that sweep counts
// for the earlier pose's pass. A lane is swept as driving it with the heading along it, plus the
// full turn in place (annulus |L-R2|..L+R2) that ends every lane; with 2L ≤ 2R2 that is the
// capsule of radius L + R2 about the lane. Links and perimeter runs (lanes.h) are driven with the
// heading along them.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "coverage/footprint.h"
#include "coverage/geometry.h"
#include "coverage/lanes.h"

namespace trowel::coverage {

// A trajectory sample: time, machine-centre pose (site frame) and the pass being finished.
struct TimedPose {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
  int pass = 0;  // 0-based; at most 32 passes
  // Set down here (a lift, or the first pose of a pass taken up again elsewhere): nothing is
  // swept from the pose before.
  bool set_down = false;
};

struct RasterOptions {
  // Side of a raster cell. Default 5 cm, the coarsest the accuracy claim above holds for.
  double cell_size_m = 0.05;
  bool IsValid(std::string* error) const;  // 0 < cell_size_m <= 0.05
};

struct PassCoverage {
  int pass = 0;
  double covered_area_m2 = 0.0;  // of the reachable region
  double coverage_ratio = 0.0;   // covered / reachable
};

struct CoverageReport {
  double reachable_area_m2 = 0.0;
  // Overall: covered by any pass.
  double covered_area_m2 = 0.0;
  double coverage_ratio = 0.0;
  // Passes 0 .. highest pass seen, each on its own.
  std::vector<PassCoverage> passes;
  // Reachable region that no pass covers (raster: staircase polygons along cell edges).
  Region uncovered;
  double uncovered_area_m2 = 0.0;
};

// Raster verification of a trajectory. Areas are ratios of raster cells times the exact area of
// the region, so a full cover reports exactly the region's area.
// @throws std::invalid_argument on an invalid footprint or options, or a pass outside 0..31.
CoverageReport VerifyCoverage(const Region& reachable, const std::vector<TimedPose>& trajectory,
                              const Footprint& footprint, const RasterOptions& options = {});

// VerifyCoverage built up as a trajectory grows: Extend marks what the new poses sweep, joined
// to the last pose of the previous call, and Report gives what VerifyCoverage would give for all
// poses so far (the same raster, cell for cell). For a planner that verifies a pass, adds a few
// moves and verifies again. Copies are deep: keep a blank one and copy it to start over.
// @throws std::invalid_argument as VerifyCoverage.
class TrajectoryCoverage {
 public:
  TrajectoryCoverage(const Region& reachable, const Footprint& footprint,
                     const RasterOptions& options = {});
  ~TrajectoryCoverage();
  TrajectoryCoverage(const TrajectoryCoverage& other);
  TrajectoryCoverage& operator=(const TrajectoryCoverage& other);

  void Extend(const std::vector<TimedPose>& poses);
  // Marks what has been swept so far (any continuation marks it again) and reports.
  CoverageReport Report();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Raster coverage of lanes' swaths (see above), of the links between them and of perimeter runs
// (each edge driven with the heading along it, turning in place at vertices), per pass.
CoverageReport LaneCoverage(const Region& reachable, const std::vector<Lane>& lanes,
                            const std::vector<Link>& links,
                            const std::vector<PerimeterRun>& perimeter_runs,
                            const Footprint& footprint, const RasterOptions& options = {});

// Exact counterpart of VerifyCoverage: the union of the swept capsules (circles as 96-gons) with
// CGAL booleans. Cost grows with the number of samples: meant for short trajectories.
CoverageReport VerifyCoverageExact(const Region& reachable,
                                   const std::vector<TimedPose>& trajectory,
                                   const Footprint& footprint);

}  // namespace trowel::coverage
