// Boustrophedon cell decomposition of the reachable region (Choset & Pignon 1997; Choset,
// "Coverage of known spaces: the boustrophedon cellular decomposition", Autonomous Robots 9,
// 2000).
//
// A slice, a line in the lane direction, sweeps across the region. Wherever the number of
// intervals in which the slice meets the region changes (Choset's critical points: a split
// where an obstacle or a notch begins, a merge where it ends) a cell ends and new ones begin.
// Inside a cell every slice meets the cell in one interval, so back-and-forth lanes along the
// slice cover it without leaving it. We get the cells from CGAL's trapezoidal (vertical)
// decomposition, which puts a wall at every vertex, by merging two neighbouring trapezoids
// whenever each is the other's only neighbour across their shared wall: exactly the walls at
// non-critical vertices disappear.
//
// Sweep angle: the direction the lanes run (and the slice lies), radians CCW from +x in the site
// frame; θ and θ + π give the same cells.
#pragma once

#include <vector>

#include "coverage/geometry.h"

namespace trowel::coverage {

struct Cell {
  int id = 0;     // index in Decomposition::cells
  Ring boundary;  // site frame, CCW
  double area_m2 = 0.0;
  std::vector<int> neighbours;  // cells sharing part of a wall with this one, ascending
};

struct Decomposition {
  double sweep_angle_rad = 0.0;
  // Ordered by where the sweep meets them (then by position along the slice).
  std::vector<Cell> cells;
};

struct DecompositionOptions {
  // Cells narrower than this across the lanes are merged into a neighbour where the union still
  // meets every slice in one interval. Near-simultaneous critical points (a row of columns of
  // slightly different sizes) make slivers that would each cost a lane of their own; merged,
  // the neighbour's outermost lane covers them. Default 0: Choset's cells exactly. The planner
  // uses the swath width.
  double merge_below_width_m = 0.0;
  // Trapezoids by CGAL's exact decomposition (true), or by a floating-point sweep of the same
  // walls (false): the same faces, their corners rounded differently (a wall's end on an edge is
  // interpolated in doubles rather than constructed exactly), at a few hundredths of the cost.
  // Choset's cells come out the same; merged ones may not, since chains of equal width (above
  // and below a column) are merged in the order the faces come in, which differs. So the sweep
  // gives estimates (BestSweepAngle ranks its ~20 directions by it), and cells that are laned and
  // driven come from the exact one.
  bool exact = true;
};

Decomposition DecomposeRegion(const Region& region, double sweep_angle_rad,
                              const DecompositionOptions& options = {});

// Sum over all slices of the length of region they cross, per unit sweep: ∫ n(s) ds, where n is
// the number of intervals at sweep position s, = ½ Σ over edges of |edge · normal|. Lanes spaced d
// apart number about this / d plus one per cell, so it ranks sweep directions (Huang, "Optimal
// line-sweep-based decompositions for coverage algorithms", ICRA 2001) without decomposing.
double SumOfAltitudes_m(const Region& region, double sweep_angle_rad);

}  // namespace trowel::coverage
