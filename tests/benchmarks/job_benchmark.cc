// Scheduling a finishing job: a 10,000 m² slab (125 × 80 m, 16 columns on a 25 × 16 m grid) in
// six zones placed half an hour apart, four machines at its corners, windows 2–6 h and 3–8 h
// after placing. Reports the makespan and whether the schedule is complete next to the time.
#include <benchmark/benchmark.h>

#include <string>

#include "planner/job.h"

namespace {

using trowel::coverage::Obstacle;
using trowel::coverage::Point2;
using trowel::coverage::PolygonWithHoles;
using trowel::planner::Job;
using trowel::planner::JobMachine;
using trowel::planner::JobZone;

PolygonWithHoles Box(double x0, double y0, double x1, double y1) {
  PolygonWithHoles p;
  p.outer.points = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  return p;
}

Job TenThousandSquareMetres() {
  Job job;
  job.name = "10,000 m2 in six zones";
  job.site.name = "deck";
  job.site.pour = Box(0, 0, 125, 80);
  for (int i = 1; i <= 4; ++i)
    for (int j = 1; j <= 4; ++j) {
      Obstacle o;
      o.name = "C" + std::to_string(i) + std::to_string(j);
      const double x = 25.0 * i, y = 16.0 * j;
      o.polygon = Box(x - 0.3, y - 0.3, x + 0.3, y + 0.3);
      o.centre = {x, y};
      o.clearance_m = 0.2;
      job.site.obstacles.push_back(o);
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) {
      JobZone z;
      z.name = "Z" + std::to_string(2 * i + j + 1);
      z.polygon = Box(125.0 / 3 * i, 40.0 * j, 125.0 / 3 * (i + 1), 40.0 * (j + 1));
      z.placed_at_s = 1800.0 * (2 * i + j);
      job.zones.push_back(z);
    }
  job.passes = {{"float", 7200, 21600}, {"trowel", 10800, 28800}};
  const Point2 corners[] = {{2, 2}, {123, 78}, {123, 2}, {2, 78}};
  for (int m = 0; m < 4; ++m) {
    JobMachine jm;
    jm.name = "T" + std::to_string(m + 1);
    jm.entry = {corners[m].x_m, corners[m].y_m, 0.0};
    job.machines.push_back(jm);
  }
  job.options.passes = 2;
  return job;
}

void BM_ScheduleTenThousandSquareMetresSixZonesFourMachines(benchmark::State& state) {
  const Job job = TenThousandSquareMetres();
  double makespan = 0.0, complete = 0.0, issues = 0.0;
  for (auto _ : state) {
    const trowel::planner::Schedule s = trowel::planner::ScheduleJob(job);
    makespan = s.metrics.makespan_s;
    complete = s.status == trowel::planner::ScheduleStatus::kComplete ? 1.0 : 0.0;
    issues = static_cast<double>(s.issues.size());
  }
  state.counters["makespan_s"] = makespan;
  state.counters["complete"] = complete;
  state.counters["issues"] = issues;
}
BENCHMARK(BM_ScheduleTenThousandSquareMetresSixZonesFourMachines)
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
