// Cancelling a plan, by units of work rather than by the clock (planner/plan.h, PlanProgress):
// the planner's polls are the same on every run of the same inputs, each unit of work inside a
// stage (a sweep direction, a pass's lanes, a lane driven, a route query...) is polled, and the
// poll that returns false is the last thing the planner does before PlanCancelled. Nothing here
// times anything: the wall-clock latency of a cancelled call is a figure of
// tests/benchmarks/server_benchmark.cc.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "planner/plan.h"
#include "tests/coverage/test_sites.h"

namespace trowel::planner {
namespace {

using coverage::testing::LoadMap;

// The stage of every call of one uncancelled plan, in order, and the plan.
struct Polls {
  std::vector<std::string> stages;
  Plan plan;
};

Polls Record(const coverage::Site& site, const PlanOptions& options) {
  Polls p;
  p.plan = PlanSite(site, dynamics::Machine{}, options, [&](double, const std::string& stage) {
    p.stages.push_back(stage);
    return true;
  });
  return p;
}

// Calls per stage ("pass 1 of 2" and "pass 2 of 2" counted apart).
std::map<std::string, int> PerStage(const std::vector<std::string>& stages) {
  std::map<std::string, int> n;
  for (const std::string& s : stages) ++n[s];
  return n;
}

TEST(Cancellation, ThePollsOfAPlanDependOnItsInputsAlone) {
  const coverage::Site site = LoadMap("rectangle");
  const Polls a = Record(site, PlanOptions{});
  const Polls b = Record(site, PlanOptions{});
  EXPECT_EQ(a.stages, b.stages);
  std::printf("rectangle, 2 passes: %zu polls;", a.stages.size());
  for (const auto& [stage, n] : PerStage(a.stages)) std::printf(" %s %d,", stage.c_str(), n);
  std::printf(" %d lanes\n", a.plan.metrics.lane_count);
}

// The units PlanProgress promises a poll for, counted from what the plan says it did: at least
// one poll per sweep direction tried and per pass laned in the coverage stage, and one per lane
// driven in the pass stages (more: route queries, stops and mop-up targets are polled too).
TEST(Cancellation, EverySweepDirectionEveryPassAndEveryLaneIsPolled) {
  for (const char* map : {"rectangle", "l_shape"}) {
    const Polls p = Record(LoadMap(map), PlanOptions{});
    const std::map<std::string, int> n = PerStage(p.stages);
    ASSERT_TRUE(p.plan.coverage.sweep_search.has_value()) << map;
    const int directions = static_cast<int>(p.plan.coverage.sweep_search->candidates.size());
    const int passes = static_cast<int>(p.plan.coverage.passes.size());
    EXPECT_GE(n.at("coverage"), 1 + directions + passes) << map;
    int pass_polls = 0;
    for (const auto& [stage, count] : n)
      if (stage.rfind("pass ", 0) == 0) pass_polls += count;
    EXPECT_GT(p.plan.metrics.lane_count, 0) << map;
    EXPECT_GE(pass_polls, p.plan.metrics.lane_count) << map;
    EXPECT_EQ(n.count("simulation"), 1u) << map;
    EXPECT_EQ(n.count("verification"), 1u) << map;
    EXPECT_EQ(p.stages.back(), "done") << map;
  }
}

// A cancel seen at poll i (the first, the middle and the last poll of every stage) ends the
// plan there: PlanCancelled, and no call after the one that returned false, so nothing in the
// planner swallows the cancellation and carries on (the headland layout's fallback, coverage's
// checkpoint inside CGAL work, a pass driven twice).
TEST(Cancellation, ACancelAtAnyPollIsTheLastCall) {
  const coverage::Site site = LoadMap("rectangle");
  const Polls full = Record(site, PlanOptions{});
  std::map<std::string, std::vector<size_t>> at;
  for (size_t i = 0; i < full.stages.size(); ++i) at[full.stages[i]].push_back(i);
  std::vector<size_t> cancel_at;
  for (const auto& [stage, indices] : at)
    for (size_t i : {indices.front(), indices[indices.size() / 2], indices.back()})
      if (std::find(cancel_at.begin(), cancel_at.end(), i) == cancel_at.end())
        cancel_at.push_back(i);
  ASSERT_GE(cancel_at.size(), 10u);
  for (size_t cancel : cancel_at) {
    size_t calls = 0;
    std::string stage_at_cancel;
    EXPECT_THROW(PlanSite(site, dynamics::Machine{}, PlanOptions{},
                          [&](double, const std::string& stage) {
                            ++calls;
                            if (calls - 1 == cancel) stage_at_cancel = stage;
                            return calls - 1 < cancel;
                          }),
                 PlanCancelled)
        << "poll " << cancel;
    EXPECT_EQ(calls, cancel + 1) << "poll " << cancel << " (" << full.stages[cancel] << ")";
    EXPECT_EQ(stage_at_cancel, full.stages[cancel]) << "poll " << cancel;
  }
}

// Without rotation in place the planner takes other paths (three-point turns, shuttles); a
// cancel in each of its pass stages still ends it at that poll.
TEST(Cancellation, ACancelWithoutRotationInPlaceIsTheLastCall) {
  const coverage::Site site = LoadMap("rectangle");
  PlanOptions options;
  options.rotation_in_place = false;
  const Polls full = Record(site, options);
  for (size_t cancel = 0; cancel < full.stages.size(); cancel += full.stages.size() / 7 + 1) {
    size_t calls = 0;
    EXPECT_THROW(PlanSite(site, dynamics::Machine{}, options,
                          [&](double, const std::string&) { return calls++ < cancel; }),
                 PlanCancelled)
        << "poll " << cancel;
    EXPECT_EQ(calls, cancel + 1) << "poll " << cancel << " (" << full.stages[cancel] << ")";
  }
}

}  // namespace
}  // namespace trowel::planner
