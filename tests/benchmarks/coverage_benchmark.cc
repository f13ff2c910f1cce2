// Speed of the coverage stages on the 72 x 48 m warehouse bay with 15 columns (maps/).
// Targets (issue "Coverage"): decomposition and lanes of a pass <= 50 ms; verifying one full
// pass of the bay <= 200 ms. Run: build/tests/benchmarks/trowel_coverage_benchmark
#include <benchmark/benchmark.h>

#include <stdexcept>
#include <string>

#include "coverage/decomposition.h"
#include "coverage/lanes.h"
#include "coverage/region.h"
#include "coverage/site.h"
#include "coverage/sweep_direction.h"
#include "coverage/verification.h"
#include "tests/coverage/trajectories.h"

namespace {

using namespace trowel::coverage;

const Site& Bay() {
  static const Site site = [] {
    std::string error;
    auto s = ReadSiteFile(std::string(TROWEL_SOURCE_DIR) + "/maps/warehouse_bay.geojson", &error);
    if (!s) throw std::runtime_error(error);
    return *s;
  }();
  return site;
}

const Reachability& BayRegion() {
  static const Reachability region = ReachableRegion(Bay(), Footprint{});
  return region;
}

void BM_ReachableRegion(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(ReachableRegion(Bay(), Footprint{}));
}
BENCHMARK(BM_ReachableRegion)->Unit(benchmark::kMillisecond);

// One pass: boustrophedon cells for a direction, then the lanes and their links.
void BM_DecomposeAndLayLanes(benchmark::State& state) {
  const Reachability& region = BayRegion();
  const Footprint footprint;
  const double angle = state.range(0) * M_PI / 180.0;
  size_t lanes = 0, cells = 0;
  for (auto _ : state) {
    const Decomposition d = DecomposeRegion(region.reachable, angle, {footprint.swath_width_m()});
    const std::vector<Lane> laid = LayLanes(d, region.admissible_centres, footprint, LaneOptions{});
    benchmark::DoNotOptimize(LinkLanes(laid, region.admissible_centres));
    lanes = laid.size();
    cells = d.cells.size();
  }
  state.counters["cells"] = static_cast<double>(cells);
  state.counters["lanes"] = static_cast<double>(lanes);
}
BENCHMARK(BM_DecomposeAndLayLanes)->Arg(0)->Arg(90)->Arg(30)->Unit(benchmark::kMillisecond);

void BM_BestSweepAngle(benchmark::State& state) {
  const Reachability& region = BayRegion();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        BestSweepAngle(region.reachable, region.admissible_centres, Footprint{}, LaneOptions{}));
}
BENCHMARK(BM_BestSweepAngle)->Unit(benchmark::kMillisecond);

// A full pass driven at 0.5 m/s sampled every 0.1 s (the plan's sampling), turning in place
// between lanes: ~10^5 poses, each sweeping both discs.
void BM_VerifyOnePass(benchmark::State& state) {
  const Reachability& region = BayRegion();
  const Footprint footprint;
  const Decomposition d = DecomposeRegion(region.reachable, 0.0, {footprint.swath_width_m()});
  const std::vector<Lane> lanes = LayLanes(d, region.admissible_centres, footprint, LaneOptions{});
  const std::vector<TimedPose> poses = testing::DriveLanes(lanes, 0.5, 0.1, 0.05);
  double ratio = 0.0;
  for (auto _ : state) ratio = VerifyCoverage(region.reachable, poses, footprint).coverage_ratio;
  state.counters["poses"] = static_cast<double>(poses.size());
  state.counters["coverage"] = ratio;
}
BENCHMARK(BM_VerifyOnePass)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
