// The one rule by which a pass's candidate drives are compared (internal/pass_planner.h).
#include "planner/internal/pass_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace trowel::planner::internal {
namespace {

// A candidate that ends after driving `drive_m` straight, with the given coverage ratio.
PassCandidate CandidateAfter(double drive_m, double ratio) {
  const dynamics::Machine machine;
  Executor ex(machine, dynamics::State{});
  if (drive_m > 0.0) {
    EXPECT_TRUE(ex.Advance(drive_m, dynamics::MaxSpeed(machine), SegmentRole::kLane, 0));
  }
  return {ex, Drive{}, ratio};
}

TEST(Better, FinishingThePassBeatsEndingSooner) {
  const PassCandidate slow_done = CandidateAfter(20.0, kMopUpTargetRatio);
  const PassCandidate fast_short = CandidateAfter(5.0, kMopUpTargetRatio - 1e-3);
  ASSERT_GT(slow_done.end.time_s(), fast_short.end.time_s());
  EXPECT_TRUE(Better(slow_done, fast_short));
  EXPECT_FALSE(Better(fast_short, slow_done));
}

TEST(Better, OfTwoThatFinishTheSoonerWins) {
  const PassCandidate fast = CandidateAfter(5.0, 0.998);
  const PassCandidate slow = CandidateAfter(20.0, 1.0);
  EXPECT_TRUE(Better(fast, slow));
  EXPECT_FALSE(Better(slow, fast));
  EXPECT_FALSE(Better(fast, fast));  // a tie keeps what is kept
}

TEST(Better, OfTwoThatFallShortTheOneCoveringMoreWins) {
  const PassCandidate more = CandidateAfter(20.0, 0.99);
  const PassCandidate less = CandidateAfter(5.0, 0.95);
  EXPECT_TRUE(Better(more, less));
  EXPECT_FALSE(Better(less, more));
}

double OpenTourLength(coverage::Point2 from, const std::vector<coverage::Point2>& tour) {
  double length = 0.0;
  for (const coverage::Point2& p : tour) {
    length += std::hypot(p.x_m - from.x_m, p.y_m - from.y_m);
    from = p;
  }
  return length;
}

// Points on a line, given in a scrambled order: the tour runs along the line, out to the near end
// and back past the start to the far one, never zigzagging.
TEST(MopUpTour, PointsOnALineAreVisitedAlongIt) {
  const std::vector<coverage::Point2> targets{{5, 0}, {-1, 0}, {2, 0}, {9, 0}, {1, 0}, {7, 0}};
  const std::vector<coverage::Point2> tour = MopUpTour(targets, {0, 0});
  ASSERT_EQ(tour.size(), targets.size());
  EXPECT_NEAR(OpenTourLength({0, 0}, tour), 1.0 + 1.0 + 9.0, 1e-9);
}

// On scattered points the tour visits each once and is no longer than nearest-neighbour alone;
// on this set (seeded) 2-opt shortens it.
TEST(MopUpTour, EveryTargetOnceAndNoLongerThanNearestFirst) {
  std::vector<coverage::Point2> targets;
  unsigned state = 12345u;
  auto next = [&]() {
    state = state * 1103515245u + 12345u;
    return static_cast<double>((state >> 8) % 10000) / 100.0;
  };
  for (int i = 0; i < 60; ++i) targets.push_back({next(), next()});
  const coverage::Point2 from{50.0, 50.0};
  const std::vector<coverage::Point2> tour = MopUpTour(targets, from);
  ASSERT_EQ(tour.size(), targets.size());
  for (const coverage::Point2& t : targets)
    EXPECT_EQ(
        std::count_if(tour.begin(), tour.end(),
                      [&](const coverage::Point2& p) { return p.x_m == t.x_m && p.y_m == t.y_m; }),
        1);
  // Nearest first, as the other layouts' mop-up visits them.
  std::vector<coverage::Point2> left = targets, nearest;
  coverage::Point2 at = from;
  while (!left.empty()) {
    size_t best = 0;
    for (size_t i = 1; i < left.size(); ++i)
      if (std::hypot(left[i].x_m - at.x_m, left[i].y_m - at.y_m) <
          std::hypot(left[best].x_m - at.x_m, left[best].y_m - at.y_m))
        best = i;
    at = left[best];
    nearest.push_back(at);
    left.erase(left.begin() + static_cast<long>(best));
  }
  EXPECT_LT(OpenTourLength(from, tour), OpenTourLength(from, nearest));
}

}  // namespace
}  // namespace trowel::planner::internal
