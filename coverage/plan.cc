#include "coverage/plan.h"

#include <cmath>
#include <stdexcept>

namespace trowel::coverage {

bool CoverageOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (passes < 1 || passes > 32) return fail("passes must be 1..32, got " + std::to_string(passes));
  LaneOptions lane_options;
  lane_options.overlap = overlap;
  if (!lane_options.IsValid(error)) return false;
  if (sweep_angle_rad && !std::isfinite(*sweep_angle_rad))
    return fail("sweep angle must be finite");
  if (!std::isfinite(clearance_m) || clearance_m < 0.0 || clearance_m > 1.0)
    return fail("clearance must be between 0 and 1 m");
  return true;
}

int CoveragePlan::cell_count() const {
  int n = 0;
  for (const PassPlan& p : passes) n += static_cast<int>(p.decomposition.cells.size());
  return n;
}

int CoveragePlan::lane_count() const {
  int n = 0;
  for (const PassPlan& p : passes) n += static_cast<int>(p.lanes.size());
  return n;
}

CoveragePlan PlanCoverage(const Site& site, const Footprint& footprint,
                          const CoverageOptions& options) {
  std::string error;
  if (!footprint.IsValid(&error)) throw std::invalid_argument("PlanCoverage: " + error);
  if (!options.IsValid(&error)) throw std::invalid_argument("PlanCoverage: " + error);
  LaneOptions lane_options;
  lane_options.overlap = options.overlap;

  CoveragePlan plan;
  plan.region = ReachableRegion(site, footprint, options.clearance_m);
  double angle = options.sweep_angle_rad.value_or(0.0);
  if (!options.sweep_angle_rad) {
    plan.sweep_search = BestSweepAngle(plan.region.reachable, plan.region.admissible_centres,
                                       footprint, lane_options, options.checkpoint);
    angle = plan.sweep_search->best_sweep_angle_rad;
  }
  std::vector<Lane> all;
  std::vector<Link> all_links;
  std::vector<PerimeterRun> all_runs;
  for (int k = 0; k < options.passes; ++k) {
    if (options.checkpoint) options.checkpoint();
    PassPlan pass;
    pass.pass = k;
    pass.sweep_angle_rad = WrapAngle(angle + (options.cross_passes ? k * M_PI / 2.0 : 0.0));
    // The search has already decomposed exactly at its best angle.
    if (plan.sweep_search && pass.sweep_angle_rad == plan.sweep_search->best_sweep_angle_rad &&
        !plan.sweep_search->best_decomposition.cells.empty())
      pass.decomposition = plan.sweep_search->best_decomposition;
    else
      pass.decomposition =
          DecomposeRegion(plan.region.reachable, pass.sweep_angle_rad, {footprint.swath_width_m()});
    pass.lanes =
        LayLanes(pass.decomposition, plan.region.admissible_centres, footprint, lane_options, k);
    pass.links = LinkLanes(pass.lanes, plan.region.admissible_centres);
    all.insert(all.end(), pass.lanes.begin(), pass.lanes.end());
    if (options.perimeter_runs)
      pass.perimeter_runs = PerimeterRuns(plan.region.admissible_centres, k);
    all_links.insert(all_links.end(), pass.links.begin(), pass.links.end());
    all_runs.insert(all_runs.end(), pass.perimeter_runs.begin(), pass.perimeter_runs.end());
    plan.passes.push_back(std::move(pass));
  }
  if (!options.verify_lanes) return plan;
  plan.lane_coverage = LaneCoverage(plan.region.reachable, all, all_links, all_runs, footprint);
  plan.lanes_only_coverage = LaneCoverage(plan.region.reachable, all, {}, {}, footprint);
  // A pass without lanes (a slab too small for the machine) still gets its entry.
  for (CoverageReport* report : {&plan.lane_coverage, &plan.lanes_only_coverage})
    for (int k = static_cast<int>(report->passes.size()); k < options.passes; ++k)
      report->passes.push_back({k, 0.0, 0.0});
  return plan;
}

}  // namespace trowel::coverage
