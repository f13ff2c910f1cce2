// Simulator throughput: RK4 steps per second on one core.
#include <benchmark/benchmark.h>

#include "dynamics/simulator.h"

namespace trowel::dynamics {
namespace {

// Stepping one held command, as plan replay and calibration do.
void BM_PropagateArc(benchmark::State& state) {
  const Machine m;
  const DiscCommand arc{-1.5 * kPi / 180, -3 * kPi / 180, kPi, -kPi};
  const long steps = state.range(0);
  for (auto _ : state) {
    const State end = Propagate(m, State{}, arc, 0.01 * static_cast<double>(steps));
    benchmark::DoNotOptimize(end);
  }
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PropagateArc)->Arg(1000)->Arg(100000);

// The full simulator with a sample recorded at every step and a command change every second.
void BM_SimulateRecorded(benchmark::State& state) {
  const Machine m;
  std::vector<HeldCommand> schedule;
  for (int i = 0; i < 100; ++i) {
    const double a = (i % 7 - 3) * 1.0e-2, b = (i % 5 - 2) * 1.5e-2;
    schedule.push_back({{a, b, kPi, -kPi}, 1.0});
  }
  for (auto _ : state) {
    auto samples = Simulate(m, State{}, schedule, {});
    benchmark::DoNotOptimize(samples.data());
  }
  state.counters["steps_per_s"] =
      benchmark::Counter(10000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SimulateRecorded);

}  // namespace
}  // namespace trowel::dynamics

BENCHMARK_MAIN();
