// Route planner speed (planner/routes.h): graph build once per map, and one query, on every map
// of maps/; the figure is the query median on the warehouse bay (72 x 48 m, 15 columns).
// Queries are seeded pairs of interior poses, cycled through so each iteration plans a
// different route.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "coverage/region.h"
#include "coverage/site.h"
#include "dynamics/steady_state.h"
#include "planner/plan.h"
#include "planner/routes.h"

namespace {

using trowel::coverage::Point2;
using trowel::coverage::Pose2;
namespace coverage = trowel::coverage;
namespace planner = trowel::planner;

const coverage::Region& Admissible(const std::string& map) {
  static std::vector<std::pair<std::string, coverage::Region>> cache;
  for (const auto& [name, region] : cache)
    if (name == map) return region;
  std::string error;
  const auto site =
      coverage::ReadSiteFile(std::string(TROWEL_SOURCE_DIR) + "/maps/" + map + ".geojson", &error);
  if (!site) throw std::runtime_error(error);
  const coverage::Footprint footprint = planner::CoverageFootprintOf(trowel::dynamics::Machine{});
  cache.emplace_back(map, coverage::ReachableRegion(*site, footprint).admissible_centres);
  return cache.back().second;
}

const char* const kMaps[] = {"curved_edge",  "deck_with_holes", "l_shape",
                             "narrow_strip", "rectangle",       "warehouse_bay"};

void BM_RouteGraphBuild(benchmark::State& state) {
  const coverage::Region& region = Admissible(kMaps[state.range(0)]);
  const auto options = planner::RouteOptions::ForMachine(trowel::dynamics::Machine{});
  int nodes = 0, edges = 0;
  for (auto _ : state) {
    const planner::RoutePlanner p(region, options);
    nodes = p.node_count();
    edges = p.edge_count();
    benchmark::DoNotOptimize(nodes);
  }
  state.SetLabel(kMaps[state.range(0)]);
  state.counters["nodes"] = nodes;
  state.counters["edges"] = edges;
}
BENCHMARK(BM_RouteGraphBuild)->DenseRange(0, 5)->Unit(benchmark::kMillisecond);

// Seeded query poses: anywhere inside the region, or (on_boundary) on its rings, where lane
// ends and perimeter runs put them (the search then tries every corner from them).
std::vector<std::pair<Pose2, Pose2>> Queries(const coverage::Region& region, bool on_boundary) {
  std::mt19937_64 rng(7);
  const coverage::Box2 box = coverage::Bounds(region);
  std::uniform_real_distribution<double> ux(box.min_x_m, box.max_x_m), uy(box.min_y_m, box.max_y_m),
      uh(-3.14159, 3.14159), u01(0.0, 1.0);
  std::vector<const coverage::Ring*> rings;
  for (const auto& poly : region) {
    rings.push_back(&poly.outer);
    for (const auto& h : poly.holes) rings.push_back(&h);
  }
  auto pose = [&]() -> Pose2 {
    if (!on_boundary) return {ux(rng), uy(rng), uh(rng)};
    const auto& ring = *rings[std::uniform_int_distribution<size_t>(0, rings.size() - 1)(rng)];
    const size_t k = std::uniform_int_distribution<size_t>(0, ring.points.size() - 1)(rng);
    const Point2 a = ring.points[k], b = ring.points[(k + 1) % ring.points.size()];
    const double t = u01(rng);
    return {a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m), uh(rng)};
  };
  std::vector<std::pair<Pose2, Pose2>> queries;
  while (queries.size() < 64) {
    const Pose2 a = pose(), b = pose();
    if (on_boundary ||
        (coverage::Contains(region, {a.x_m, a.y_m}) && coverage::Contains(region, {b.x_m, b.y_m})))
      queries.push_back({a, b});
  }
  return queries;
}

void BM_RouteQuery(benchmark::State& state) {
  const coverage::Region& region = Admissible(kMaps[state.range(0)]);
  const planner::RoutePlanner p(region,
                                planner::RouteOptions::ForMachine(trowel::dynamics::Machine{}));
  const bool on_boundary = state.range(1) != 0;
  const auto queries = Queries(region, on_boundary);
  size_t k = 0;
  int found = 0;
  std::vector<double> ms;  // each query's own time, for the median the issue asks for
  for (auto _ : state) {
    const auto& [a, b] = queries[k++ % queries.size()];
    const auto t0 = std::chrono::steady_clock::now();
    const planner::Route r = p.Plan(a, b, true);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    found += r.found;
    benchmark::DoNotOptimize(r.time_s);
  }
  std::sort(ms.begin(), ms.end());
  state.SetLabel(std::string(kMaps[state.range(0)]) + (on_boundary ? " ends on boundary" : ""));
  state.counters["found_fraction"] =
      static_cast<double>(found) / static_cast<double>(state.iterations());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p90_ms"] = ms[ms.size() * 9 / 10];
  state.counters["max_ms"] = ms.back();
}
BENCHMARK(BM_RouteQuery)->ArgsProduct({{0, 1, 2, 3, 4, 5}, {0, 1}})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
