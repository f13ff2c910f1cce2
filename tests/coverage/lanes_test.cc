#include "coverage/lanes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "coverage/region.h"
#include "coverage/verification.h"
#include "tests/coverage/test_sites.h"

namespace trowel::coverage {
namespace {

using testing::Rectangle;
using testing::SiteFromOuter;

struct Laid {
  Reachability region;
  Decomposition decomposition;
  std::vector<Lane> lanes;
};

Laid LayRectangle(double w, double h, double angle, const Footprint& footprint, double overlap) {
  Laid out;
  out.region = ReachableRegion(SiteFromOuter(Rectangle(0, 0, w, h)), footprint);
  out.decomposition = DecomposeRegion(out.region.reachable, angle);
  LaneOptions options;
  options.overlap = overlap;
  out.lanes = LayLanes(out.decomposition, out.region.admissible_centres, footprint, options);
  return out;
}

// A W x H rectangle swept along x needs ceil((H - 2 reach) / spacing) + 1 lanes, the outer two at
// the reach from the long sides, each running the length less the reach at both ends.
TEST(CoverageLanesTest, RectangleGivesTheExactLaneCount) {
  const Footprint footprint;  // reach 0.9, swath 1.8
  struct Case {
    double w, h, overlap;
    int along_x, along_y;
  };
  // spacing 0.9: (20 - 1.8) / 0.9 = 20.2 -> 22 lanes; (30 - 1.8) / 0.9 = 31.3 -> 33.
  // spacing 1.26: 18.2 / 1.26 = 14.4 -> 16; 28.2 / 1.26 = 22.4 -> 24.
  // spacing 1.8: (9 - 1.8) / 1.8 = 4 exactly -> 5; (50 - 1.8) / 1.8 = 26.8 -> 28.
  for (const Case& c :
       {Case{30, 20, 0.5, 22, 33}, Case{30, 20, 0.3, 16, 24}, Case{50, 9, 0.0, 5, 28}}) {
    const double spacing = footprint.swath_width_m() * (1 - c.overlap);
    const Laid x = LayRectangle(c.w, c.h, 0.0, footprint, c.overlap);
    ASSERT_EQ(static_cast<int>(x.lanes.size()), c.along_x) << c.w << "x" << c.h;
    EXPECT_EQ(static_cast<int>(LayRectangle(c.w, c.h, M_PI / 2, footprint, c.overlap).lanes.size()),
              c.along_y);
    std::vector<double> offsets;
    for (const Lane& lane : x.lanes) {
      EXPECT_NEAR(lane.start.y_m, lane.end.y_m, 1e-9);
      EXPECT_NEAR(std::min(lane.start.x_m, lane.end.x_m), 0.9, 1e-5);
      EXPECT_NEAR(std::max(lane.start.x_m, lane.end.x_m), c.w - 0.9, 1e-5);
      offsets.push_back(lane.start.y_m);
    }
    std::sort(offsets.begin(), offsets.end());
    EXPECT_NEAR(offsets.front(), 0.9, 1e-5);
    EXPECT_NEAR(offsets.back(), c.h - 0.9, 1e-5);
    for (size_t i = 1; i < offsets.size(); ++i)
      EXPECT_LE(offsets[i] - offsets[i - 1], spacing + 1e-9);
  }
}

TEST(CoverageLanesTest, LanesAlternateDirectionAndLinksJoinThem) {
  const Laid laid = LayRectangle(30, 20, 0.0, Footprint{}, 0.5);
  for (size_t i = 1; i < laid.lanes.size(); ++i)
    EXPECT_NEAR(std::cos(laid.lanes[i].heading_rad() - laid.lanes[i - 1].heading_rad()), -1.0,
                1e-9);
  const std::vector<Link> links = LinkLanes(laid.lanes, laid.region.admissible_centres);
  ASSERT_EQ(links.size(), laid.lanes.size() - 1);
  for (const Link& link : links) {
    EXPECT_NEAR(link.length_m(), 18.2 / 21, 1e-6);
    EXPECT_NEAR(link.start.x_m, link.end.x_m, 1e-9);
  }
}

TEST(CoverageLanesTest, NoLinkAcrossAnObstacle) {
  // Two lanes either side of a column's keep-out: the straight move between their ends would
  // pass over it, so they are not linked.
  Site site = SiteFromOuter(Rectangle(0, 0, 10, 10));
  const Reachability region = ReachableRegion(site, Footprint{});
  Obstacle column;
  column.centre = {5, 5};
  column.radius_m = 0.3;
  site.obstacles.push_back(column);
  const Reachability with_column = ReachableRegion(site, Footprint{});
  const std::vector<Lane> lanes = {{{2, 2}, {2, 5}, 0, 0}, {{8, 5}, {8, 2}, 0, 0}};
  EXPECT_EQ(LinkLanes(lanes, region.admissible_centres).size(), 1u);
  EXPECT_TRUE(LinkLanes(lanes, with_column.admissible_centres).empty());
}

// With 2L > 2R2 the strip between the discs is left unfinished by each lane; lanes are laid so
// that some disc of another lane passes over every strip across the cell.
TEST(CoverageLanesTest, GapBetweenDiscsIsCovered) {
  Footprint footprint;
  footprint.disc_radius_m = 0.45;
  footprint.half_spacing_m = 0.7;  // gap 0.5 m
  const double h = 20.0;
  const Laid laid = LayRectangle(30, h, 0.0, footprint, 0.5);
  std::vector<std::pair<double, double>> strips;
  for (const Lane& lane : laid.lanes) {
    const double y = lane.start.y_m;
    strips.push_back({y - 1.15, y - 0.25});
    strips.push_back({y + 0.25, y + 1.15});
  }
  std::sort(strips.begin(), strips.end());
  double covered_to = 0.0;
  for (const auto& [lo, hi] : strips) {
    ASSERT_LE(lo, covered_to + 1e-6) << "unfinished strip at y = " << covered_to;
    covered_to = std::max(covered_to, hi);
  }
  EXPECT_GE(covered_to, h - 1e-6);
  // More lanes than the even spacing alone would give.
  EXPECT_GT(laid.lanes.size(), static_cast<size_t>(std::ceil((h - 2.3) / 1.15)) + 1);
  const auto links = LinkLanes(laid.lanes, laid.region.admissible_centres);
  const CoverageReport report =
      LaneCoverage(laid.region.reachable, laid.lanes, links, {}, footprint);
  EXPECT_GE(report.coverage_ratio, 0.99);
}

TEST(CoverageLanesTest, StripLittleWiderThanTheMachineGetsTwoLanesAtTheReach) {
  // 2.2 m and 1.9 m wide: wider than the 1.8 m reach circle, narrower than two lanes apart.
  for (double width : {2.2, 1.9}) {
    const Laid laid = LayRectangle(20, width, 0.0, Footprint{}, 0.5);
    ASSERT_EQ(laid.lanes.size(), 2u) << width;
    EXPECT_NEAR(std::min(laid.lanes[0].start.y_m, laid.lanes[1].start.y_m), 0.9, 1e-5);
    EXPECT_NEAR(std::max(laid.lanes[0].start.y_m, laid.lanes[1].start.y_m), width - 0.9, 1e-5);
  }
}

TEST(CoverageLanesTest, InvalidOptionsThrow) {
  const Laid laid = LayRectangle(10, 10, 0.0, Footprint{}, 0.5);
  LaneOptions options;
  options.overlap = 1.0;
  try {
    LayLanes(laid.decomposition, laid.region.admissible_centres, Footprint{}, options);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "LayLanes: overlap must be in [0, 1), got 1.000000");
  }
}

}  // namespace
}  // namespace trowel::coverage
