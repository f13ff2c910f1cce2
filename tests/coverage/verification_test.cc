#include "coverage/verification.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "coverage/decomposition.h"
#include "coverage/region.h"
#include "tests/coverage/test_sites.h"
#include "tests/coverage/trajectories.h"

namespace trowel::coverage {
namespace {

using testing::DriveLanes;
using testing::Rectangle;
using testing::SiteFromOuter;

struct Case {
  Reachability region;
  std::vector<Lane> lanes;
};

Case Rectangle8x5(double angle, double overlap = 0.5) {
  Case c;
  c.region = ReachableRegion(SiteFromOuter(Rectangle(0, 0, 8, 5)), Footprint{});
  LaneOptions options;
  options.overlap = overlap;
  c.lanes = LayLanes(DecomposeRegion(c.region.reachable, angle), c.region.admissible_centres,
                     Footprint{}, options);
  return c;
}

TEST(CoverageVerificationTest, StandingStillCoversTwoDiscs) {
  const Region region = {PolygonWithHoles{Rectangle(-3, -3, 3, 3), {}}};
  Footprint footprint;
  footprint.half_spacing_m = 0.6;  // discs apart: 2 π R2²
  const CoverageReport report = VerifyCoverage(region, {{0, 0, 0, 0, 0}}, footprint);
  // Small discs on a 5 cm raster: within 1 %.
  EXPECT_NEAR(report.covered_area_m2, 2 * M_PI * 0.45 * 0.45, 0.01 * 2 * M_PI * 0.45 * 0.45);
  EXPECT_EQ(report.uncovered.size(), 1u);  // the square with two round holes
  EXPECT_EQ(report.uncovered[0].holes.size(), 2u);
  EXPECT_NEAR(report.uncovered_area_m2, 36 - report.covered_area_m2, 1e-9);
}

// The raster (5 cm) against CGAL's exact union of the same swept capsules.
TEST(CoverageVerificationTest, RasterIsWithinHalfAPercentOfExact) {
  for (double angle : {0.0, 0.4}) {
    Case c = Rectangle8x5(angle);
    for (Lane& lane : c.lanes) lane.pass = (&lane - &c.lanes[0]) % 2;  // two interleaved "passes"
    // Coarse samples keep the exact union small; both methods sweep the same chords.
    const std::vector<TimedPose> poses = DriveLanes(c.lanes, 5.0, 1.0, 15 * M_PI / 180);
    const CoverageReport raster = VerifyCoverage(c.region.reachable, poses, Footprint{});
    const CoverageReport exact = VerifyCoverageExact(c.region.reachable, poses, Footprint{});
    EXPECT_NEAR(raster.covered_area_m2, exact.covered_area_m2, 0.005 * exact.covered_area_m2);
    ASSERT_EQ(raster.passes.size(), 2u);
    ASSERT_EQ(exact.passes.size(), 2u);
    for (int p = 0; p < 2; ++p) {
      EXPECT_NEAR(raster.passes[p].covered_area_m2, exact.passes[p].covered_area_m2,
                  0.005 * exact.passes[p].covered_area_m2);
      EXPECT_LT(exact.passes[p].coverage_ratio, exact.coverage_ratio);  // each half misses some
    }
    EXPECT_NEAR(raster.coverage_ratio, exact.coverage_ratio, 0.005);
  }
}

TEST(CoverageVerificationTest, SkippedLaneShowsAsUncoveredBand) {
  // No overlap: three lanes 1.6 m apart with 1.8 m swaths, at y = 0.9, 2.5 and 4.1.
  const Case c = Rectangle8x5(0.0, 0.0);
  ASSERT_EQ(c.lanes.size(), 3u);
  const double full =
      VerifyCoverage(c.region.reachable, DriveLanes(c.lanes, 0.5, 0.1, 0.1), Footprint{})
          .coverage_ratio;
  EXPECT_GT(full, 0.95);
  // Skip the middle lane: drive the first, up the east end, back along the third. The band
  // y in [1.8, 3.2] west of the climb at x = 7.1 (whose swath reaches x = 6.2) stays unfinished.
  const Lane first = c.lanes[0];
  const Lane third{c.lanes[2].end, c.lanes[2].start, 0, 0};
  ASSERT_NEAR(first.end.x_m, 7.1, 1e-5);
  ASSERT_NEAR(third.start.x_m, 7.1, 1e-5);
  const CoverageReport report =
      VerifyCoverage(c.region.reachable, DriveLanes({first, third}, 0.5, 0.1, 0.1), Footprint{});
  EXPECT_LT(report.coverage_ratio, full - 0.1);
  // The band's middle is uncovered, the driven lanes are not.
  for (double x = 1.0; x < 5.6; x += 0.5) {
    EXPECT_TRUE(Contains(report.uncovered, {x, 2.5})) << x;
    EXPECT_FALSE(Contains(report.uncovered, {x, first.start.y_m})) << x;
    EXPECT_FALSE(Contains(report.uncovered, {x, third.start.y_m})) << x;
  }
  EXPECT_FALSE(Contains(report.uncovered, {7.1, 2.5}));  // the climb at the east end
  EXPECT_GT(report.uncovered_area_m2, 6.2 * 1.4);
  double total = 0.0;
  for (const auto& u : report.uncovered) total += Area(u);
  // The raster's polygons hold the raster's uncovered area (to its cells along the boundary).
  EXPECT_NEAR(total, report.uncovered_area_m2, 0.05 * report.uncovered_area_m2);
}

// Built up in pieces, with a look after each, the coverage is VerifyCoverage's of the whole
// trajectory, cell for cell; a copy goes on from where the original was.
TEST(CoverageVerificationTest, ATrajectoryVerifiedAsItGrowsGivesTheWholeTrajectorysReport) {
  Case c = Rectangle8x5(0.3);
  for (Lane& lane : c.lanes) lane.pass = (&lane - &c.lanes[0]) % 2;
  const std::vector<TimedPose> poses = DriveLanes(c.lanes, 0.5, 0.1, 0.1);
  ASSERT_GT(poses.size(), 100u);
  const CoverageReport whole = VerifyCoverage(c.region.reachable, poses, Footprint{});
  TrajectoryCoverage growing(c.region.reachable, Footprint{});
  double last_ratio = -1.0;
  for (size_t from = 0; from < poses.size(); from += 37) {
    const size_t to = std::min(poses.size(), from + 37);
    growing.Extend(
        {poses.begin() + static_cast<long>(from), poses.begin() + static_cast<long>(to)});
    const CoverageReport so_far = growing.Report();
    EXPECT_GE(so_far.coverage_ratio, last_ratio);
    last_ratio = so_far.coverage_ratio;
    if (to == poses.size() / 2 / 37 * 37) {
      // A copy taken half way, finished on its own, ends the same.
      TrajectoryCoverage copy = growing;
      copy.Extend({poses.begin() + static_cast<long>(to), poses.end()});
      EXPECT_EQ(copy.Report().coverage_ratio, whole.coverage_ratio);
    }
  }
  const CoverageReport grown = growing.Report();
  EXPECT_EQ(grown.coverage_ratio, whole.coverage_ratio);
  ASSERT_EQ(grown.passes.size(), whole.passes.size());
  for (size_t p = 0; p < whole.passes.size(); ++p)
    EXPECT_EQ(grown.passes[p].coverage_ratio, whole.passes[p].coverage_ratio);
  EXPECT_EQ(grown.uncovered.size(), whole.uncovered.size());
  EXPECT_LT(whole.coverage_ratio, 1.0);  // something is left, so the comparison means something
}

TEST(CoverageVerificationTest, LaneSwathsOfARectangleCoverIt) {
  const Case c = Rectangle8x5(0.0);
  const auto links = LinkLanes(c.lanes, c.region.admissible_centres);
  const auto runs = PerimeterRuns(c.region.admissible_centres);
  EXPECT_GT(LaneCoverage(c.region.reachable, c.lanes, {}, {}, Footprint{}).coverage_ratio, 0.98);
  EXPECT_GE(LaneCoverage(c.region.reachable, c.lanes, links, runs, Footprint{}).coverage_ratio,
            0.9999);
}

TEST(CoverageVerificationTest, PreconditionsThrow) {
  const Region region = {PolygonWithHoles{Rectangle(0, 0, 5, 5), {}}};
  RasterOptions coarse;
  coarse.cell_size_m = 0.1;
  EXPECT_THROW(VerifyCoverage(region, {}, Footprint{}, coarse), std::invalid_argument);
  try {
    VerifyCoverage(region, {{0, 1, 1, 0, 32}}, Footprint{});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "VerifyCoverage: pass 32 is outside 0..31");
  }
}

}  // namespace
}  // namespace trowel::coverage
