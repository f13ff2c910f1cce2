// The check must catch what a plan gets wrong: it is only worth something if it can fail.
#include "planner/check.h"

#include <gtest/gtest.h>

#include <cmath>

#include "planner/plan.h"
#include "tests/coverage/test_sites.h"

namespace trowel::planner {
namespace {

class CheckTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    site_ = new coverage::Site(coverage::testing::LoadMap("rectangle"));
    PlanOptions options;
    options.passes = 1;
    plan_ = new Plan(PlanSite(*site_, dynamics::Machine{}, options));
  }
  static void TearDownTestSuite() {
    delete plan_;
    delete site_;
  }
  static coverage::Site* site_;
  static Plan* plan_;
};
coverage::Site* CheckTest::site_ = nullptr;
Plan* CheckTest::plan_ = nullptr;

// The index of a sample in the middle of the longest segment (a lane's cruise), between its
// boundaries.
size_t MidSegmentSample(const PlanRecord& record) {
  size_t longest = 0;
  for (size_t i = 0; i < record.segments.size(); ++i)
    if (record.segments[i].duration_s > record.segments[longest].duration_s) longest = i;
  const double mid = record.segments[longest].start_s + 0.5 * record.segments[longest].duration_s;
  size_t k = 0;
  while (record.trajectory[k].t_s < mid) ++k;
  return k;
}

TEST_F(CheckTest, AGoodPlanPasses) {
  const PlanRecord record = RecordOf(*plan_);
  // The planner's plans start at rest at the first segment's start, as the replay needs.
  EXPECT_EQ(record.trajectory.front().t_s, record.segments.front().start_s);
  EXPECT_EQ(record.trajectory.front().state.u_mps, 0.0);
  EXPECT_EQ(record.trajectory.front().state.w_mps, 0.0);
  EXPECT_EQ(record.trajectory.front().state.omega_radps, 0.0);
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_TRUE(r.ok()) << r.first_violation;
  EXPECT_TRUE(r.problems.empty());
  // Every sample compared with the chained replay, and none differs at all: the replay steps as
  // the simulator that made them.
  EXPECT_EQ(r.samples_compared, static_cast<int>(record.trajectory.size()));
  EXPECT_EQ(r.max_replay_error_m, 0.0);
  EXPECT_EQ(r.max_replay_heading_error_rad, 0.0);
  EXPECT_DOUBLE_EQ(r.commands_end_s, record.trajectory.back().t_s);
  // The slab less the 1 cm margin, less corners no disc reaches: about 600 − 1.0 − 4 (4 − π)ρ²/4.
  EXPECT_NEAR(r.reachable_area_m2, 600.0 - 0.9996 - (4.0 - M_PI) * 0.81, 0.05);
  ASSERT_EQ(r.passes.size(), 1u);
  EXPECT_NEAR(r.passes[0].covered_area_m2 + r.passes[0].uncovered_area_m2, r.reachable_area_m2,
              1e-6);
  EXPECT_GE(r.min_clearance_m, 0.0);
}

// The same plan on a slab 2 cm wider than it was made for: its discs never come nearer the new
// edge than 3.3 cm, so the reachable region grows by a strip 2 cm wide along the 20 m edge
// (less the margin at its ends), and all of it is left uncovered.
TEST_F(CheckTest, ASlabWiderThanThePlanLeavesAStripThatTheMeasureSees) {
  coverage::Site wider = *site_;
  for (auto& p : wider.pour.outer.points)
    if (p.x_m == 30.0) p.x_m = 30.02;
  const CheckReport a = CheckPlan(*site_, RecordOf(*plan_));
  const CheckReport b = CheckPlan(wider, RecordOf(*plan_));
  const double strip = 0.02 * (20.0 - 2 * 0.01);
  EXPECT_NEAR(b.reachable_area_m2 - a.reachable_area_m2, strip, 0.01 * strip);
  ASSERT_EQ(b.passes.size(), 1u);
  EXPECT_NEAR(b.passes[0].uncovered_area_m2 - a.passes[0].uncovered_area_m2, strip, 0.03 * strip);
  EXPECT_NEAR(b.passes[0].covered_area_m2, a.passes[0].covered_area_m2, 0.03 * strip);
}

TEST(Check, APlanWithoutTurnsInPlacePasses) {
  const coverage::Site site = coverage::testing::LoadMap("rectangle");
  PlanOptions options;
  options.passes = 1;
  options.rotation_in_place = false;
  const PlanRecord record = RecordOf(PlanSite(site, dynamics::Machine{}, options));
  const CheckReport r = CheckPlan(site, record);
  EXPECT_TRUE(r.ok()) << r.first_violation;
  EXPECT_EQ(r.turns_in_place, 0);
  EXPECT_EQ(r.max_replay_error_m, 0.0);
}

// A sample between two segment boundaries, moved by 5 cm: the old check compared only at the
// boundaries and passed it.
TEST_F(CheckTest, AMovedSampleInTheMiddleOfASegmentFails) {
  PlanRecord record = RecordOf(*plan_);
  const size_t k = MidSegmentSample(record);
  record.trajectory[k].state.y_m += 0.05;
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.samples_differing, 1);
  EXPECT_NEAR(r.max_replay_error_m, 0.05, 1e-9);
  EXPECT_NE(r.first_violation.find("trajectory[" + std::to_string(k) + "]"), std::string::npos)
      << r.first_violation;
  EXPECT_NE(r.first_violation.find("differs from the replay by 0.05 m"), std::string::npos)
      << r.first_violation;
}

// Commands that never move the machine, the original samples kept: the replay stays at the
// start, and coverage, taken from the replay rather than the samples, is nearly nothing.
TEST_F(CheckTest, IdleCommandsWithTheOriginalSamplesFail) {
  PlanRecord record = RecordOf(*plan_);
  for (PlanSegment& s : record.segments) s.command.theta1_rad = s.command.theta2_rad = 0.0;
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_FALSE(r.coverage_ok);
  ASSERT_EQ(r.pass_coverage_ratio.size(), 1u);
  EXPECT_LT(r.pass_coverage_ratio[0], 0.01);
  EXPECT_GT(r.samples_differing, static_cast<int>(record.trajectory.size()) / 2);
  EXPECT_NE(r.first_violation.find("differs from the replay"), std::string::npos)
      << r.first_violation;
  ASSERT_EQ(r.problems.size(), 2u);
  EXPECT_NE(r.problems[1].find("pass 1 covers"), std::string::npos) << r.problems[1];
}

// The figures a plan states, as a plan file holds them (its metrics).
PlanClaims ClaimsOf(const PlanMetrics& m) {
  PlanClaims c;
  c.duration_s = m.duration_s;
  c.path_length_m = m.path_length_m;
  c.reachable_area_m2 = m.reachable_area_m2;
  c.covered_area_m2 = m.covered_area_m2;
  c.coverage_ratio = m.coverage_ratio;
  c.lift_count = m.lift_count;
  c.passes.emplace();
  for (const PassMetrics& p : m.passes)
    c.passes->push_back({p.pass, p.covered_area_m2, p.coverage_ratio, {}, {}});
  return c;
}

// A segment of a pass the plan does not have is swept for no pass; a command that turns labelled
// a line claims a straight run it is not. Both fail the labels, and nothing else.
TEST_F(CheckTest, ASegmentOfAnUnknownPassOrAMislabelledCommandFailsTheLabels) {
  const PlanRecord good = RecordOf(*plan_);
  EXPECT_TRUE(CheckPlan(*site_, good).labels_ok);
  PlanRecord record = good;
  record.segments[3].pass = 7;
  CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.labels_ok);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.mislabelled_segments, 1);
  EXPECT_EQ(r.first_violation, "segments[3] is of pass 7, but the plan has passes 0 to 0");

  record = good;
  size_t turning = record.segments.size();
  for (size_t i = 0; i < record.segments.size() && turning == record.segments.size(); ++i)
    if (record.segments[i].primitive != dynamics::Primitive::kLine) turning = i;
  ASSERT_LT(turning, record.segments.size());
  record.segments[turning].primitive = dynamics::Primitive::kLine;
  r = CheckPlan(*site_, record);
  EXPECT_TRUE(r.replay_ok && r.contact_ok && r.coverage_ok);
  EXPECT_FALSE(r.labels_ok);
  EXPECT_EQ(r.first_violation.rfind("segments[" + std::to_string(turning) +
                                        "] is labelled a line, but its command turns at",
                                    0),
            0u)
      << r.first_violation;
}

// The figures a plan file states are the check's own, to rounding; any other figure fails,
// named.
TEST_F(CheckTest, StatedFiguresOtherThanTheChecksFail) {
  const PlanClaims stated = ClaimsOf(plan_->metrics);
  PlanRecord record = RecordOf(*plan_);
  record.claims = stated;
  CheckReport r = CheckPlan(*site_, record);
  EXPECT_TRUE(r.figures_claimed);
  EXPECT_TRUE(r.figures_ok) << r.first_violation;
  EXPECT_TRUE(r.ok()) << r.first_violation;

  PlanRecord lie = record;
  PlanClaims claims = stated;
  claims.duration_s = 100.0;
  lie.claims = claims;
  r = CheckPlan(*site_, lie);
  EXPECT_FALSE(r.figures_ok);
  EXPECT_EQ(r.figures_differing, 1);
  EXPECT_EQ(r.first_violation.rfind("metrics.duration_s is 100, but the check measures ", 0), 0u)
      << r.first_violation;

  claims = stated;
  std::vector<PlanClaims::Pass> passes;
  for (const PassMetrics& p : plan_->metrics.passes)
    passes.push_back({p.pass, p.covered_area_m2, p.coverage_ratio, {}, {}});
  passes.front().coverage_ratio = 1.0;
  claims.passes = std::move(passes);
  claims.covered_area_m2 = *claims.covered_area_m2 + 0.01;
  lie.claims = claims;
  r = CheckPlan(*site_, lie);
  EXPECT_FALSE(r.figures_ok);
  EXPECT_EQ(r.figures_differing, 2);
  EXPECT_EQ(r.first_violation.rfind("metrics.covered_area_m2 is ", 0), 0u) << r.first_violation;
}

// The same commands on another machine (softer mortar, lighter machine) drive elsewhere.
TEST_F(CheckTest, AnotherMachineFailsAtTheFirstDifferingSample) {
  PlanRecord record = RecordOf(*plan_);
  record.machine.mortar.friction = 0.25;
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_GT(r.max_replay_error_m, 0.01);
  EXPECT_EQ(r.first_violation.rfind("trajectory[", 0), 0u) << r.first_violation;
}

TEST_F(CheckTest, SamplesBeyondTheLastCommandAreRefused) {
  PlanRecord record = RecordOf(*plan_);
  dynamics::Sample extra = record.trajectory.back();
  extra.t_s += 0.05;
  record.trajectory.push_back(extra);
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_NE(
      r.first_violation.find("trajectory[" + std::to_string(record.trajectory.size() - 1) + "]"),
      std::string::npos)
      << r.first_violation;
  EXPECT_NE(r.first_violation.find("beyond the end of the last command"), std::string::npos)
      << r.first_violation;
}

TEST_F(CheckTest, SamplesOutOfTimeOrderAndAStartOffTheFirstSegmentAreRefused) {
  PlanRecord record = RecordOf(*plan_);
  std::swap(record.trajectory[10], record.trajectory[11]);
  CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_NE(r.first_violation.find("trajectory[11]"), std::string::npos) << r.first_violation;
  EXPECT_NE(r.first_violation.find("is not after the sample before it"), std::string::npos)
      << r.first_violation;

  record = RecordOf(*plan_);
  record.trajectory.front().state.u_mps = 0.3;
  r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_NE(r.first_violation.find("does not start at rest"), std::string::npos)
      << r.first_violation;
}

// Segments must follow one another: a segment made longer leaves a gap before the next.
TEST_F(CheckTest, SegmentsThatDoNotFollowOnAreRefused) {
  PlanRecord record = RecordOf(*plan_);
  record.segments[5].duration_s *= 1.5;
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_NE(r.first_violation.find("segments[6] starts at"), std::string::npos)
      << r.first_violation;
}

// A sample between two simulator steps is compared with a part step from the step before it:
// the simulator's own state at that time, not an interpolation.
TEST_F(CheckTest, ASampleBetweenStepsIsComparedWithAPartStep) {
  PlanRecord record = RecordOf(*plan_);
  const size_t k = MidSegmentSample(record);
  const dynamics::Sample& before = record.trajectory[k];
  const PlanSegment* segment = nullptr;
  for (const PlanSegment& s : record.segments)
    if (s.start_s <= before.t_s && before.t_s < s.start_s + s.duration_s) segment = &s;
  ASSERT_NE(segment, nullptr);
  dynamics::Sample between = before;
  between.t_s = before.t_s + 0.0037;  // 0.37 of a step on
  between.state =
      dynamics::Propagate(record.machine, before.state, segment->command, 0.0037, record.step_s);
  record.trajectory.insert(record.trajectory.begin() + static_cast<long>(k) + 1, between);
  CheckReport r = CheckPlan(*site_, record);
  EXPECT_TRUE(r.replay_ok) << r.first_violation;
  // To rounding: the part step is taken as the sample's time less the step's, not 0.0037 s.
  EXPECT_LT(r.max_replay_error_m, 1e-12);
  EXPECT_EQ(r.samples_compared, static_cast<int>(record.trajectory.size()));
  // And it is compared: 3 mm off fails a 2 mm tolerance.
  record.trajectory[k + 1].state.x_m += 0.003;
  CheckOptions strict;
  strict.replay_tolerance_m = 0.002;
  r = CheckPlan(*site_, record, strict);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_NE(r.first_violation.find("trajectory[" + std::to_string(k + 1) + "]"), std::string::npos)
      << r.first_violation;
}

// A plan that turns in place, judged as one made without turns in place, fails on turning.
TEST_F(CheckTest, TurnsInPlaceFailAPlanMadeWithoutThem) {
  PlanRecord record = RecordOf(*plan_);
  const CheckReport allowed = CheckPlan(*site_, record);
  EXPECT_TRUE(allowed.turning_ok);
  EXPECT_GT(allowed.turns_in_place, 0);
  EXPECT_EQ(allowed.min_turn_radius_m, 0.0);
  record.rotation_in_place = false;
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.turning_ok);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.turns_in_place, allowed.turns_in_place);
  EXPECT_NE(r.first_violation.find("below L = 0.45 m"), std::string::npos) << r.first_violation;
}

TEST_F(CheckTest, ATamperedCommandFailsReplay) {
  PlanRecord record = RecordOf(*plan_);
  // The longest segment (a lane's cruise), with the left disc tilted 10 % less: it drifts.
  size_t longest = 0;
  for (size_t i = 0; i < record.segments.size(); ++i)
    if (record.segments[i].duration_s > record.segments[longest].duration_s) longest = i;
  record.segments[longest].command.theta1_rad *= 0.9;
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_GT(r.max_replay_error_m, 0.01);
  EXPECT_FALSE(r.ok());
}

TEST_F(CheckTest, AnImpossibleTiltFailsReplay) {
  PlanRecord record = RecordOf(*plan_);
  record.segments[3].command.theta2_rad = 0.2;
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_NE(r.first_violation.find("exceeds the push-rod tilt limit"), std::string::npos)
      << r.first_violation;
  // Found by the sanitizer build: the contact replay of such a tilt diverges to NaN, which the
  // boundary grid turned into a cell index (undefined behaviour). A position that is not finite
  // is now contact.
  EXPECT_FALSE(r.contact_ok);
}

TEST_F(CheckTest, SparseSamplesFail) {
  PlanRecord record = RecordOf(*plan_);
  std::vector<dynamics::Sample> thinned;
  for (size_t i = 0; i < record.trajectory.size(); i += 3) thinned.push_back(record.trajectory[i]);
  record.trajectory = thinned;
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.sampling_ok);
  EXPECT_GT(r.max_sample_spacing_s, 0.1);
}

TEST_F(CheckTest, AColumnUnderTheLanesIsContact) {
  coverage::Site with_column = *site_;
  coverage::Obstacle column;
  column.name = "C9";
  column.feature_index = 7;
  column.centre = {15.0, 10.0};
  column.radius_m = 0.3;
  with_column.obstacles.push_back(column);
  const CheckReport r = CheckPlan(with_column, RecordOf(*plan_));
  EXPECT_FALSE(r.contact_ok);
  EXPECT_GT(r.contact_violations, 0);
  EXPECT_NE(r.first_violation.find("obstacle 7 (\"C9\")"), std::string::npos) << r.first_violation;
}

TEST_F(CheckTest, ASmallerSlabIsContactAndAMissingPassIsCoverage) {
  coverage::Site smaller = *site_;
  for (auto& p : smaller.pour.outer.points) p.x_m = std::min(p.x_m, 29.0);
  const CheckReport r = CheckPlan(smaller, RecordOf(*plan_));
  EXPECT_FALSE(r.contact_ok);
  EXPECT_NE(r.first_violation.find("the slab edge"), std::string::npos) << r.first_violation;
  PlanRecord two = RecordOf(*plan_);
  two.passes = 2;  // claims a second pass it never drives
  const CheckReport c = CheckPlan(*site_, two);
  EXPECT_FALSE(c.coverage_ok);
  ASSERT_EQ(c.pass_coverage_ratio.size(), 2u);
  EXPECT_EQ(c.pass_coverage_ratio[1], 0.0);
}

// Two rooms joined by a doorway narrower than the machine: the plan lifts the machine from one
// to the other (a segment of role lift). The check replays the lift as a jump to its set-down
// pose, and must still catch what is wrong with one.
class LiftCheckTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    site_ = new coverage::Site(coverage::testing::TwoRoomsAndANarrowDoorway());
    PlanOptions options;
    options.passes = 1;
    plan_ = new Plan(PlanSite(*site_, dynamics::Machine{}, options));
  }
  static void TearDownTestSuite() {
    delete plan_;
    delete site_;
  }
  // The lift's segment index and the index of the sample at its end.
  static std::pair<size_t, size_t> Lift(const PlanRecord& record) {
    size_t i = 0;
    while (i < record.segments.size() && record.segments[i].role != SegmentRole::kLift) ++i;
    EXPECT_LT(i, record.segments.size());
    const double end_s = record.segments[i].start_s + record.segments[i].duration_s;
    size_t k = 0;
    while (k < record.trajectory.size() && record.trajectory[k].t_s < end_s - 1e-9) ++k;
    return {i, k};
  }
  static coverage::Site* site_;
  static Plan* plan_;
};
coverage::Site* LiftCheckTest::site_ = nullptr;
Plan* LiftCheckTest::plan_ = nullptr;

TEST_F(LiftCheckTest, APlanWithALiftPassesAndCoversBothRooms) {
  const PlanRecord record = RecordOf(*plan_);
  const auto [i, k] = Lift(record);
  EXPECT_EQ(record.trajectory[k].state.x_m, record.segments[i].set_down.x_m);
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_TRUE(r.ok()) << r.first_violation;
  EXPECT_EQ(r.lifts, 1);
  EXPECT_EQ(r.max_replay_error_m, 0.0);
  ASSERT_EQ(r.pass_coverage_ratio.size(), 1u);
  EXPECT_GE(r.pass_coverage_ratio[0], 0.995);
}

// The set-down pose moved, the samples kept: the samples after the lift differ from the replay.
TEST_F(LiftCheckTest, AMovedSetDownFailsAtTheSampleAfterTheLift) {
  PlanRecord record = RecordOf(*plan_);
  const auto [i, k] = Lift(record);
  record.segments[i].set_down.y_m += 1.0;
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_NE(r.first_violation.find("trajectory[" + std::to_string(k) + "]"), std::string::npos)
      << r.first_violation;
}

// Set down off the slab (the samples moved with it): the discs touch the slab's edge there.
TEST_F(LiftCheckTest, ASetDownOffTheSlabIsContact) {
  PlanRecord record = RecordOf(*plan_);
  const auto [i, k] = Lift(record);
  record.segments[i].set_down.x_m = 25.0;
  record.trajectory[k].state.x_m = 25.0;
  record.trajectory.resize(k + 1);
  record.segments.resize(i + 1);
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.contact_ok);
  EXPECT_GT(r.contact_violations, 0);
}

// A sample while the machine is in the air is refused: nothing is simulated there.
TEST_F(LiftCheckTest, ASampleDuringALiftIsRefused) {
  PlanRecord record = RecordOf(*plan_);
  const auto [i, k] = Lift(record);
  dynamics::Sample mid = record.trajectory[k];
  mid.t_s = record.segments[i].start_s + 0.5 * record.segments[i].duration_s;
  record.trajectory.insert(record.trajectory.begin() + static_cast<long>(k), mid);
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  EXPECT_NE(r.first_violation.find("during the lift of segments[" + std::to_string(i) + "]"),
            std::string::npos)
      << r.first_violation;
}

// A lift while the machine still moves is refused.
TEST_F(LiftCheckTest, ALiftWhileMovingIsRefused) {
  PlanRecord record = RecordOf(*plan_);
  const auto [i, k] = Lift(record);
  (void)k;
  // The segment before the lift cut short: the machine is still under way when it is lifted.
  ASSERT_GT(i, 0u);
  size_t moving = i - 1;
  while (moving > 0 && record.segments[moving].role == SegmentRole::kTransit &&
         record.segments[moving].command.theta1_rad == 0.0 &&
         record.segments[moving].command.theta2_rad == 0.0)
    --moving;  // past the idle holds that let it settle
  record.segments.erase(record.segments.begin() + static_cast<long>(moving) + 1,
                        record.segments.begin() + static_cast<long>(i));
  record.segments[moving].duration_s *= 0.5;
  double t = record.segments[moving].start_s + record.segments[moving].duration_s;
  for (size_t j = moving + 1; j < record.segments.size(); ++j) {
    record.segments[j].start_s = t;
    t += record.segments[j].duration_s;
  }
  const CheckReport r = CheckPlan(*site_, record);
  EXPECT_FALSE(r.replay_ok);
  bool said = false;
  for (const std::string& p : r.problems) said |= p.find("while it moves") != std::string::npos;
  EXPECT_TRUE(said) << r.first_violation;
}

}  // namespace
}  // namespace trowel::planner
