// Choosing the direction lanes run in: the one that needs the fewest lanes, hence turns.
//
// Every lane ends in a turn, and turns are where a trowel loses time and leaves marks, so the
// criterion is the fewest lanes (ties: fewest cells, then the smaller sum of altitudes). The lane
// count is a step function of the angle, so it is evaluated, by decomposing and laning, at
// candidate directions: every 10°, and along every edge of the region at least a swath long,
// which is where Huang's sum of altitudes (decomposition.h), a smooth proxy for it, has its
// minima. Counting all of them exactly would take ~20 exact decompositions, so each is first
// estimated on the floating-point decomposition, and only those within kSweepContention of the
// best estimate are counted exactly; the best of those is chosen. Candidates are reported ranked
// by altitude.
#pragma once

#include <functional>
#include <vector>

#include "coverage/decomposition.h"
#include "coverage/footprint.h"
#include "coverage/geometry.h"
#include "coverage/lanes.h"

namespace trowel::coverage {

struct SweepCandidate {
  double sweep_angle_rad = 0.0;  // in [0, π)
  double altitude_m = 0.0;       // SumOfAltitudes_m
  // Of the exact cells when `exact`, else the estimate of the floating-point decomposition.
  int lane_count = 0;
  int cell_count = 0;
  bool exact = false;
};

struct SweepSearch {
  double best_sweep_angle_rad = 0.0;
  std::vector<SweepCandidate> candidates;  // ranked by altitude
  // The exact decomposition at best_sweep_angle_rad (merging below the swath width), which the
  // first pass is laned on: PlanCoverage reuses it rather than decomposing again.
  Decomposition best_decomposition;
};

// Candidates whose estimated lane count is at most this factor of the best estimate, plus
// kSweepContentionLanes, are counted exactly. Estimates were seen up to 10% off the exact count
// on the sample maps (equal-width slivers merged the other way), so the exact best is among them.
inline constexpr double kSweepContention = 1.25;
inline constexpr int kSweepContentionLanes = 2;

// Grid candidates: every 180° / kSweepGridSteps (10°).
inline constexpr int kSweepGridSteps = 18;

// @throws std::invalid_argument if the footprint or options are not valid.
// `checkpoint`, when given, is called before each candidate is decomposed; it may throw to
// abandon the search (a caller's cancellation).
SweepSearch BestSweepAngle(const Region& reachable, const Region& admissible_centres,
                           const Footprint& footprint, const LaneOptions& options,
                           const std::function<void()>& checkpoint = {});

}  // namespace trowel::coverage
