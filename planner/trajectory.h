// A plan's trajectory read against its segments: which segment each sample belongs to, and the
// runs of one pass and role that pictures and the plan path GeoJSON draw. The planner and the
// CLI read them here; the check (check.h) keeps its own reading, sharing little with the planner.
#pragma once

#include <cstddef>
#include <vector>

#include "dynamics/simulator.h"
#include "planner/primitives.h"

namespace trowel::planner {

// For each sample, the index of the segment in force over the step that ends at it (the first
// sample: the first segment). A sample on a boundary, within 1e-9 s, belongs to the segment that
// ends there. Empty when there are no segments.
std::vector<size_t> SegmentsOfSamples(const std::vector<PlanSegment>& segments,
                                      const std::vector<dynamics::Sample>& trajectory);

// For each sample, the pass of the segment SegmentsOfSamples gives it (all 0 without segments).
std::vector<int> SamplePasses(const std::vector<PlanSegment>& segments,
                              const std::vector<dynamics::Sample>& trajectory);

// A stretch of the trajectory driven in one pass and one role: samples [first, last], where
// `first` is the sample the stretch leaves from, so that consecutive runs join up.
struct TrajectoryRun {
  int pass = 0;
  SegmentRole role = SegmentRole::kTransit;
  size_t first = 0, last = 0;
};

// The trajectory cut into runs, in order; none for fewer than two samples or no segments.
std::vector<TrajectoryRun> RunsOf(const std::vector<PlanSegment>& segments,
                                  const std::vector<dynamics::Sample>& trajectory);

}  // namespace trowel::planner
