#include "coverage/sweep_direction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "coverage/decomposition.h"
#include "coverage/region.h"
#include "tests/coverage/test_sites.h"

namespace trowel::coverage {
namespace {

const double kDeg = M_PI / 180.0;

// Angular distance between two lane directions (θ and θ + π are the same).
double DirectionError(double a, double b) {
  const double d = std::fabs(std::remainder(a - b, M_PI));
  return d;
}

TEST(CoverageSweepDirectionTest, LongThinStripRunsAlongIt) {
  for (double angle_deg : {0.0, 10.0, 30.0, 75.0, 120.0, 163.0}) {
    const Site strip = testing::Strip(40.0, 3.0, angle_deg * kDeg);
    const Reachability region = ReachableRegion(strip, Footprint{});
    const SweepSearch search =
        BestSweepAngle(region.reachable, region.admissible_centres, Footprint{}, LaneOptions{});
    EXPECT_LT(DirectionError(search.best_sweep_angle_rad, angle_deg * kDeg), 1e-6) << angle_deg;
  }
}

TEST(CoverageSweepDirectionTest, RectangleRunsAlongItsLongSide) {
  const Reachability region =
      ReachableRegion(testing::SiteFromOuter(testing::Rectangle(0, 0, 20, 30)), Footprint{});
  const SweepSearch search =
      BestSweepAngle(region.reachable, region.admissible_centres, Footprint{}, LaneOptions{});
  EXPECT_LT(DirectionError(search.best_sweep_angle_rad, 90 * kDeg), 1e-6);
  ASSERT_GE(search.candidates.size(), static_cast<size_t>(kSweepGridSteps));
  for (size_t i = 1; i < search.candidates.size(); ++i)
    EXPECT_LE(search.candidates[i - 1].altitude_m, search.candidates[i].altitude_m);
}

// The search estimates on the floating-point decomposition and counts exactly only the
// candidates in contention; it still picks what counting every candidate exactly would, and
// hands back the exact cells of its choice.
TEST(CoverageSweepDirectionTest, ChoosesWhatCountingEveryCandidateExactlyWould) {
  std::vector<Site> sites;
  for (const std::string& name : testing::MapNames()) sites.push_back(testing::LoadMap(name));
  for (unsigned seed = 1; seed <= 6; ++seed) sites.push_back(testing::RandomSite(seed));
  const Footprint footprint;
  for (const Site& site : sites) {
    const Reachability region = ReachableRegion(site, footprint);
    const SweepSearch search =
        BestSweepAngle(region.reachable, region.admissible_centres, footprint, LaneOptions{});
    const SweepCandidate* best = nullptr;
    int best_lanes = 0, best_cells = 0;
    for (const SweepCandidate& c : search.candidates) {
      const Decomposition d =
          DecomposeRegion(region.reachable, c.sweep_angle_rad, {footprint.swath_width_m()});
      const int cells = static_cast<int>(d.cells.size());
      const int lanes =
          static_cast<int>(LayLanes(d, region.admissible_centres, footprint, LaneOptions{}).size());
      if (c.exact) {
        EXPECT_EQ(c.cell_count, cells) << site.name;
        EXPECT_EQ(c.lane_count, lanes) << site.name;
      }
      if (!best || lanes < best_lanes || (lanes == best_lanes && cells < best_cells)) {
        best = &c;
        best_lanes = lanes;
        best_cells = cells;
      }
    }
    ASSERT_NE(best, nullptr) << site.name;
    EXPECT_EQ(search.best_sweep_angle_rad, best->sweep_angle_rad) << site.name;
    EXPECT_TRUE(best->exact) << site.name;
    const Decomposition chosen =
        DecomposeRegion(region.reachable, search.best_sweep_angle_rad, {footprint.swath_width_m()});
    ASSERT_EQ(search.best_decomposition.cells.size(), chosen.cells.size()) << site.name;
    for (size_t k = 0; k < chosen.cells.size(); ++k)
      EXPECT_EQ(search.best_decomposition.cells[k].boundary.points.size(),
                chosen.cells[k].boundary.points.size())
          << site.name;
  }
}

// Property: the chosen direction needs no more lanes than any of 12 random directions.
TEST(CoverageSweepDirectionTest, BestNeedsNoMoreLanesThanRandomDirections) {
  std::vector<Site> sites = {testing::LoadMap("warehouse_bay"), testing::LoadMap("l_shape"),
                             testing::LoadMap("curved_edge")};
  for (unsigned seed = 1; seed <= 4; ++seed) sites.push_back(testing::RandomSite(seed));
  std::mt19937 rng(11);
  const Footprint footprint;
  for (const Site& site : sites) {
    const Reachability region = ReachableRegion(site, footprint);
    const SweepSearch search =
        BestSweepAngle(region.reachable, region.admissible_centres, footprint, LaneOptions{});
    auto lanes_at = [&](double angle) {
      const Decomposition d = DecomposeRegion(region.reachable, angle, {footprint.swath_width_m()});
      return LayLanes(d, region.admissible_centres, footprint, LaneOptions{}).size();
    };
    const size_t best = lanes_at(search.best_sweep_angle_rad);
    for (int k = 0; k < 12; ++k) {
      const double angle = std::uniform_real_distribution<double>(0, M_PI)(rng);
      EXPECT_LE(best, lanes_at(angle)) << site.name << " at " << angle / kDeg << " deg";
    }
  }
}

}  // namespace
}  // namespace trowel::coverage
