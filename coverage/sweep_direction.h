// Choosing the direction lanes run in: the one that needs the fewest lanes, hence turns.
//
// Every lane ends in a turn, and turns are where a trowel loses time and leaves marks, so the
// criterion is the fewest lanes (ties: fewest cells, then the smaller sum of altitudes). The lane
// count is a step function of the angle, so it is evaluated, by decomposing and laning, at
// candidate directions: every 10°, and along every edge of the region at least a swath long,
// which is where Huang's sum of altitudes (decomposition.h), a smooth proxy for it, has its
// minima. Candidates are reported ranked by altitude.
#pragma once

#include <functional>

#include <vector>

#include "coverage/footprint.h"
#include "coverage/geometry.h"
#include "coverage/lanes.h"

namespace trowel::coverage {

struct SweepCandidate {
  double sweep_angle_rad = 0.0;  // in [0, π)
  double altitude_m = 0.0;       // SumOfAltitudes_m
  int lane_count = 0;
  int cell_count = 0;
};

struct SweepSearch {
  double best_sweep_angle_rad = 0.0;
  std::vector<SweepCandidate> candidates;  // ranked by altitude
};

// Grid candidates: every 180° / kSweepGridSteps (10°).
inline constexpr int kSweepGridSteps = 18;

// @throws std::invalid_argument if the footprint or options are not valid.
// `checkpoint`, when given, is called before each candidate is decomposed; it may throw to
// abandon the search (a caller's cancellation).
SweepSearch BestSweepAngle(const Region& reachable, const Region& admissible_centres,
                           const Footprint& footprint, const LaneOptions& options,
                           const std::function<void()>& checkpoint = {});

}  // namespace trowel::coverage
