// Must-show of issue 4 for transits: each route's time within 5 % of the exact optimum of the
// stop-turn-go model, on seeded query pairs over every map in maps/.
//
// The optimum is computed here by an independent exact search that shares no code with the
// planner: the admissible region itself (no margin, so its optimum is a lower bound on any
// route that keeps a margin), visibility tested brute-force between all ring vertices (not only
// reflex ones, no tangent filter, no grid) with a closed-region segment test, and Dijkstra over
// (predecessor, vertex) states with plain arrays and an indexed heap. A route of the planner
// with margin_m = 0.05 must come within 5 % of it; with margin 0 (1 µm) it must match it.
// Ten seeded queries per map and test by default; ROUTE_QUERIES=N runs N per map (the report's
// figures for 100 per map come from that).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "coverage/plan.h"
#include "coverage/region.h"
#include "coverage/site.h"
#include "dynamics/steady_state.h"
#include "planner/routes.h"
#include "tests/support/run_trowel.h"

namespace trowel::planner {
namespace {

using coverage::Point2;
using coverage::Pose2;
constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

double Cross(Point2 o, Point2 a, Point2 b) {
  return (a.x_m - o.x_m) * (b.y_m - o.y_m) - (a.y_m - o.y_m) * (b.x_m - o.x_m);
}
double Dist(Point2 a, Point2 b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }
double PointToSegment(Point2 p, Point2 a, Point2 b) {
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m, len2 = dx * dx + dy * dy;
  const double t =
      len2 > 0 ? std::clamp(((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / len2, 0.0, 1.0) : 0.0;
  return Dist(p, {a.x_m + t * dx, a.y_m + t * dy});
}
double Turn(double from, double to) {  // both in [-π, π]
  double d = to - from;
  if (d > kPi) d -= 2 * kPi;
  if (d < -kPi) d += 2 * kPi;
  return std::fabs(d);
}

// The exact stop-turn-go optimum over a region, by brute force.
class ExactSearch {
 public:
  explicit ExactSearch(const coverage::Region& region) : region_(region) {
    for (const auto& poly : region) {
      auto ring = [&](const coverage::Ring& r) {
        for (size_t k = 0; k < r.points.size(); ++k) {
          vertices_.push_back(r.points[k]);
          edges_.push_back({r.points[k], r.points[(k + 1) % r.points.size()]});
        }
      };
      ring(poly.outer);
      for (const auto& h : poly.holes) ring(h);
    }
    const size_t n = vertices_.size();
    neighbours_.resize(n);
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 1; j < n; ++j)
        if (Visible(vertices_[i], vertices_[j])) {
          neighbours_[i].push_back(static_cast<int>(j));
          neighbours_[j].push_back(static_cast<int>(i));
        }
  }

  double BoundaryDistance(Point2 p) const {
    double best = kInf;
    for (const auto& e : edges_) best = std::min(best, PointToSegment(p, e.a, e.b));
    return best;
  }
  bool InClosedRegion(Point2 p) const {
    return coverage::Contains(region_, p) || BoundaryDistance(p) < 1e-9;
  }

  // Whether segment pq lies in the closed region: no edge crosses it properly, and between the
  // boundary vertices it touches it is inside (or on the boundary).
  bool Visible(Point2 p, Point2 q) const {
    const double len = Dist(p, q);
    if (len == 0) return InClosedRegion(p);
    for (const auto& e : edges_) {
      const double eps = 1e-12 * len * Dist(e.a, e.b);
      const double o1 = Cross(p, q, e.a), o2 = Cross(p, q, e.b);
      const double o3 = Cross(e.a, e.b, p), o4 = Cross(e.a, e.b, q);
      if (((o1 > eps && o2 < -eps) || (o1 < -eps && o2 > eps)) &&
          ((o3 > eps && o4 < -eps) || (o3 < -eps && o4 > eps)))
        return false;
    }
    std::vector<double> cuts = {0.0, 1.0};
    for (const Point2& v : vertices_)
      if (PointToSegment(v, p, q) < 1e-9)
        cuts.push_back(((v.x_m - p.x_m) * (q.x_m - p.x_m) + (v.y_m - p.y_m) * (q.y_m - p.y_m)) /
                       (len * len));
    std::sort(cuts.begin(), cuts.end());
    for (size_t k = 1; k < cuts.size(); ++k) {
      if (cuts[k] - cuts[k - 1] < 1e-12) continue;
      const double t = 0.5 * (cuts[k] + cuts[k - 1]);
      if (!InClosedRegion({p.x_m + t * (q.x_m - p.x_m), p.y_m + t * (q.y_m - p.y_m)})) return false;
    }
    return true;
  }

  // Dijkstra over (predecessor, point) states. Points: vertices, then start (index n), then goal
  // (n + 1). The start state has the start heading; the terminal state adds the final turn.
  double Optimum(const Pose2& from, const Pose2& to, bool heading_matters, double v,
                 double w) const {
    const int n = static_cast<int>(vertices_.size());
    const int start = n, goal = n + 1, count = n + 2;
    std::vector<Point2> pts = vertices_;
    pts.push_back({from.x_m, from.y_m});
    pts.push_back({to.x_m, to.y_m});
    std::vector<std::vector<int>> adj(neighbours_.begin(), neighbours_.end());
    adj.resize(static_cast<size_t>(count));
    // Zero-length hops (an end on a vertex) would only add a turn in place: left out.
    auto hop = [&](int a, int b) { return Dist(pts[a], pts[b]) > 0 && Visible(pts[a], pts[b]); };
    if (hop(start, goal)) adj[start].push_back(goal);
    for (int i = 0; i < n; ++i) {
      if (hop(start, i)) adj[start].push_back(i);
      if (hop(i, goal)) adj[i].push_back(goal);
    }
    const double start_heading = std::remainder(from.heading_rad, 2 * kPi);
    const double goal_heading = std::remainder(to.heading_rad, 2 * kPi);
    auto bearing = [&](int a, int b) {
      return std::atan2(pts[b].y_m - pts[a].y_m, pts[b].x_m - pts[a].x_m);
    };
    // State id: pred * count + cur; pred == count stands for "at the start, start heading".
    const size_t states = static_cast<size_t>(count + 1) * count + 1;
    const size_t terminal = states - 1;
    std::vector<double> dist(states, kInf);
    std::vector<int> heap, pos(states, -1);
    auto less = [&](int a, int b) {
      return dist[static_cast<size_t>(a)] < dist[static_cast<size_t>(b)];
    };
    auto sift_up = [&](int i) {
      while (i > 0 && less(heap[i], heap[(i - 1) / 2])) {
        std::swap(heap[i], heap[(i - 1) / 2]);
        pos[heap[i]] = i;
        pos[heap[(i - 1) / 2]] = (i - 1) / 2;
        i = (i - 1) / 2;
      }
    };
    auto sift_down = [&](int i) {
      for (;;) {
        int m = i;
        const int l = 2 * i + 1, r = 2 * i + 2, size = static_cast<int>(heap.size());
        if (l < size && less(heap[l], heap[m])) m = l;
        if (r < size && less(heap[r], heap[m])) m = r;
        if (m == i) return;
        std::swap(heap[i], heap[m]);
        pos[heap[i]] = i;
        pos[heap[m]] = m;
        i = m;
      }
    };
    auto relax = [&](size_t s, double d) {
      if (d >= dist[s]) return;
      dist[s] = d;
      if (pos[s] < 0) {
        heap.push_back(static_cast<int>(s));
        pos[s] = static_cast<int>(heap.size()) - 1;
      }
      sift_up(pos[s]);
    };
    relax(static_cast<size_t>(count) * count + start, 0.0);
    while (!heap.empty()) {
      const int s = heap.front();
      heap.front() = heap.back();
      pos[heap.front()] = 0;
      heap.pop_back();
      pos[s] = -2;
      if (!heap.empty()) sift_down(0);
      if (static_cast<size_t>(s) == terminal) return dist[terminal];
      const int pred = s / count, cur = s % count;
      const double heading = pred == count ? start_heading : bearing(pred, cur);
      for (int next : adj[cur]) {
        if (next == start) continue;
        const double b = bearing(cur, next);
        double d = dist[s] + Turn(heading, b) / w + Dist(pts[cur], pts[next]) / v;
        if (next == goal) {
          relax(terminal, d + (heading_matters ? Turn(b, goal_heading) / w : 0.0));
        } else {
          relax(static_cast<size_t>(cur) * count + next, d);
        }
      }
    }
    return kInf;
  }

  const std::vector<Point2>& vertices() const { return vertices_; }

 private:
  struct Edge {
    Point2 a, b;
  };
  const coverage::Region& region_;
  std::vector<Point2> vertices_;
  std::vector<Edge> edges_;
  std::vector<std::vector<int>> neighbours_;
};

double RouteTime(const Route& r, const Pose2& from, const Pose2& to, bool heading_matters, double v,
                 double w) {
  double heading = std::remainder(from.heading_rad, 2 * kPi), t = 0.0;
  for (size_t k = 1; k < r.waypoints.size(); ++k) {
    const Point2 a = r.waypoints[k - 1], b = r.waypoints[k];
    if (Dist(a, b) == 0) continue;
    const double bearing = std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
    t += Turn(heading, bearing) / w + Dist(a, b) / v;
    heading = bearing;
  }
  if (heading_matters) t += Turn(heading, std::remainder(to.heading_rad, 2 * kPi)) / w;
  return t;
}

int QueriesPerMap() {
  const char* n = std::getenv("ROUTE_QUERIES");
  return n ? std::max(1, std::atoi(n)) : 10;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

TEST(RouteOptimality, WithinFivePercentOfTheExactOptimumOnEveryMap) {
  const dynamics::Machine machine;
  const coverage::Footprint footprint{machine.ring_outer_radius_m, machine.disc_half_spacing_m};
  RouteOptions with_margin = RouteOptions::ForMachine(machine);
  RouteOptions no_margin = with_margin;
  no_margin.margin_m = 0.0;
  const double v = with_margin.speed_mps, w = with_margin.yaw_rate_radps;

  const std::vector<std::string> maps = {"curved_edge",  "deck_with_holes", "l_shape",
                                         "narrow_strip", "rectangle",       "warehouse_bay"};
  const int kQueriesPerMap = QueriesPerMap();
  std::vector<double> ratios, exact_ratios;
  for (size_t m = 0; m < maps.size(); ++m) {
    std::string error;
    const auto site =
        coverage::ReadSiteFile(testing::SourcePath("maps/" + maps[m] + ".geojson"), &error);
    ASSERT_TRUE(site) << error;
    const coverage::Region region = coverage::ReachableRegion(*site, footprint).admissible_centres;
    ASSERT_FALSE(region.empty()) << maps[m];
    const ExactSearch exact(region);
    const RoutePlanner planner(region, with_margin);
    const RoutePlanner exact_planner(region, no_margin);

    std::mt19937_64 rng(20240 + m);
    const coverage::Box2 box = coverage::Bounds(region);
    std::uniform_real_distribution<double> ux(box.min_x_m, box.max_x_m),
        uy(box.min_y_m, box.max_y_m), uh(-kPi, kPi);
    auto interior_point = [&] {
      for (;;) {
        const Point2 p{ux(rng), uy(rng)};
        if (coverage::Contains(region, p) && exact.BoundaryDistance(p) >= 0.1) return p;
      }
    };
    for (int q = 0; q < kQueriesPerMap; ++q) {
      Point2 a = interior_point();
      // Every fifth query starts on the boundary, at a ring vertex (as perimeter runs do).
      if (q % 5 == 4) {
        std::uniform_int_distribution<size_t> pick(0, exact.vertices().size() - 1);
        a = exact.vertices()[pick(rng)];
      }
      const Point2 b = interior_point();
      const Pose2 from{a.x_m, a.y_m, uh(rng)}, to{b.x_m, b.y_m, uh(rng)};
      const bool heading_matters = q % 2 == 0;
      const double optimum = exact.Optimum(from, to, heading_matters, v, w);
      ASSERT_LT(optimum, kInf) << maps[m] << " query " << q;

      const Route route = planner.Plan(from, to, heading_matters);
      ASSERT_TRUE(route.found) << maps[m] << " query " << q << ": " << route.message;
      // The route is valid by the independent closed-region test and timed as the model says.
      for (size_t k = 1; k < route.waypoints.size(); ++k)
        ASSERT_TRUE(exact.Visible(route.waypoints[k - 1], route.waypoints[k]))
            << maps[m] << " query " << q << " leg " << k;
      EXPECT_NEAR(route.time_s, RouteTime(route, from, to, heading_matters, v, w), 1e-9);
      const double ratio = route.time_s / optimum;
      EXPECT_GE(ratio, 1.0 - 1e-9) << maps[m] << " query " << q;
      EXPECT_LE(ratio, 1.05) << maps[m] << " query " << q << " from (" << from.x_m << ", "
                             << from.y_m << ", " << from.heading_rad << ") to (" << to.x_m << ", "
                             << to.y_m << ", " << to.heading_rad << ") " << heading_matters
                             << " optimum " << optimum << " route " << route.time_s;
      ratios.push_back(ratio);

      const Route tight = exact_planner.Plan(from, to, heading_matters);
      ASSERT_TRUE(tight.found) << tight.message;
      const double tight_ratio = tight.time_s / optimum;
      EXPECT_NEAR(tight_ratio, 1.0, 1e-5) << maps[m] << " query " << q;
      exact_ratios.push_back(tight_ratio);
    }
  }
  ASSERT_GE(ratios.size(), 50u);
  const double worst = *std::max_element(ratios.begin(), ratios.end());
  const double worst_tight = *std::max_element(exact_ratios.begin(), exact_ratios.end());
  std::cout.precision(6);
  std::cout << std::fixed;
  std::cout << "route time / exact optimum over " << ratios.size() << " queries: margin 0.05 m max "
            << worst << " median " << Median(ratios) << "; margin 0 max " << worst_tight
            << " median " << Median(exact_ratios) << "\n";
  RecordProperty("queries", static_cast<int>(ratios.size()));
  RecordProperty("max_ratio", std::to_string(worst));
  RecordProperty("median_ratio", std::to_string(Median(ratios)));
}

// The ends plan assembly routes between: lane ends (on the admissible boundary to 1e-14 m)
// and perimeter-run corners (on it). Seeded pairs of them on every map: all routable, legs
// valid by the independent test, times against the exact optimum.
TEST(RouteOptimality, LaneEndsAndPerimeterCornersOnEveryMap) {
  const dynamics::Machine machine;
  const coverage::Footprint footprint{machine.ring_outer_radius_m, machine.disc_half_spacing_m};
  RouteOptions with_margin = RouteOptions::ForMachine(machine);
  RouteOptions no_margin = with_margin;
  no_margin.margin_m = 0.0;
  const double v = with_margin.speed_mps, w = with_margin.yaw_rate_radps;
  std::vector<double> ratios, exact_ratios;
  const std::vector<std::string> maps = {"curved_edge",  "deck_with_holes", "l_shape",
                                         "narrow_strip", "rectangle",       "warehouse_bay"};
  for (size_t m = 0; m < maps.size(); ++m) {
    std::string error;
    const auto site =
        coverage::ReadSiteFile(testing::SourcePath("maps/" + maps[m] + ".geojson"), &error);
    ASSERT_TRUE(site) << error;
    const coverage::CoveragePlan plan =
        coverage::PlanCoverage(*site, footprint, coverage::CoverageOptions{});
    const coverage::Region& region = plan.region.admissible_centres;
    std::vector<Pose2> ends;
    for (const auto& pass : plan.passes) {
      for (const auto& lane : pass.lanes) {
        ends.push_back({lane.start.x_m, lane.start.y_m, lane.heading_rad()});
        ends.push_back({lane.end.x_m, lane.end.y_m, lane.heading_rad()});
      }
      for (const auto& run : pass.perimeter_runs)
        for (const Point2& p : run.path.points) ends.push_back({p.x_m, p.y_m, 0.0});
    }
    const ExactSearch exact(region);
    const RoutePlanner planner(region, with_margin);
    const RoutePlanner exact_planner(region, no_margin);
    // Cell ordering's cached route times, asked among the same ends again and again, must
    // be the times Plan gives.
    RouteTimes cached(planner), cached_exact(exact_planner);
    std::mt19937_64 rng(777 + m);
    std::uniform_int_distribution<size_t> pick(0, ends.size() - 1);
    const int queries = QueriesPerMap();
    for (int q = 0; q < queries; ++q) {
      const Pose2 from = ends[pick(rng)], to = ends[pick(rng)];
      const bool heading_matters = q % 2 == 0;
      // The same end twice (a lane end that is also a perimeter corner): a turn in place.
      const bool same = from.x_m == to.x_m && from.y_m == to.y_m;
      const double optimum =
          same ? (heading_matters ? Turn(std::remainder(from.heading_rad, 2 * kPi),
                                         std::remainder(to.heading_rad, 2 * kPi)) /
                                        w
                                  : 0.0)
               : exact.Optimum(from, to, heading_matters, v, w);
      ASSERT_LT(optimum, kInf) << maps[m] << " query " << q;
      for (const RoutePlanner* p : {&planner, &exact_planner}) {
        const Route route = p->Plan(from, to, heading_matters);
        ASSERT_TRUE(route.found) << maps[m] << " query " << q << ": " << route.message;
        for (size_t k = 1; k < route.waypoints.size(); ++k)
          ASSERT_TRUE(exact.Visible(route.waypoints[k - 1], route.waypoints[k]))
              << maps[m] << " query " << q << " leg " << k;
        const double ratio = optimum > 0 ? route.time_s / optimum : 1.0 + route.time_s;
        EXPECT_GE(ratio, 1.0 - 1e-6) << maps[m] << " query " << q;
        // Without a margin the planner is exact. With one, a route between two ends on the
        // boundary must first get the margin away from it and come back at the end: short hops
        // between perimeter corners of one column cost most (measured up to 1.14 on 600 pairs).
        EXPECT_LE(ratio, p == &planner ? 1.25 : 1.0 + 1e-5)
            << maps[m] << " query " << q << " margin " << p->options().margin_m;
        (p == &planner ? ratios : exact_ratios).push_back(ratio);
        RouteTimes& times = p == &planner ? cached : cached_exact;
        EXPECT_NEAR(times.Time(from, to, heading_matters), route.time_s, 1e-9 * route.time_s)
            << maps[m] << " query " << q;
        EXPECT_NEAR(p->Time(from, to, heading_matters), route.time_s, 1e-9 * route.time_s);
      }
    }
  }
  std::cout.precision(6);
  std::cout << std::fixed << "lane-end routes / exact optimum over " << ratios.size()
            << " queries: margin 0.05 m max " << *std::max_element(ratios.begin(), ratios.end())
            << " median " << Median(ratios) << " over 1.05: "
            << std::count_if(ratios.begin(), ratios.end(), [](double r) { return r > 1.05; })
            << "; margin 0 max " << *std::max_element(exact_ratios.begin(), exact_ratios.end())
            << " median " << Median(exact_ratios) << "\n";
}

}  // namespace
}  // namespace trowel::planner
