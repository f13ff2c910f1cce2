// The whole planner on the 72 × 48 m warehouse bay with 15 columns (maps/warehouse_bay.geojson):
// coverage, routes, cell order, lag-realised commands, simulation and verification.
#include <benchmark/benchmark.h>

#include <stdexcept>

#include "coverage/site.h"
#include "planner/plan.h"

namespace trowel::planner {
namespace {

coverage::Site Bay() {
  std::string error;
  auto site = coverage::ReadSiteFile(std::string(TROWEL_SOURCE_DIR) + "/maps/warehouse_bay.geojson",
                                     &error);
  if (!site) throw std::runtime_error(error);
  return *site;
}

void BM_PlanWarehouseBayTwoPasses(benchmark::State& state) {
  const coverage::Site site = Bay();
  double over_ideal = 0.0, over_bound = 0.0;
  for (auto _ : state) {
    const Plan plan = PlanSite(site, dynamics::Machine{}, PlanOptions{});
    over_ideal = plan.metrics.duration_s / plan.metrics.ideal_duration_s;
    over_bound = plan.metrics.duration_s / plan.metrics.lower_bound_duration_s;
    benchmark::DoNotOptimize(plan.segments.data());
  }
  state.counters["duration_over_ideal"] = over_ideal;
  state.counters["duration_over_lower_bound"] = over_bound;
}
BENCHMARK(BM_PlanWarehouseBayTwoPasses)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace trowel::planner

BENCHMARK_MAIN();
