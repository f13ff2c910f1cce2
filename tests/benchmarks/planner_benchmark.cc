// The whole planner on the 72 × 48 m warehouse bay with 15 columns (maps/warehouse_bay.geojson):
// coverage, routes, cell order, lag-realised commands, simulation and verification; and the
// independent check of its plan (`trowel check` less reading the file); and the rest of its plan
// after an interruption.
#include <benchmark/benchmark.h>

#include <stdexcept>

#include "coverage/site.h"
#include "planner/check.h"
#include "planner/plan.h"
#include "planner/resume.h"
#include "tests/support/plan_logs.h"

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

// The check of the bay's two-pass plan (about 8,000 s of commands): the chained replay at the
// 0.01 s step with contact at every step, and the scanline coverage on 2 mm rows; the argument
// is CheckOptions::merge_deviation_m in µm (the default 1000, and a finer one for comparison).
void BM_CheckWarehouseBayTwoPasses(benchmark::State& state) {
  const coverage::Site site = Bay();
  const PlanRecord record = RecordOf(PlanSite(site, dynamics::Machine{}, PlanOptions{}));
  CheckOptions options;
  options.merge_deviation_m = 1e-6 * static_cast<double>(state.range(0));
  double coverage = 0.0;
  for (auto _ : state) {
    const CheckReport r = CheckPlan(site, record, options);
    if (!r.ok()) throw std::runtime_error("the bay's plan fails the check: " + r.first_violation);
    coverage = r.coverage_ratio;
  }
  state.counters["commands_s"] = record.segments.back().start_s + record.segments.back().duration_s;
  state.counters["coverage_ratio"] = coverage;
}
BENCHMARK(BM_CheckWarehouseBayTwoPasses)
    ->Arg(1000)
    ->Arg(250)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// The rest of the bay's plan interrupted at the argument's per cent of its time (PlanRest, as
// `trowel resume` runs it, less reading the files): the log read (glitches dropped), what each
// pass has left measured, and the rest planned, the interrupted pass taken up again.
void BM_PlanRestWarehouseBay(benchmark::State& state) {
  const coverage::Site site = Bay();
  const dynamics::Machine machine;
  const PlanOptions options;
  const Plan plan = PlanSite(site, machine, options);
  testing::RunLogOptions lo;
  lo.stop_at_s = 0.01 * static_cast<double>(state.range(0)) * plan.metrics.duration_s;
  const std::string text = testing::MakeRunLog(testing::ForLog(plan), lo);
  const InterruptedPlan interrupted = testing::InterruptedOf(plan, options.passes);
  double over_left = 0.0;
  for (auto _ : state) {
    std::string error;
    const std::optional<ResumeLog> log = ParseResumeLog(text, "run.csv", &error);
    if (!log) throw std::runtime_error(error);
    const Resumption resume = ResumptionFromLog(*log, interrupted, site, machine, {}, nullptr);
    const Plan rest = PlanRest(site, machine, options, resume);
    if (rest.status != PlanStatus::kComplete) throw std::runtime_error(rest.status_message);
    over_left = rest.metrics.duration_s / (plan.metrics.duration_s - resume.resumed_at_s);
    benchmark::DoNotOptimize(rest.segments.data());
  }
  state.counters["rest_over_time_left"] = over_left;
}
BENCHMARK(BM_PlanRestWarehouseBay)->Arg(50)->Arg(90)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace trowel::planner

BENCHMARK_MAIN();
