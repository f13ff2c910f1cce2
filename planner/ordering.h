// The order in which a pass visits its cells, and how each cell is entered and left.
//
// A cell's lanes can be run in four ways: in the order coverage laid them or reversed, and with
// every lane's direction as laid or flipped. Each way fixes where the machine enters the cell
// (the first lane's start) and where it leaves (the last lane's end). Choosing one way per cell
// and an order of the cells is a generalised travelling-salesman problem, solved here as in
// Bähnemann et al., "Revisiting Boustrophedon Coverage Path Planning as a Generalized Traveling
// Salesman Problem" (FSR 2019), with route times as costs: exactly by dynamic programming over
// subsets for small passes, otherwise by a greedy tour improved by moving a cell or reversing a
// stretch among its neighbours in the tour (re-choosing every cell's way) until nothing improves.
// The cost of a hop is given by the caller (real route times).
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include "coverage/geometry.h"

namespace trowel::planner {

struct CellWays {
  // For each way: where it enters and where it leaves (poses of the machine), and its own
  // (inner) time.
  std::vector<coverage::Pose2> entry;
  std::vector<coverage::Pose2> exit;
};

struct Tour {
  std::vector<int> order;  // cell indices
  std::vector<int> way;    // way chosen per position in `order`
  double cost = 0.0;       // hop costs only (cells' inner time is the same whichever way)
};

// Cost of moving from one pose to another; +inf if there is no way.
using HopCost = std::function<double(const coverage::Pose2& from, const coverage::Pose2& to)>;

// A cheap bound that never exceeds HopCost (e.g. straight-line distance over top speed plus the
// net heading change over the top turn rate). With it the search skips the real cost wherever
// the bound alone shows a choice cannot win, and gets the same tour with far fewer calls.
using HopBound = std::function<double(const coverage::Pose2& from, const coverage::Pose2& to)>;

// Above kExactTourCells, local moves reach at most this many places along the tour: a cell is
// moved, or a stretch reversed, among its neighbours in the tour, which is where improvements
// are found; the route queries a move elsewhere would need cost more than they return.
inline constexpr size_t kTourMoveWindow = 4;

// Largest pass solved exactly (2^n · n · ways² work).
inline constexpr int kExactTourCells = 9;

// Orders the cells starting from `start`, optionally ending at `finish`. Every cell must be
// reachable (the caller leaves out, and reports, cells the route planner cannot reach).
// Deterministic.
Tour OrderCells(const coverage::Pose2& start, const std::optional<coverage::Pose2>& finish,
                const std::vector<CellWays>& cells, const HopCost& cost,
                const HopBound& bound = {});

}  // namespace trowel::planner
