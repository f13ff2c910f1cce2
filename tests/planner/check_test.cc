// The check must catch what a plan gets wrong: it is only worth something if it can fail.
#include "planner/check.h"

#include <gtest/gtest.h>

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

TEST_F(CheckTest, AGoodPlanPasses) {
  const CheckReport r = CheckPlan(*site_, RecordOf(*plan_));
  EXPECT_TRUE(r.ok()) << r.first_violation;
  EXPECT_EQ(r.max_replay_error_m, 0.0);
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
  record.sample_pass = SamplePasses(record.segments, record.trajectory);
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

}  // namespace
}  // namespace trowel::planner
