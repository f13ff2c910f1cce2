#include "coverage/decomposition.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "coverage/region.h"
#include "tests/coverage/test_sites.h"

namespace trowel::coverage {
namespace {

using testing::LShape;
using testing::Rectangle;
using testing::SiteFromOuter;

const double kDeg = M_PI / 180.0;

Region Reachable(const Site& site) { return ReachableRegion(site, Footprint{}).reachable; }

// Each slice in the lane direction meets the cell in at most one interval.
bool IsMonotone(const Cell& cell, double sweep_angle_rad) {
  const Ring ring = Rotate(cell.boundary, M_PI / 2 - sweep_angle_rad);
  const Box2 box = Bounds(ring);
  for (int k = 1; k < 200; ++k) {
    const double x = box.min_x_m + (box.max_x_m - box.min_x_m) * k / 200.0;
    if (VerticalSlice(ring, x).size() > 1) return false;
  }
  return true;
}

TEST(CoverageDecompositionTest, ConvexRegionIsOneCell) {
  const Region region = Reachable(SiteFromOuter(Rectangle(0, 0, 30, 20)));
  for (double angle : {0.0, 0.3, M_PI / 2, 2.0}) {
    const Decomposition d = DecomposeRegion(region, angle);
    ASSERT_EQ(d.cells.size(), 1u) << angle;
    EXPECT_NEAR(d.cells[0].area_m2, Area(region), 1e-6);
    EXPECT_TRUE(d.cells[0].neighbours.empty());
  }
}

// The L's reflex corner (16, 12) is a split for slices along 135° (x + y = const): Choset gives
// the corner triangle x + y <= 28 and the two arms beyond it.
TEST(CoverageDecompositionTest, LShapeSplitsAtItsReflexCorner) {
  const Decomposition d = DecomposeRegion(Reachable(LShape()), 135 * kDeg);
  ASSERT_EQ(d.cells.size(), 3u);
  std::vector<double> areas;
  for (const Cell& c : d.cells) areas.push_back(c.area_m2);
  // Analytic areas of the sharp L (392, 216, 160 m²) less the rounded corners of reach 0.9 m in
  // each (one, two and two corners of r²(1 - π/4) ≈ 0.17 m²).
  const double corner = 0.81 * (1 - M_PI / 4);
  EXPECT_NEAR(d.cells[0].area_m2, 392.0 - corner, 0.01);
  std::sort(areas.begin(), areas.end());
  EXPECT_NEAR(areas[0], 160.0 - 2 * corner, 0.01);
  EXPECT_NEAR(areas[1], 216.0 - 2 * corner, 0.01);
  // The corner cell comes first in the sweep and borders both arms, which do not touch.
  EXPECT_EQ(d.cells[0].neighbours, (std::vector<int>{1, 2}));
  EXPECT_EQ(d.cells[1].neighbours, (std::vector<int>{0}));
  EXPECT_EQ(d.cells[2].neighbours, (std::vector<int>{0}));
  // The wall runs through the reflex corner along the slice: every cell's boundary passes it.
  for (const Cell& c : d.cells) {
    double distance = 1e300;
    const auto& p = c.boundary.points;
    for (size_t i = 0; i < p.size(); ++i)
      distance = std::min(distance, DistanceToSegment({16, 12}, p[i], p[(i + 1) % p.size()]));
    EXPECT_LT(distance, 1e-6) << "cell " << c.id;
    EXPECT_TRUE(IsMonotone(c, 135 * kDeg));
  }
}

// Along either arm the number of slice intervals never changes: one cell (Choset's criterion is
// connectivity, not shape).
TEST(CoverageDecompositionTest, LShapeAlongAnArmIsOneCell) {
  for (double angle : {0.0, 90 * kDeg, 45 * kDeg}) {
    const Decomposition d = DecomposeRegion(Reachable(LShape()), angle);
    EXPECT_EQ(d.cells.size(), 1u) << angle;
    EXPECT_TRUE(IsMonotone(d.cells[0], angle));
  }
}

// The textbook case: an obstacle in a room gives cells before, beside (two) and after it.
TEST(CoverageDecompositionTest, BlockoutGivesFourCells) {
  Site site = SiteFromOuter(Rectangle(0, 0, 30, 20));
  site.pour.holes.push_back(Rectangle(12, 8, 18, 12));
  Orient(&site.pour);
  const Decomposition d = DecomposeRegion(Reachable(site), 90 * kDeg);
  ASSERT_EQ(d.cells.size(), 4u);
  EXPECT_EQ(d.cells[0].neighbours, (std::vector<int>{1, 2}));
  EXPECT_EQ(d.cells[3].neighbours, (std::vector<int>{1, 2}));
  // Beside the blockout: x in [12, 18], below and above it.
  EXPECT_NEAR(d.cells[1].area_m2 + d.cells[2].area_m2, 6 * 16, 1e-6);
}

TEST(CoverageDecompositionTest, ThinCellsMergeIntoNeighbours) {
  // A row of columns of slightly different sizes: near-simultaneous critical points.
  const Site bay = testing::LoadMap("warehouse_bay");
  const Region region = Reachable(bay);
  const Decomposition choset = DecomposeRegion(region, 0.0);
  const Decomposition merged = DecomposeRegion(region, 0.0, {1.8});
  EXPECT_LT(merged.cells.size(), choset.cells.size());
  for (const Cell& c : merged.cells) EXPECT_TRUE(IsMonotone(c, 0.0));
}

// Cells partition the region and are monotone, on every map and seeded random pours.
TEST(CoverageDecompositionTest, CellsPartitionTheRegion) {
  std::vector<Site> sites;
  for (const std::string& name : testing::MapNames()) sites.push_back(testing::LoadMap(name));
  for (unsigned seed = 1; seed <= 8; ++seed) sites.push_back(testing::RandomSite(seed));
  std::mt19937 rng(7);
  for (const Site& site : sites) {
    const Region region = Reachable(site);
    const double angle = std::uniform_real_distribution<double>(0, M_PI)(rng);
    for (double merge : {0.0, 1.8}) {
      const Decomposition d = DecomposeRegion(region, angle, {merge});
      double total = 0.0;
      for (const Cell& c : d.cells) {
        total += c.area_m2;
        EXPECT_TRUE(IsMonotone(c, angle)) << site.name << " cell " << c.id;
      }
      EXPECT_NEAR(total, Area(region), 1e-6 * Area(region)) << site.name;
    }
  }
}

// The floating-point sweep gives CGAL's Choset cells, corners equal to rounding, on every map
// and seeded random pours, along grid directions and along edges (where walls end on edges); with
// thin cells merged its cells still partition the region into monotone cells.
TEST(CoverageDecompositionTest, SweptTrapezoidsGiveTheExactCells) {
  std::vector<Site> sites;
  for (const std::string& name : testing::MapNames()) sites.push_back(testing::LoadMap(name));
  for (unsigned seed = 1; seed <= 8; ++seed) sites.push_back(testing::RandomSite(seed));
  for (const Site& site : sites) {
    const Region region = Reachable(site);
    std::vector<double> angles = {0.0, 10 * kDeg, 45 * kDeg, 90 * kDeg, 133 * kDeg};
    const Ring& outer = region.front().outer;
    for (size_t i = 0; i < outer.points.size() && i < 6; ++i) {
      const Point2 a = outer.points[i], b = outer.points[(i + 1) % outer.points.size()];
      angles.push_back(std::atan2(b.y_m - a.y_m, b.x_m - a.x_m));
    }
    for (double angle : angles) {
      DecompositionOptions swept;
      swept.exact = false;
      const Decomposition e = DecomposeRegion(region, angle);
      const Decomposition f = DecomposeRegion(region, angle, swept);
      ASSERT_EQ(e.cells.size(), f.cells.size()) << site.name << " at " << angle;
      for (size_t c = 0; c < e.cells.size(); ++c) {
        const Ring &a = e.cells[c].boundary, &b = f.cells[c].boundary;
        ASSERT_EQ(a.points.size(), b.points.size())
            << site.name << " at " << angle << " cell " << c;
        for (size_t k = 0; k < a.points.size(); ++k) {
          EXPECT_NEAR(a.points[k].x_m, b.points[k].x_m, 1e-9) << site.name << " cell " << c;
          EXPECT_NEAR(a.points[k].y_m, b.points[k].y_m, 1e-9) << site.name << " cell " << c;
        }
        EXPECT_EQ(e.cells[c].neighbours, f.cells[c].neighbours) << site.name << " cell " << c;
      }
      swept.merge_below_width_m = 1.8;
      double total = 0.0;
      for (const Cell& c : DecomposeRegion(region, angle, swept).cells) {
        total += c.area_m2;
        EXPECT_TRUE(IsMonotone(c, angle)) << site.name << " at " << angle << " cell " << c.id;
      }
      EXPECT_NEAR(total, Area(region), 1e-6 * Area(region)) << site.name << " at " << angle;
    }
  }
}

TEST(CoverageDecompositionTest, SumOfAltitudesOfARectangle) {
  const Region r = {PolygonWithHoles{Rectangle(0, 0, 30, 20), {}}};
  EXPECT_NEAR(SumOfAltitudes_m(r, 0.0), 20.0, 1e-12);
  EXPECT_NEAR(SumOfAltitudes_m(r, M_PI / 2), 30.0, 1e-12);
  EXPECT_NEAR(SumOfAltitudes_m(r, M_PI / 4), 50.0 / std::sqrt(2.0), 1e-12);
  // A hole adds its own width: slices cross the region twice there.
  const Region with_hole = {PolygonWithHoles{Rectangle(0, 0, 30, 20), {Rectangle(10, 5, 14, 9)}}};
  EXPECT_NEAR(SumOfAltitudes_m(with_hole, 0.0), 24.0, 1e-12);
}

}  // namespace
}  // namespace trowel::coverage
