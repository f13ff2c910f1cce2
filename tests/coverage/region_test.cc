#include "coverage/region.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "coverage/internal/cgal_ops.h"
#include "tests/coverage/test_sites.h"

namespace trowel::coverage {
namespace {

using testing::LoadMap;
using testing::MapNames;
using testing::RandomSite;
using testing::Rectangle;
using testing::SiteFromOuter;

TEST(CoverageRegionTest, RectangleIsInsetAndGrownBackWithRoundedCorners) {
  const Footprint footprint;  // reach 0.9 m
  const double r = footprint.reach_m();
  const Reachability region = ReachableRegion(SiteFromOuter(Rectangle(0, 0, 30, 20)), footprint);
  ASSERT_EQ(region.admissible_centres.size(), 1u);
  EXPECT_NEAR(Area(region.admissible_centres), (30 - 2 * r) * (20 - 2 * r), 1e-9);
  const Box2 box = Bounds(region.admissible_centres);
  EXPECT_NEAR(box.min_x_m, r, 1e-9);
  EXPECT_NEAR(box.max_y_m, 20 - r, 1e-9);
  // Only the four corners are out of reach: a square of side r less a quarter disc each. The
  // disc is a circumscribed 32-gon, so slightly less is left than for a true disc.
  const double corners = 4 * r * r * (1 - M_PI / 4);
  EXPECT_LT(region.edge_band_area_m2, corners);
  EXPECT_NEAR(region.edge_band_area_m2, corners, 0.01);
  EXPECT_NEAR(region.reachable_area_m2 + region.edge_band_area_m2, 600.0, 1e-9);
  EXPECT_EQ(region.edge_bands.size(), 4u);
  EXPECT_DOUBLE_EQ(region.pour_area_m2, 600.0);
}

// A rectangular slab with one 0.5 m square column at (cx, cy), 0.3 m clearance round it.
Site SlabWithColumn(double width, double height, double cx, double cy) {
  Site site = SiteFromOuter(Rectangle(0, 0, width, height));
  Obstacle column;
  column.polygon.outer = Rectangle(cx - 0.25, cy - 0.25, cx + 0.25, cy + 0.25);
  column.clearance_m = 0.3;
  site.obstacles.push_back(column);
  return site;
}

TEST(CoverageRegionTest, ColumnHoleIsItsClearanceOutline) {
  const Site site = SlabWithColumn(20, 20, 10, 10);
  const Reachability region = ReachableRegion(site, Footprint{});
  ASSERT_EQ(region.reachable.size(), 1u);
  ASSERT_EQ(region.reachable[0].holes.size(), 1u);
  // Growing back by the same polygon undoes growing by it: the hole is the column's clearance
  // outline, 0.5 + 2 * 0.3 across, with 32-gon corners.
  const Box2 hole = Bounds(region.reachable[0].holes[0]);
  EXPECT_NEAR(hole.max_x_m - hole.min_x_m, 0.5 + 2 * 0.3 / std::cos(M_PI / 32), 1e-6);
  EXPECT_NEAR(region.obstacle_area_m2, 0.25, 1e-9);
  // The clearance ring is edge band: hand-finished round the column.
  const double clearance_ring = std::fabs(SignedArea(region.reachable[0].holes[0])) - 0.25;
  EXPECT_NEAR(clearance_ring, 4 * 0.5 * 0.3 + M_PI * 0.3 * 0.3, 0.01);
  double band_round_column = 0.0;
  for (const EdgeBand& band : region.edge_bands)
    if (Contains(band.polygon.outer, {10.0, 10.0})) band_round_column += band.area_m2;
  EXPECT_NEAR(band_round_column, clearance_ring, 1e-6);
}

// Where one disc's centre may be: the slab inset by R2 and the margin, off each column grown by
// its clearance, R2 and the margin. Larger than the admissible centres, which keep L + R2.
TEST(CoverageRegionTest, DiscCentresKeepOneDiscClear) {
  const Site site = SlabWithColumn(20, 10, 10, 5);
  const Footprint footprint;  // R2 0.45 m, L 0.45 m
  const double inset = footprint.disc_radius_m + 0.01;
  const Region discs = DiscCentres(site, footprint, 0.01);
  ASSERT_EQ(discs.size(), 1u);
  ASSERT_EQ(discs[0].holes.size(), 1u);
  const Box2 box = Bounds(discs);
  EXPECT_NEAR(box.min_x_m, inset, 1e-9);
  EXPECT_NEAR(box.max_y_m, 10 - inset, 1e-9);
  EXPECT_TRUE(Contains(discs, {inset + 0.005, 5.0}));
  EXPECT_FALSE(Contains(discs, {inset - 0.005, 5.0}));
  // The column's hole: 0.25 + 0.3 + 0.46 from its centre along an axis (a circumscribed 32-gon).
  EXPECT_FALSE(Contains(discs, {10.0 + 0.25 + 0.3 + inset - 0.005, 5.0}));
  EXPECT_TRUE(Contains(discs, {10.0 + 0.25 + 0.3 + inset + 0.01, 5.0}));
  const Reachability region = ReachableRegion(site, footprint, 0.01);
  EXPECT_GT(Area(discs), Area(region.admissible_centres));
  EXPECT_THROW(DiscCentres(site, footprint, -0.01), std::invalid_argument);
}

TEST(CoverageRegionTest, SlabSmallerThanTheMachineIsAllEdgeBand) {
  const Reachability region = ReachableRegion(SiteFromOuter(Rectangle(0, 0, 1.5, 4)), Footprint{});
  EXPECT_TRUE(region.admissible_centres.empty());
  EXPECT_TRUE(region.reachable.empty());
  EXPECT_DOUBLE_EQ(region.reachable_area_m2, 0.0);
  EXPECT_NEAR(region.edge_band_area_m2, 6.0, 1e-9);
}

// An outline on which CGAL's straight skeleton returns a non-simple inset (found by fuzzing):
// the centres come from capsules round the edges instead, and every one of them is at least the
// reach from the pour's boundary.
TEST(CoverageRegionTest, CentresOfAnOutlineTheSkeletonFailsOnKeepTheReach) {
  const Ring outline{{{0, 0},
                      {3.5, 0},
                      {3.2, 1.5},
                      {4.5, 1.0},
                      {4.5, 0},
                      {8, 0},
                      {8, 8},
                      {4.5, 4},
                      {4.5, 2.5},
                      {3.5, 2.5},
                      {3.5, 4},
                      {0, 4}}};
  EXPECT_THROW(internal::Inset({outline, {}}, 0.9), internal::InsetFailed);
  const Reachability region = ReachableRegion(SiteFromOuter(outline), Footprint{});
  ASSERT_EQ(region.admissible_centres.size(), 2u);
  double nearest = 1e300;
  for (const PolygonWithHoles& part : region.admissible_centres)
    for (const Point2& v : part.outer.points)
      for (size_t i = 0; i < outline.points.size(); ++i)
        nearest =
            std::min(nearest, DistanceToSegment(v, outline.points[i],
                                                outline.points[(i + 1) % outline.points.size()]));
  EXPECT_GE(nearest, 0.9 - 1e-9);
  EXPECT_LT(nearest, 0.91);  // and not needlessly far
  EXPECT_GT(region.reachable_area_m2, 25.0);
}

TEST(CoverageRegionTest, InvalidFootprintThrows) {
  Footprint footprint;
  footprint.disc_radius_m = -0.1;
  try {
    ReachableRegion(SiteFromOuter(Rectangle(0, 0, 10, 10)), footprint);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "ReachableRegion: footprint: disc_radius_m must be a positive finite length, got "
                 "-0.100000");
  }
}

// Reachable + edge bands + obstacles account for the pour, the reachable region lies on the slab
// and off every obstacle's clearance, on every map and on seeded random pours.
void CheckAccounting(const Site& site, const std::string& name) {
  const Reachability region = ReachableRegion(site, Footprint{});
  const double total =
      region.reachable_area_m2 + region.edge_band_area_m2 + region.obstacle_area_m2;
  EXPECT_LE(std::fabs(total - region.pour_area_m2), 1e-3 * region.pour_area_m2) << name;
  EXPECT_GT(region.reachable_area_m2, 0.5 * region.pour_area_m2) << name;
  Region keep_out;
  for (const Obstacle& o : site.obstacles) {
    // True circles, and clearance by a circumscribed polygon of more sides than the library's.
    const PolygonWithHoles shape = ObstacleShape(o);
    if (o.clearance_m > 0)
      for (const auto& p :
           internal::MinkowskiSum({shape}, CirclePolygon({0, 0}, o.clearance_m * 0.999, 64, false)))
        keep_out.push_back(p);
    else
      keep_out.push_back(shape);
  }
  EXPECT_NEAR(internal::ExactArea(internal::Difference(region.reachable, {site.pour})), 0.0, 1e-9)
      << name;
  if (!keep_out.empty()) {
    EXPECT_NEAR(internal::ExactArea(internal::Intersection(region.reachable, keep_out)), 0.0, 1e-9)
        << name;
  }
  for (const EdgeBand& band : region.edge_bands) EXPECT_GT(band.area_m2, 0.0) << name;
}

TEST(CoverageRegionTest, AccountingOnEveryMap) {
  for (const std::string& name : MapNames()) CheckAccounting(LoadMap(name), name);
}

TEST(CoverageRegionTest, AccountingOnRandomPours) {
  for (unsigned seed = 1; seed <= 15; ++seed)
    CheckAccounting(RandomSite(seed), "seed " + std::to_string(seed));
}

}  // namespace
}  // namespace trowel::coverage
