// Properties of whole coverage plans on every map and on seeded random pours.
#include "coverage/plan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "tests/coverage/test_sites.h"

namespace trowel::coverage {
namespace {

// Every map with the direction searched, and seeded random pours at seeded random directions.
const std::vector<std::pair<Site, CoveragePlan>>& Plans() {
  static const auto plans = [] {
    std::vector<std::pair<Site, CoveragePlan>> out;
    for (const std::string& name : testing::MapNames()) {
      const Site site = testing::LoadMap(name);
      out.push_back({site, PlanCoverage(site, Footprint{}, {})});
    }
    std::mt19937 rng(5);
    for (unsigned seed = 1; seed <= 12; ++seed) {
      const Site site = testing::RandomSite(seed);
      CoverageOptions options;
      options.sweep_angle_rad = std::uniform_real_distribution<double>(0, M_PI)(rng);
      out.push_back({site, PlanCoverage(site, Footprint{}, options)});
    }
    return out;
  }();
  return plans;
}

// Every swath (lane, link, perimeter run; the capsule of radius L + R2 about the centre's path)
// lies on the slab, outside blockouts and off every obstacle with its clearance, measured against
// the true geometry (round columns as circles).
TEST(CoveragePlanTest, EverySwathStaysOnTheSlabAndOffObstacles) {
  const double reach = Footprint{}.reach_m();
  for (const auto& [site, plan] : Plans()) {
    for (const PassPlan& pass : plan.passes) {
      for (const Lane& lane : pass.lanes)
        ASSERT_LE(testing::Intrusion(lane.start, lane.end, reach, site), 1e-5) << site.name;
      for (const Link& link : pass.links)
        ASSERT_LE(testing::Intrusion(link.start, link.end, reach, site), 1e-5) << site.name;
      for (const PerimeterRun& run : pass.perimeter_runs) {
        const auto& p = run.path.points;
        for (size_t i = 0; i < p.size(); ++i)
          ASSERT_LE(testing::Intrusion(p[i], p[(i + 1) % p.size()], reach, site), 1e-5)
              << site.name;
      }
    }
  }
}

TEST(CoveragePlanTest, LanesCoverTheReachableRegionOnEveryPass) {
  for (const auto& [site, plan] : Plans()) {
    ASSERT_EQ(plan.lane_coverage.passes.size(), plan.passes.size()) << site.name;
    for (const PassCoverage& pass : plan.lane_coverage.passes)
      EXPECT_GE(pass.coverage_ratio, 0.99) << site.name << " pass " << pass.pass;
    // Lanes alone, without links and perimeter runs, leave only the scallops at their ends.
    for (const PassCoverage& pass : plan.lanes_only_coverage.passes)
      EXPECT_GE(pass.coverage_ratio, 0.85) << site.name << " pass " << pass.pass;
  }
}

TEST(CoveragePlanTest, PassesCrossAtRightAnglesByDefault) {
  const Site site = testing::LoadMap("rectangle");
  CoverageOptions options;
  options.passes = 3;
  options.sweep_angle_rad = 0.25;
  const CoveragePlan crossed = PlanCoverage(site, Footprint{}, options);
  ASSERT_EQ(crossed.passes.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(WrapAngle(crossed.passes[k].sweep_angle_rad - 0.25 - k * M_PI / 2), 0.0, 1e-12);
    for (const Lane& lane : crossed.passes[k].lanes) EXPECT_EQ(lane.pass, k);
  }
  options.cross_passes = false;
  const CoveragePlan same = PlanCoverage(site, Footprint{}, options);
  for (const PassPlan& pass : same.passes) EXPECT_DOUBLE_EQ(pass.sweep_angle_rad, 0.25);
  EXPECT_FALSE(same.sweep_search);
  EXPECT_TRUE(PlanCoverage(site, Footprint{}, {}).sweep_search);
}

TEST(CoveragePlanTest, OverlapSetsTheLaneSpacing) {
  const Site site = testing::LoadMap("rectangle");
  CoverageOptions options;
  options.passes = 1;
  options.sweep_angle_rad = 0.0;
  options.overlap = 0.0;
  EXPECT_EQ(PlanCoverage(site, Footprint{}, options).lane_count(), 12);  // 18.2 / 1.8 -> 11 gaps
  options.overlap = 0.5;
  EXPECT_EQ(PlanCoverage(site, Footprint{}, options).lane_count(), 22);
}

TEST(CoveragePlanTest, SlabTooSmallForTheMachineIsAResult) {
  const CoveragePlan plan =
      PlanCoverage(testing::SiteFromOuter(testing::Rectangle(0, 0, 1.5, 4)), Footprint{}, {});
  EXPECT_EQ(plan.lane_count(), 0);
  EXPECT_EQ(plan.cell_count(), 0);
  ASSERT_EQ(plan.lane_coverage.passes.size(), 2u);
  EXPECT_DOUBLE_EQ(plan.lane_coverage.passes[1].coverage_ratio, 0.0);
  EXPECT_NEAR(plan.region.edge_band_area_m2, 6.0, 1e-9);
}

TEST(CoveragePlanTest, InvalidOptionsThrow) {
  CoverageOptions options;
  options.passes = 0;
  try {
    PlanCoverage(testing::LoadMap("rectangle"), Footprint{}, options);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "PlanCoverage: passes must be 1..32, got 0");
  }
}

}  // namespace
}  // namespace trowel::coverage
