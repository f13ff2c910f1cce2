#include "planner/ordering.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace trowel::planner {
namespace {

using coverage::Pose2;

// Euclidean hops: a stand-in cost with a known brute-force optimum.
double Euclid(const Pose2& a, const Pose2& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

std::vector<CellWays> RandomCells(int n, std::mt19937& random) {
  std::uniform_real_distribution<double> where(0.0, 50.0), size(1.0, 6.0);
  std::vector<CellWays> cells;
  for (int i = 0; i < n; ++i) {
    const double x = where(random), y = where(random), w = size(random), h = size(random);
    CellWays c;
    // Four ways as for a cell of lanes: enter at one corner, leave at the opposite or adjacent one.
    const Pose2 corners[4] = {{x, y, 0}, {x + w, y, 0}, {x + w, y + h, 0}, {x, y + h, 0}};
    for (int k = 0; k < 4; ++k) {
      c.entry.push_back(corners[k]);
      c.exit.push_back(corners[(k + 2) % 4]);
    }
    cells.push_back(c);
  }
  return cells;
}

// Best cost of visiting cells in a fixed order, ways chosen optimally (layered shortest path).
double OrderCost(const Pose2& start, const std::vector<CellWays>& cells,
                 const std::vector<int>& order) {
  std::vector<double> cost(4);
  for (int w = 0; w < 4; ++w) cost[w] = Euclid(start, cells[order[0]].entry[w]);
  for (size_t i = 1; i < order.size(); ++i) {
    std::vector<double> next(4, INFINITY);
    for (int w = 0; w < 4; ++w)
      for (int p = 0; p < 4; ++p)
        next[w] = std::min(next[w],
                           cost[p] + Euclid(cells[order[i - 1]].exit[p], cells[order[i]].entry[w]));
    cost = next;
  }
  return *std::min_element(cost.begin(), cost.end());
}

double BruteForce(const Pose2& start, const std::vector<CellWays>& cells) {
  std::vector<int> order(cells.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  double best = INFINITY;
  do {
    best = std::min(best, OrderCost(start, cells, order));
  } while (std::next_permutation(order.begin(), order.end()));
  return best;
}

TEST(OrderCells, ExactForSmallPassesMatchesBruteForce) {
  std::mt19937 random(7);
  for (int trial = 0; trial < 10; ++trial) {
    const auto cells = RandomCells(6, random);
    const Pose2 start{0, 0, 0};
    const Tour tour = OrderCells(start, std::nullopt, cells, Euclid);
    ASSERT_EQ(tour.order.size(), 6u);
    EXPECT_NEAR(tour.cost, BruteForce(start, cells), 1e-9);
    std::vector<int> sorted = tour.order;
    std::sort(sorted.begin(), sorted.end());
    for (int i = 0; i < 6; ++i) EXPECT_EQ(sorted[i], i);
  }
}

// Above the exact limit the tour is a local optimum: no cell moved elsewhere and no stretch
// reversed (with ways re-chosen) within the move window makes it cheaper.
TEST(OrderCells, HeuristicForLargePassesIsALocalOptimum) {
  std::mt19937 random(11);
  for (int trial = 0; trial < 3; ++trial) {
    const auto cells = RandomCells(kExactTourCells + 5, random);
    const Pose2 start{0, 0, 0};
    const Tour tour = OrderCells(start, std::nullopt, cells, Euclid);
    ASSERT_EQ(tour.order.size(), cells.size());
    std::vector<int> sorted = tour.order;
    std::sort(sorted.begin(), sorted.end());
    for (size_t i = 0; i < sorted.size(); ++i) EXPECT_EQ(sorted[i], static_cast<int>(i));
    EXPECT_NEAR(OrderCost(start, cells, tour.order), tour.cost, 1e-9);
    const size_t n = tour.order.size();
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i > kTourMoveWindow ? i - kTourMoveWindow : 0;
           j < std::min(n, i + kTourMoveWindow + 1); ++j) {
        if (i == j) continue;
        std::vector<int> moved = tour.order;
        const int cell = moved[i];
        moved.erase(moved.begin() + static_cast<long>(i));
        moved.insert(moved.begin() + static_cast<long>(j), cell);
        EXPECT_GE(OrderCost(start, cells, moved), tour.cost - 1e-9);
        if (j > i) {
          std::vector<int> reversed = tour.order;
          std::reverse(reversed.begin() + static_cast<long>(i),
                       reversed.begin() + static_cast<long>(j) + 1);
          EXPECT_GE(OrderCost(start, cells, reversed), tour.cost - 1e-9);
        }
      }
  }
}

TEST(OrderCells, FinishPoseIsPartOfTheCost) {
  std::vector<CellWays> cells(2);
  cells[0].entry = {{10, 0, 0}};
  cells[0].exit = {{10, 1, 0}};
  cells[1].entry = {{-10, 0, 0}};
  cells[1].exit = {{-10, 1, 0}};
  // Two cells either side of the start: the tour ends on the side of the finish.
  const Tour to_west = OrderCells({0, 0, 0}, Pose2{-30, 1, 0}, cells, Euclid);
  EXPECT_EQ(to_west.order.front(), 0);
  const Tour to_east = OrderCells({0, 0, 0}, Pose2{30, 1, 0}, cells, Euclid);
  EXPECT_EQ(to_east.order.front(), 1);
}

// The bound only saves calls: the same tour, for fewer evaluations of the real cost.
TEST(OrderCells, BoundSavesCallsNotQuality) {
  std::mt19937 random(5);
  for (int n : {7, kExactTourCells + 4}) {
    const auto cells = RandomCells(n, random);
    int plain_calls = 0, bounded_calls = 0;
    const Tour plain =
        OrderCells({0, 0, 0}, std::nullopt, cells, [&](const Pose2& a, const Pose2& b) {
          ++plain_calls;
          return Euclid(a, b);
        });
    const Tour bounded = OrderCells(
        {0, 0, 0}, std::nullopt, cells,
        [&](const Pose2& a, const Pose2& b) {
          ++bounded_calls;
          return Euclid(a, b);
        },
        [](const Pose2& a, const Pose2& b) { return 0.9 * Euclid(a, b); });
    EXPECT_NEAR(bounded.cost, plain.cost, 1e-9) << n;
    EXPECT_EQ(bounded.order, plain.order) << n;
    EXPECT_LT(bounded_calls, plain_calls) << n;
  }
}

TEST(OrderCells, Deterministic) {
  std::mt19937 random(3);
  const auto cells = RandomCells(14, random);
  const Tour a = OrderCells({0, 0, 0}, std::nullopt, cells, Euclid);
  const Tour b = OrderCells({0, 0, 0}, std::nullopt, cells, Euclid);
  EXPECT_EQ(a.order, b.order);
  EXPECT_EQ(a.way, b.way);
}

}  // namespace
}  // namespace trowel::planner
