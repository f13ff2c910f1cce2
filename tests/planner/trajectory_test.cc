// Reading a trajectory against its segments (planner/trajectory.h).
#include "planner/trajectory.h"

#include <gtest/gtest.h>

namespace trowel::planner {
namespace {

PlanSegment Segment(SegmentRole role, int pass, double start_s, double duration_s) {
  PlanSegment s;
  s.role = role;
  s.pass = pass;
  s.start_s = start_s;
  s.duration_s = duration_s;
  return s;
}

std::vector<dynamics::Sample> SamplesAt(const std::vector<double>& times) {
  std::vector<dynamics::Sample> samples;
  for (double t : times) {
    dynamics::Sample s;
    s.t_s = t;
    samples.push_back(s);
  }
  return samples;
}

// A lane and a turn of pass 0, then a lane of pass 1; a sample on each boundary.
const std::vector<PlanSegment> kSegments = {Segment(SegmentRole::kLane, 0, 0.0, 1.0),
                                            Segment(SegmentRole::kTurn, 0, 1.0, 0.5),
                                            Segment(SegmentRole::kLane, 1, 1.5, 1.0)};

TEST(Trajectory, ASampleOnABoundaryBelongsToTheSegmentThatEndsThere) {
  const auto of = SegmentsOfSamples(kSegments, SamplesAt({0.0, 0.5, 1.0, 1.25, 1.5, 2.0, 2.5}));
  EXPECT_EQ(of, (std::vector<size_t>{0, 0, 0, 1, 1, 2, 2}));
  EXPECT_TRUE(SegmentsOfSamples({}, SamplesAt({0.0, 1.0})).empty());
}

TEST(Trajectory, RunsJoinUpAtTheSampleTheyLeaveFrom) {
  const auto runs = RunsOf(kSegments, SamplesAt({0.0, 0.5, 1.0, 1.25, 1.5, 2.0, 2.5}));
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0].role, SegmentRole::kLane);
  EXPECT_EQ(runs[0].pass, 0);
  EXPECT_EQ(runs[0].first, 0u);
  EXPECT_EQ(runs[0].last, 2u);
  EXPECT_EQ(runs[1].role, SegmentRole::kTurn);
  EXPECT_EQ(runs[1].first, 2u);
  EXPECT_EQ(runs[1].last, 4u);
  EXPECT_EQ(runs[2].role, SegmentRole::kLane);
  EXPECT_EQ(runs[2].pass, 1);
  EXPECT_EQ(runs[2].first, 4u);
  EXPECT_EQ(runs[2].last, 6u);
  EXPECT_TRUE(RunsOf(kSegments, SamplesAt({0.0})).empty());
}

}  // namespace
}  // namespace trowel::planner
