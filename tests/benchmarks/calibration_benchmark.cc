// Calibration time: fitting k and μ to 5 runs of 200 samples (20 s at 10 Hz), the budget
// being 200 ms. Covers the whole of Calibrate: every solver stage and the covariance.
#include <benchmark/benchmark.h>

#include "dynamics/calibration.h"
#include "tests/dynamics/synthetic_runs.h"

namespace trowel::dynamics {
namespace {

std::vector<CalibrationRun> Runs(bool noisy) {
  Machine truth;
  truth.mortar.stiffness_n_per_m3 = 1.6e5;
  truth.mortar.friction = 0.27;
  auto runs = testing::FiveRuns(truth);
  for (auto& run : runs) run.samples.resize(200);
  if (noisy) testing::AddNoise({0.01, 1.0 * testing::kDeg, 0.02, 0.5}, 1, &runs);
  return runs;
}

void Fit(benchmark::State& state, bool noisy) {
  const auto runs = Runs(noisy);
  const Machine start;
  int iterations = 0;
  for (auto _ : state) {
    const CalibrationResult r = Calibrate(start, runs);
    if (r.status != CalibrationStatus::kConverged) state.SkipWithError(r.message.c_str());
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.machine.mortar.stiffness_n_per_m3);
  }
  state.counters["solver_iterations"] = iterations;
}

void BM_Calibrate5x200NoiseFree(benchmark::State& state) { Fit(state, false); }
void BM_Calibrate5x200Noisy(benchmark::State& state) { Fit(state, true); }

BENCHMARK(BM_Calibrate5x200NoiseFree)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Calibrate5x200Noisy)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace trowel::dynamics

BENCHMARK_MAIN();
