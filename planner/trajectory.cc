#include "planner/trajectory.h"

namespace trowel::planner {

std::vector<size_t> SegmentsOfSamples(const std::vector<PlanSegment>& segments,
                                      const std::vector<dynamics::Sample>& trajectory) {
  std::vector<size_t> of;
  if (segments.empty()) return of;
  of.reserve(trajectory.size());
  size_t seg = 0;
  for (const dynamics::Sample& sample : trajectory) {
    while (seg + 1 < segments.size() &&
           sample.t_s > segments[seg].start_s + segments[seg].duration_s + 1e-9)
      ++seg;
    of.push_back(seg);
  }
  return of;
}

std::vector<int> SamplePasses(const std::vector<PlanSegment>& segments,
                              const std::vector<dynamics::Sample>& trajectory) {
  std::vector<int> passes(trajectory.size(), 0);
  const std::vector<size_t> of = SegmentsOfSamples(segments, trajectory);
  for (size_t i = 0; i < of.size(); ++i) passes[i] = segments[of[i]].pass;
  return passes;
}

std::vector<TrajectoryRun> RunsOf(const std::vector<PlanSegment>& segments,
                                  const std::vector<dynamics::Sample>& trajectory) {
  std::vector<TrajectoryRun> runs;
  if (trajectory.size() < 2 || segments.empty()) return runs;
  const std::vector<size_t> of = SegmentsOfSamples(segments, trajectory);
  for (size_t i = 1; i < trajectory.size(); ++i) {
    const PlanSegment& s = segments[of[i]];
    if (runs.empty() || runs.back().pass != s.pass || runs.back().role != s.role)
      runs.push_back({s.pass, s.role, i - 1, i});
    else
      runs.back().last = i;
  }
  return runs;
}

}  // namespace trowel::planner
