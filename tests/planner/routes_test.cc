// Analytic and contract tests of planner/routes.h: straight lines and one column with known
// optimal routes, unreachable queries reported with a message, ends on the boundary, margins,
// determinism and thread-safety, and the OMPL layer's own checks (state-space sanity, path
// length = route time, paths pass the exact motion validator).
#include "planner/routes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "dynamics/steady_state.h"
#include "planner/internal/ompl_routes.h"
#include "planner/internal/route_graph.h"

namespace trowel::planner {
namespace {

using coverage::Point2;
using coverage::Pose2;
using dynamics::kPi;

coverage::Ring Box(double x0, double y0, double x1, double y1) {
  return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
}
coverage::Ring Reversed(coverage::Ring r) {
  std::reverse(r.points.begin(), r.points.end());
  return r;
}

// A 20 x 10 m region with one 2 x 2 m square column at its centre.
coverage::Region RoomWithColumn() {
  coverage::PolygonWithHoles p;
  p.outer = Box(0, 0, 20, 10);
  p.holes.push_back(Reversed(Box(9, 4, 11, 6)));
  return {p};
}

RouteOptions Reference(double margin_m = 0.05) {
  RouteOptions o = RouteOptions::ForMachine(dynamics::Machine{});
  o.margin_m = margin_m;
  return o;
}

double Distance(Point2 a, Point2 b) { return std::hypot(b.x_m - a.x_m, b.y_m - a.y_m); }

// Distance from p to segment ab, written here so the check does not share the planner's code.
double PointToSegment(Point2 p, Point2 a, Point2 b) {
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  const double len2 = dx * dx + dy * dy;
  double t = len2 > 0 ? ((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / len2 : 0.0;
  t = std::max(0.0, std::min(1.0, t));
  return Distance(p, {a.x_m + t * dx, a.y_m + t * dy});
}

double BoundaryDistance(const coverage::Region& region, Point2 p) {
  double best = 1e300;
  for (const auto& poly : region) {
    auto ring = [&](const coverage::Ring& r) {
      for (size_t k = 0; k < r.points.size(); ++k)
        best = std::min(best, PointToSegment(p, r.points[k], r.points[(k + 1) % r.points.size()]));
    };
    ring(poly.outer);
    for (const auto& h : poly.holes) ring(h);
  }
  return best;
}

TEST(RouteOptions, ValidityNamesTheField) {
  std::string error;
  RouteOptions o;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("speed_mps"), std::string::npos);
  o = Reference();
  EXPECT_TRUE(o.IsValid(&error));
  o.yaw_rate_radps = -1.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("yaw_rate_radps"), std::string::npos);
  o = Reference(std::nan(""));
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("margin_m"), std::string::npos);
}

TEST(RouteOptions, ForMachineUsesTheSteadyStateLimits) {
  const dynamics::Machine m;
  const RouteOptions o = RouteOptions::ForMachine(m);
  EXPECT_EQ(o.speed_mps, dynamics::MaxSpeed(m));
  EXPECT_EQ(o.yaw_rate_radps, dynamics::MaxYawRate(m));
  EXPECT_NEAR(o.yaw_rate_radps * m.disc_half_spacing_m, o.speed_mps, 1e-12);
}

TEST(RoutePlanner, InvalidOptionsThrowWithTheReason) {
  try {
    RoutePlanner planner({}, RouteOptions{});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(
        std::string(e.what()),
        "RoutePlanner: speed_mps must be a positive number (RouteOptions::ForMachine sets it)");
  }
}

TEST(HeadingChange, IsTheSmallerRotation) {
  EXPECT_NEAR(HeadingChange(0.0, 0.5), 0.5, 1e-15);
  EXPECT_NEAR(HeadingChange(0.5, 0.0), 0.5, 1e-15);
  EXPECT_NEAR(HeadingChange(-3.0, 3.0), 2 * kPi - 6.0, 1e-12);
  EXPECT_NEAR(HeadingChange(0.0, 7 * kPi), kPi, 1e-12);
  EXPECT_NEAR(HeadingChange(1.0, 1.0 + 4 * kPi), 0.0, 1e-12);
}

TEST(RoutePlanner, EmptyRectangleIsOneStraightLeg) {
  const RouteOptions o = Reference();
  const RoutePlanner planner({{Box(0, 0, 10, 6), {}}}, o);
  const Pose2 from{1, 1, 0.0}, to{9, 5, kPi / 2};
  const double bearing = std::atan2(4.0, 8.0);
  for (bool heading_matters : {false, true}) {
    const Route r = planner.Plan(from, to, heading_matters);
    ASSERT_TRUE(r.found) << r.message;
    EXPECT_EQ(r.message, "ok");
    ASSERT_EQ(r.waypoints.size(), 2u);
    EXPECT_EQ(r.waypoints.front().x_m, 1.0);
    EXPECT_EQ(r.waypoints.back().y_m, 5.0);
    const double turn = bearing + (heading_matters ? kPi / 2 - bearing : 0.0);
    EXPECT_NEAR(r.length_m, std::sqrt(80.0), 1e-12);
    EXPECT_NEAR(r.turn_rad, turn, 1e-12);
    EXPECT_NEAR(r.time_s, std::sqrt(80.0) / o.speed_mps + turn / o.yaw_rate_radps, 1e-12);
    EXPECT_NEAR(r.time_s, StopTurnGoTime(r.waypoints, 0.0, kPi / 2, heading_matters, o), 1e-12);
  }
}

// Around a 2 x 2 m column from (5, 5) to (15, 5), heading east at both ends: over (or under)
// the column's two near corners, each moved out diagonally to the mitred offset (c, c) with
// c = margin (+0.1 µm node slack). Four equal turns of α = atan2(1 + c, 4 - c).
TEST(RoutePlanner, SquareColumnGoesAroundTheCorners) {
  for (double margin : {0.05, 0.2}) {
    const RouteOptions o = Reference(margin);
    const RoutePlanner planner(RoomWithColumn(), o);
    const Route r = planner.Plan({5, 5, 0.0}, {15, 5, 0.0}, true);
    ASSERT_TRUE(r.found) << r.message;
    ASSERT_EQ(r.waypoints.size(), 4u);
    const double c = margin + 1e-7;
    const double side = r.waypoints[1].y_m > 5 ? 1.0 : -1.0;
    EXPECT_NEAR(r.waypoints[1].x_m, 9 - c, 1e-9);
    EXPECT_NEAR(r.waypoints[1].y_m, 5 + side * (1 + c), 1e-9);
    EXPECT_NEAR(r.waypoints[2].x_m, 11 + c, 1e-9);
    EXPECT_NEAR(r.waypoints[2].y_m, 5 + side * (1 + c), 1e-9);
    const double diagonal = std::hypot(4 - c, 1 + c);
    const double alpha = std::atan2(1 + c, 4 - c);
    EXPECT_NEAR(r.length_m, 2 * diagonal + 2 + 2 * c, 1e-9);
    EXPECT_NEAR(r.turn_rad, 4 * alpha, 1e-9);
    EXPECT_NEAR(r.time_s, r.length_m / o.speed_mps + 4 * alpha / o.yaw_rate_radps, 1e-9);
  }
}

// The fastest route is not the shortest when the start heading points the other way round.
TEST(RoutePlanner, StartHeadingChoosesTheSideOfTheColumn) {
  const RoutePlanner planner(RoomWithColumn(), Reference());
  const Route north = planner.Plan({5, 5, 0.6}, {15, 5, 0.0}, false);
  const Route south = planner.Plan({5, 5, -0.6}, {15, 5, 0.0}, false);
  ASSERT_TRUE(north.found && south.found);
  EXPECT_GT(north.waypoints[1].y_m, 5.0);
  EXPECT_LT(south.waypoints[1].y_m, 5.0);
  EXPECT_NEAR(north.time_s, south.time_s, 1e-9);
}

TEST(RoutePlanner, OutsideStartOrGoalIsReported) {
  const RoutePlanner planner(RoomWithColumn(), Reference());
  Route r = planner.Plan({-1, 5, 0}, {15, 5, 0}, false);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.message,
            "start (-1.000, 5.000) is outside the admissible region of machine centres "
            "(1.000 m from it)");
  EXPECT_TRUE(r.waypoints.empty());
  r = planner.Plan({5, 5, 0}, {10, 5, 0}, false);  // inside the column
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.message,
            "goal (10.000, 5.000) is outside the admissible region of machine centres "
            "(1.000 m from it)");
  r = planner.Plan({5, 5, std::nan("")}, {10, 5, 0}, false);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.message, "start pose is not finite");
  const RoutePlanner empty({}, Reference());
  r = empty.Plan({5, 5, 0}, {15, 5, 0}, false);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.message, "the admissible region is empty: no machine centre fits on the slab");
}

TEST(RouteTimes, NoRouteIsInfiniteAndRepeatedQueriesAgree) {
  const RoutePlanner planner(RoomWithColumn(), Reference());
  RouteTimes times(planner);
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(times.Time({-5, 5, 0}, {19, 5, 0}, true), inf);  // start outside the region
  EXPECT_EQ(times.Time({1, 5, 0}, {10, 5, 0}, true), inf);   // goal inside the column
  EXPECT_EQ(times.Time({1, 5, std::nan("")}, {19, 5, 0}, true), inf);
  const Pose2 from{1, 5, 0}, to{19, 5.5, 1.0};
  const double first = times.Time(from, to, true);
  EXPECT_EQ(times.Time(from, to, true), first);
  EXPECT_NEAR(first, planner.Plan(from, to, true).time_s, 1e-12);
  EXPECT_GT(first, Distance({1, 5}, {19, 5.5}) / Reference().speed_mps);  // goes round the column
}

TEST(RoutePlanner, DifferentConnectedPartsAreReported) {
  const coverage::Region two = {{Box(0, 0, 10, 10), {}}, {Box(12, 0, 22, 10), {}}};
  const RoutePlanner planner(two, Reference());
  const Route r = planner.Plan({5, 5, 0}, {17, 5, 0}, false);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.message,
            "start (5.000, 5.000) and goal (17.000, 5.000) are in different connected "
            "parts of the admissible region (parts 0 and 1): no route joins them");
  EXPECT_TRUE(planner.Plan({17, 5, 0}, {13, 1, 0}, false).found);
}

// Two rooms joined by a corridor: passable when it is wider than twice the margin.
coverage::Region Rooms(double corridor_width_m) {
  const double h = corridor_width_m / 2;
  coverage::PolygonWithHoles p;
  p.outer.points = {{0, 0},   {10, 0},  {10, 5 - h}, {14, 5 - h}, {14, 0},  {24, 0},
                    {24, 10}, {14, 10}, {14, 5 + h}, {10, 5 + h}, {10, 10}, {0, 10}};
  return {p};
}

TEST(RoutePlanner, PassageNarrowerThanTwiceTheMarginIsReported) {
  const RoutePlanner narrow(Rooms(0.08), Reference(0.05));
  const Route r = narrow.Plan({5, 5, 0}, {19, 5, 0}, false);
  EXPECT_FALSE(r.found);
  EXPECT_NE(r.message.find("keeps margin_m = 0.05 m from the boundary"), std::string::npos)
      << r.message;
  EXPECT_NE(r.message.find("narrower than twice the margin"), std::string::npos);
  const RoutePlanner wide(Rooms(0.12), Reference(0.05));
  const Route w = wide.Plan({5, 5, 0}, {19, 5, 0}, false);
  ASSERT_TRUE(w.found) << w.message;
  EXPECT_NEAR(w.length_m, 14.0, 1e-6);  // straight through the middle of the corridor
}

// Lane ends lie 1 µm inside the region and perimeter runs on it: such ends are accepted, the
// route keeps the caller's exact points, and legs never get nearer the boundary than the end.
TEST(RoutePlanner, EndsOnTheBoundaryAreAccepted) {
  const coverage::Region region = RoomWithColumn();
  const RouteOptions o = Reference();
  const RoutePlanner planner(region, o);
  const std::vector<std::pair<Pose2, Pose2>> queries = {
      {{0, 0, 0}, {20, 10, 0}},          // outer corners
      {{9, 6, 0}, {11, 4, kPi}},         // column corners
      {{5, 0, kPi / 2}, {15, 1e-6, 0}},  // on an edge, 1 µm inside
      {{10, 6, 0}, {0, 5, kPi}},         // column edge to wall
  };
  for (const auto& [from, to] : queries) {
    const Route r = planner.Plan(from, to, true);
    ASSERT_TRUE(r.found) << r.message;
    EXPECT_EQ(r.waypoints.front().x_m, from.x_m);
    EXPECT_EQ(r.waypoints.front().y_m, from.y_m);
    EXPECT_EQ(r.waypoints.back().x_m, to.x_m);
    EXPECT_EQ(r.waypoints.back().y_m, to.y_m);
    for (size_t k = 1; k + 1 < r.waypoints.size(); ++k)
      EXPECT_GE(BoundaryDistance(region, r.waypoints[k]), o.margin_m);
  }
}

TEST(RoutePlanner, CornersKeepTheMarginAndLegsStayInside) {
  const coverage::Region region = RoomWithColumn();
  for (double margin : {0.0, 0.05, 0.3}) {
    const RoutePlanner planner(region, Reference(margin));
    const Route r = planner.Plan({1, 5, 0}, {19, 5.5, 0}, true);
    ASSERT_TRUE(r.found) << r.message;
    for (size_t k = 1; k < r.waypoints.size(); ++k) {
      // Sampled densely here (the planner's test is exact; this one is independent).
      for (int i = 0; i <= 1000; ++i) {
        const double t = i / 1000.0;
        const Point2 a = r.waypoints[k - 1], b = r.waypoints[k];
        const Point2 p{a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m)};
        ASSERT_TRUE(coverage::Contains(region, p));
        ASSERT_GE(BoundaryDistance(region, p), margin - 1e-9);
      }
    }
  }
}

TEST(RoutePlanner, SameQueryGivesTheSameRouteInAnyThread) {
  const RoutePlanner planner(RoomWithColumn(), Reference());
  const RoutePlanner copy = planner;
  const Pose2 from{1.3, 2.2, 2.0}, to{18.1, 7.7, -1.0};
  const Route first = planner.Plan(from, to, true);
  ASSERT_TRUE(first.found);
  auto same = [&](const Route& r) {
    ASSERT_EQ(r.waypoints.size(), first.waypoints.size());
    for (size_t k = 0; k < r.waypoints.size(); ++k) {
      EXPECT_EQ(r.waypoints[k].x_m, first.waypoints[k].x_m);
      EXPECT_EQ(r.waypoints[k].y_m, first.waypoints[k].y_m);
    }
    EXPECT_EQ(r.time_s, first.time_s);
  };
  same(planner.Plan(from, to, true));
  same(copy.Plan(from, to, true));
  std::vector<Route> results(4);
  std::vector<std::thread> threads;
  for (size_t t = 0; t < results.size(); ++t)
    threads.emplace_back([&, t] {
      for (int k = 0; k < 20; ++k) results[t] = planner.Plan(from, to, true);
    });
  for (auto& t : threads) t.join();
  for (const Route& r : results) same(r);
}

TEST(RoutePlanner, ZeroLengthRouteIsATurnInPlace) {
  const RouteOptions o = Reference();
  const RoutePlanner planner(RoomWithColumn(), o);
  const Route r = planner.Plan({3, 3, 0}, {3, 3, 1.0}, true);
  ASSERT_TRUE(r.found) << r.message;
  EXPECT_EQ(r.waypoints.size(), 2u);
  EXPECT_EQ(r.length_m, 0.0);
  EXPECT_NEAR(r.time_s, 1.0 / o.yaw_rate_radps, 1e-12);
}

// --- The OMPL layer -----------------------------------------------------------------------

TEST(TrowelStateSpace, PassesOmplSanityChecks) {
  const RouteOptions o = Reference();
  EXPECT_EQ(internal::TrowelSpaceSanityCheck(o.speed_mps, o.yaw_rate_radps), "");
}

TEST(TrowelStateSpace, DistanceIsStopTurnGoTimeAndInterpolationRotatesThenDrives) {
  const double v = 0.5, w = 0.25;
  const Pose2 a{0, 0, 0}, b{3, 4, kPi};
  const double bearing = std::atan2(4.0, 3.0);
  const double t_total = bearing / w + 5.0 / v + (kPi - bearing) / w;
  EXPECT_NEAR(internal::TrowelSpaceDistance(a, b, v, w), t_total, 1e-12);
  // Forward only, so not symmetric: 1 m straight ahead, or two half turns to come back.
  EXPECT_NEAR(internal::TrowelSpaceDistance({0, 0, 0}, {1, 0, 0}, v, w), 1.0 / v, 1e-12);
  EXPECT_NEAR(internal::TrowelSpaceDistance({1, 0, 0}, {0, 0, 0}, v, w), 2 * kPi / w + 1.0 / v,
              1e-12);
  const Pose2 mid_turn =
      internal::TrowelSpaceInterpolate(a, b, 0.5 * (bearing / w) / t_total, v, w);
  EXPECT_NEAR(mid_turn.x_m, 0.0, 1e-15);
  EXPECT_NEAR(mid_turn.heading_rad, bearing / 2, 1e-12);
  const Pose2 mid_leg =
      internal::TrowelSpaceInterpolate(a, b, (bearing / w + 2.5 / v) / t_total, v, w);
  EXPECT_NEAR(mid_leg.x_m, 1.5, 1e-12);
  EXPECT_NEAR(mid_leg.y_m, 2.0, 1e-12);
  EXPECT_NEAR(mid_leg.heading_rad, bearing, 1e-12);
  const Pose2 end = internal::TrowelSpaceInterpolate(a, b, 1.0, v, w);
  EXPECT_EQ(end.heading_rad, kPi);
}

TEST(OmplRoutes, PathLengthIsTheRouteTimeAndPassesTheMotionValidator) {
  const RouteOptions o = Reference();
  const internal::RouteGraph graph(RoomWithColumn(), o.margin_m);
  internal::OmplRouteProblem problem;
  problem.start = {1, 1, 0.0};
  problem.goal = {19, 9, kPi};
  problem.speed_mps = o.speed_mps;
  problem.yaw_rate_radps = o.yaw_rate_radps;
  for (bool heading_matters : {false, true}) {
    problem.goal_heading_matters = heading_matters;
    const internal::OmplRouteSolution s = internal::SolveRouteWithOmpl(graph, problem);
    ASSERT_TRUE(s.solved) << s.status;
    EXPECT_EQ(s.status, "Exact solution");
    EXPECT_TRUE(s.path_valid);
    const RoutePlanner planner(RoomWithColumn(), o);
    const Route r = planner.Plan(problem.start, problem.goal, heading_matters);
    EXPECT_NEAR(s.path_time_s, r.time_s, 1e-9);
  }
  // The validator: across the column is invalid, beside it valid, past it too close is not...
  EXPECT_FALSE(internal::CheckMotionWithOmpl(graph, {5, 5, 0}, {15, 5, 0}));
  EXPECT_TRUE(internal::CheckMotionWithOmpl(graph, {5, 7, 0}, {15, 7, 1}));
  EXPECT_FALSE(internal::CheckMotionWithOmpl(graph, {5, 6.03, 0}, {15, 6.03, 0}));
  // ...unless the motion starts that close (a lane end) and never gets closer.
  EXPECT_TRUE(internal::CheckMotionWithOmpl(graph, {5, 0.02, 0}, {15, 0.03, 0}));
}

}  // namespace
}  // namespace trowel::planner
