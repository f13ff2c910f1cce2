// The check's own geometry (planner/internal/check_geometry.h) against exact answers: analytic
// areas, and CGAL's exact booleans (coverage::VerifyCoverageExact) on thin-strip cases.
#include "planner/internal/check_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "coverage/footprint.h"
#include "coverage/verification.h"
#include "dynamics/steady_state.h"
#include "tests/coverage/test_sites.h"

namespace trowel::planner::check_geometry {
namespace {

constexpr double kReach = 0.9;  // L + R2 of the paper-reference machine
constexpr double kDisc = 0.45;  // R2
constexpr double kPi = 3.14159265358979323846;

Point2 Turned(Point2 p, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * p.x_m - s * p.y_m, s * p.x_m + c * p.y_m};
}

coverage::Ring TurnedRectangle(double w, double h, double angle) {
  coverage::Ring ring;
  for (Point2 p : {Point2{0, 0}, Point2{w, 0}, Point2{w, h}, Point2{0, h}})
    ring.points.push_back(Turned(p, angle));
  return ring;
}

RowGrid GridFor(const std::vector<Point2>& ring, double h = 0.002) {
  double lo = 1e300, hi = -1e300;
  for (const Point2& p : ring) lo = std::min(lo, p.y_m), hi = std::max(hi, p.y_m);
  return GridOver(lo, hi, h, 1000000);
}

double Area(const std::vector<Intervals>& rows, const RowGrid& grid) {
  double sum = 0.0;
  for (const Intervals& row : rows) sum += Length(row) * grid.h_m;
  return sum;
}

// The reachable region of a W × H rectangle is the rectangle less the margin with corners
// rounded to the reach: (W − 2m)(H − 2m) − (4 − π)ρ².
TEST(CheckGeometry, TheReachableRegionOfARectangleIsItsRoundedInset) {
  for (double angle : {0.0, kPi / 6, 1.0}) {
    for (double margin : {0.0, 0.01}) {
      const coverage::Site site =
          coverage::testing::SiteFromOuter(TurnedRectangle(6.0, 4.0, angle));
      const SiteOutline outline(site);
      const RowGrid grid = GridFor(site.pour.outer.points);
      const double area = Area(ReachableRows(outline, grid, kReach, margin), grid);
      const double exact = (6.0 - 2 * margin) * (4.0 - 2 * margin) - (4.0 - kPi) * kReach * kReach;
      std::printf("angle %.2f, margin %.2f: reachable %.5f m2, exact %.5f m2 (%+.4f %%)\n", angle,
                  margin, area, exact, 100.0 * (area - exact) / exact);
      EXPECT_NEAR(area, exact, 1e-3 * exact) << "angle " << angle << ", margin " << margin;
    }
  }
}

// Round and square columns, each grown by its clearance and the margin, are cut out whole (they
// stand more than two reaches from anything else, so every free point near them is reachable).
TEST(CheckGeometry, ObstaclesAreCutOutGrownByClearanceAndMargin) {
  coverage::Site site = coverage::testing::SiteFromOuter(TurnedRectangle(10.0, 8.0, 0.0));
  coverage::Obstacle round;
  round.centre = {3.0, 4.0};
  round.radius_m = 0.25;
  round.clearance_m = 0.3;
  coverage::Obstacle square;
  square.polygon.outer = coverage::Ring{{{6.8, 3.8}, {7.2, 3.8}, {7.2, 4.2}, {6.8, 4.2}}};
  square.clearance_m = 0.3;
  site.obstacles = {round, square};
  const SiteOutline outline(site);
  const RowGrid grid = GridFor(site.pour.outer.points);
  const double m = 0.01, g = 0.3 + m;
  const double area = Area(ReachableRows(outline, grid, kReach, m), grid);
  const double exact = (10.0 - 2 * m) * (8.0 - 2 * m) - (4.0 - kPi) * kReach * kReach -
                       kPi * (0.55 + m) * (0.55 + m) - (0.16 + 4 * 0.4 * g + kPi * g * g);
  std::printf("reachable %.5f m2, exact %.5f m2 (%+.4f %%)\n", area, exact,
              100.0 * (area - exact) / exact);
  EXPECT_NEAR(area, exact, 1e-3 * exact);
}

// Poses of a boustrophedon over a W × H rectangle turned by `angle`: two lanes along x whose
// discs stay `bottom` and `top` off the long edges, a turn in place at each lane end `ends` off
// the short edges (so the discs reach that close), and the climb between the lanes.
std::vector<coverage::TimedPose> TwoLanes(double w, double h, double bottom, double top,
                                          double ends, double angle) {
  std::vector<coverage::TimedPose> poses;
  const double y1 = bottom + kReach, y2 = h - top - kReach;
  const double x0 = ends + kReach, x1 = w - ends - kReach;
  auto add = [&](double x, double y, double heading) {
    const Point2 p = Turned({x, y}, angle);
    poses.push_back({0.1 * static_cast<double>(poses.size()), p.x_m, p.y_m, heading + angle, 0});
  };
  const int lane_steps = 40, climb_steps = 20, turn_steps = 36;
  for (int k = 0; k <= lane_steps; ++k) add(x0 + (x1 - x0) * k / lane_steps, y1, 0.0);
  for (int k = 1; k <= turn_steps; ++k) add(x1, y1, 0.5 * kPi * k / turn_steps);
  for (int k = 1; k <= climb_steps; ++k) add(x1, y1 + (y2 - y1) * k / climb_steps, 0.5 * kPi);
  for (int k = 1; k <= turn_steps; ++k) add(x1, y2, 0.5 * kPi + 0.5 * kPi * k / turn_steps);
  for (int k = 1; k <= lane_steps; ++k) add(x1 - (x1 - x0) * k / lane_steps, y2, kPi);
  return poses;
}

// The discs' capsules between consecutive poses, as VerifyCoverageExact sweeps them; or
// joined by CapsuleChain.
std::vector<Capsule> Sweep(const std::vector<coverage::TimedPose>& poses, bool joined) {
  const dynamics::Machine m;
  std::vector<Capsule> out;
  CapsuleChain left(kDisc, 0.001, &out), right(kDisc, 0.001, &out);
  for (size_t k = 0; k < poses.size(); ++k) {
    const auto a = dynamics::DiscCentresAt(m, poses[k].x_m, poses[k].y_m, poses[k].heading_rad);
    const Point2 l{a.left_x_m, a.left_y_m}, r{a.right_x_m, a.right_y_m};
    if (joined) {
      left.Add(l, 0);
      right.Add(r, 0);
    } else if (k + 1 < poses.size()) {
      const auto b =
          dynamics::DiscCentresAt(m, poses[k + 1].x_m, poses[k + 1].y_m, poses[k + 1].heading_rad);
      out.push_back({l, {b.left_x_m, b.left_y_m}, kDisc, 0});
      out.push_back({r, {b.right_x_m, b.right_y_m}, kDisc, 0});
    }
  }
  left.Flush();
  right.Flush();
  return out;
}

// The key accuracy claim: within 0.1 % of the exact covered area where the uncovered strips
// along the edges are only 1 to 2 cm wide, on rows along an edge and across slanted ones.
TEST(CheckGeometry, ScanlineCoverageIsWithinATenthOfAPercentOfExactOnThinStrips) {
  for (double angle : {0.0, 0.35}) {
    const coverage::Ring rectangle = TurnedRectangle(5.0, 3.6, angle);
    const auto poses = TwoLanes(5.0, 3.6, 0.015, 0.012, 0.02, angle);
    coverage::PolygonWithHoles slab{rectangle, {}};
    coverage::Orient(&slab);
    const coverage::CoverageReport exact =
        coverage::VerifyCoverageExact({slab}, poses, coverage::Footprint{});
    const RowGrid grid = GridFor(rectangle.points);
    const std::vector<Intervals> rows = PolygonRows({rectangle.points}, grid);
    for (bool joined : {false, true}) {
      const CoverageFigures scan = MeasureCoverage(rows, grid, Sweep(poses, joined), 1);
      const double diff = scan.passes[0].covered_area_m2 - exact.covered_area_m2;
      std::printf("angle %.2f%s: scanline %.5f m2, exact %.5f m2, difference %+.4f %%\n", angle,
                  joined ? " (joined)" : "", scan.passes[0].covered_area_m2, exact.covered_area_m2,
                  100.0 * diff / exact.covered_area_m2);
      EXPECT_NEAR(scan.passes[0].covered_area_m2, exact.covered_area_m2,
                  1e-3 * exact.covered_area_m2)
          << "angle " << angle << (joined ? " joined" : "");
      EXPECT_NEAR(scan.reachable_area_m2, 5.0 * 3.6, 1e-3 * 18.0);
      // What is left is in the thin strips and the lane ends: well short of the rectangle, and
      // the same as exact within the tolerance above.
      EXPECT_NEAR(scan.passes[0].uncovered_area_m2, exact.uncovered_area_m2,
                  1e-3 * exact.covered_area_m2);
    }
  }
}

// A plan that skims the edges: lanes that run past the slab's ends but stop 2 cm short of the
// reachable region's top edge leave that strip, which the measure finds (its area is the
// strip's under the reachable region's rounded corners) and places.
TEST(CheckGeometry, AStripSkimmedAlongAnEdgeIsFound) {
  const double w = 20.0, h = 6.0, m = 0.01, strip = 0.02;
  for (double angle : {0.0, 0.3}) {
    const coverage::Site site = coverage::testing::SiteFromOuter(TurnedRectangle(w, h, angle));
    const SiteOutline outline(site);
    const RowGrid grid = GridFor(site.pour.outer.points);
    const std::vector<Intervals> reachable = ReachableRows(outline, grid, kReach, m);
    std::vector<coverage::TimedPose> poses;
    std::vector<Capsule> capsules;
    // Each lane covers y ± ρ; the last stops `strip` below the reachable top at h − m.
    for (double y : {0.9, 2.5, 4.1, h - m - strip - kReach}) {
      const Point2 a = Turned({-2.0, y}, angle), b = Turned({w + 2.0, y}, angle);
      const dynamics::Machine machine;
      const auto da = dynamics::DiscCentresAt(machine, a.x_m, a.y_m, angle);
      const auto db = dynamics::DiscCentresAt(machine, b.x_m, b.y_m, angle);
      capsules.push_back({{da.left_x_m, da.left_y_m}, {db.left_x_m, db.left_y_m}, kDisc, 0});
      capsules.push_back({{da.right_x_m, da.right_y_m}, {db.right_x_m, db.right_y_m}, kDisc, 0});
    }
    const CoverageFigures f = MeasureCoverage(reachable, grid, capsules, 1);
    // The strip under the top edge, whose corners are arcs of radius ρ: at depth δ below the
    // edge the region is W − 2m − 2ρ + 2·sqrt(ρ² − (ρ − δ)²) wide.
    double expected = 0.0;
    const int n = 100000;
    for (int k = 0; k < n; ++k) {
      const double d = strip * (k + 0.5) / n;
      expected +=
          (w - 2 * m - 2 * kReach + 2 * std::sqrt(kReach * kReach - (kReach - d) * (kReach - d))) *
          strip / n;
    }
    std::printf("angle %.2f: uncovered %.5f m2, expected strip %.5f m2 (%+.2f %%)\n", angle,
                f.passes[0].uncovered_area_m2, expected,
                100.0 * (f.passes[0].uncovered_area_m2 - expected) / expected);
    EXPECT_NEAR(f.passes[0].uncovered_area_m2, expected, 0.02 * expected) << "angle " << angle;
    // Where: the widest gap lies in the strip, along the top edge.
    ASSERT_FALSE(f.passes[0].widest_gaps.empty());
    const UncoveredRun& g = f.passes[0].widest_gaps.front();
    const Point2 mid = Turned({0.5 * (g.x0_m + g.x1_m), g.y_m}, -angle);
    EXPECT_NEAR(mid.y_m, h - m - 0.5 * strip, 0.5 * strip + 0.002) << "angle " << angle;
  }
}

TEST(CheckGeometry, JoinedCapsulesNeverClaimMoreThanTheSteps) {
  // A full turn in place: each disc's centre on a circle of radius L, 0.5° a step.
  std::vector<coverage::TimedPose> poses;
  for (int k = 0; k <= 720; ++k) poses.push_back({0.01 * k, 5.0, 5.0, kPi * k / 360.0, 0});
  const std::vector<Capsule> steps = Sweep(poses, false), joined = Sweep(poses, true);
  EXPECT_LT(joined.size(), steps.size() / 5);
  for (const Capsule& c : joined) {
    EXPECT_LE(c.radius_m, kDisc);
    EXPECT_GE(c.radius_m, kDisc - 0.0011);
  }
  const coverage::Ring box = TurnedRectangle(10.0, 10.0, 0.0);
  const RowGrid grid = GridFor(box.points);
  const std::vector<Intervals> rows = PolygonRows({box.points}, grid);
  const double a = MeasureCoverage(rows, grid, steps, 1).passes[0].covered_area_m2;
  const double b = MeasureCoverage(rows, grid, joined, 1).passes[0].covered_area_m2;
  EXPECT_LE(b, a + 1e-9);
  EXPECT_GT(b, 0.995 * a);
  // The disc of radius L + R2 about the centre, to the rows' accuracy.
  EXPECT_NEAR(a, kPi * kReach * kReach, 2e-3 * kPi * kReach * kReach);
  // A straight run is one capsule, at full radius.
  std::vector<Capsule> line;
  CapsuleChain chain(kDisc, 0.001, &line);
  for (int k = 0; k <= 500; ++k) chain.Add({0.01 * k, 1.0}, 0);
  chain.Flush();
  ASSERT_EQ(line.size(), 1u);
  EXPECT_NEAR(line[0].radius_m, kDisc, 1e-12);
  EXPECT_EQ(line[0].b.x_m, 5.0);
}

TEST(CheckGeometry, ContactMeasuresClearanceToEdgesCirclesAndGrownPolygons) {
  coverage::Site site = coverage::testing::SiteFromOuter(TurnedRectangle(10.0, 10.0, 0.0));
  coverage::Obstacle round;
  round.name = "C1";
  round.feature_index = 4;
  round.centre = {5.0, 5.0};
  round.radius_m = 0.3;
  round.clearance_m = 0.2;
  coverage::Obstacle pit;
  pit.feature_index = 5;
  pit.polygon.outer = coverage::Ring{{{1.0, 7.0}, {4.0, 7.0}, {4.0, 9.5}, {1.0, 9.5}}};
  pit.clearance_m = 0.1;
  site.obstacles = {round, pit};
  const SiteOutline outline(site);
  const ContactGeometry contact(outline, kDisc);
  bool free = false;
  // Towards the column: 5 − 3.5 − R2 − (0.3 + 0.2) = 0.55.
  auto c = contact.Judge({2.0, 5.0}, {3.5, 5.0}, false, &free);
  EXPECT_TRUE(free);
  EXPECT_NEAR(c.clearance_m, 0.55, 1e-12);
  EXPECT_EQ(outline.Label(c.feature), "obstacle 4 (\"C1\")");
  // Under the pit's clearance: 7 − 6.5 − R2 − 0.1 = −0.05.
  c = contact.Judge({6.0, 6.5}, {2.0, 6.5}, true, &free);
  EXPECT_NEAR(c.clearance_m, -0.05, 1e-12);
  EXPECT_EQ(outline.Label(c.feature), "obstacle 5");
  // Off the slab, and deep inside the pit where no edge is within reach.
  c = contact.Judge({9.0, 3.0}, {10.5, 3.0}, true, &free);
  EXPECT_FALSE(free);
  EXPECT_LT(c.clearance_m, -kDisc);
  EXPECT_EQ(outline.Label(c.feature), "the slab edge");
  EXPECT_EQ(contact.FeatureContaining({2.5, 8.2}), 2);
  c = contact.Judge({2.5, 8.2}, {2.5, 8.0}, false, &free);
  EXPECT_FALSE(free);
  EXPECT_NEAR(c.clearance_m, -(kDisc + 1.0), 1e-12);  // 1 m inside its edge at y = 7
}

TEST(CheckGeometry, IntervalSetsAndChords) {
  Intervals a{{0, 2}, {1, 3}, {5, 6}, {6, 7}, {9, 9}};
  Normalize(&a);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].hi, 3.0);
  EXPECT_EQ(a[1].lo, 5.0);
  const Intervals b{{2, 5.5}};
  EXPECT_DOUBLE_EQ(Length(Intersection(a, b)), 1.5);
  EXPECT_DOUBLE_EQ(Length(Difference(a, b)), 2.0 + 1.5);
  Interval chord;
  // A capsule at 45°: on the line through its middle, its chord is 2r·√2 wide.
  ASSERT_TRUE(CapsuleChord({0, 0}, {4, 4}, 0.5, 2.0, &chord));
  EXPECT_NEAR(chord.hi - chord.lo, 2 * 0.5 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(0.5 * (chord.lo + chord.hi), 2.0, 1e-12);
  // Beyond the segment's end only the end disc counts.
  ASSERT_TRUE(CapsuleChord({0, 0}, {4, 0}, 0.5, 0.3, &chord));
  EXPECT_NEAR(chord.lo, -0.4, 1e-12);
  EXPECT_NEAR(chord.hi, 4.4, 1e-12);
  EXPECT_FALSE(CapsuleChord({0, 0}, {4, 0}, 0.5, 0.6, &chord));
}

}  // namespace
}  // namespace trowel::planner::check_geometry
