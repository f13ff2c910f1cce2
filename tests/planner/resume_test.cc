// The rest of an interrupted plan (PlanRest, planner/resume.h) on every bundled map and two
// corpus sites, in both modes: logs made from the plan itself (tracking noise and glitches),
// interrupted at 20 %, 50 % and 90 % of its time, and once pushed 0.5 m aside and turned 20° at
// the interruption. Each rest is judged by the check on what was logged and what it drives
// together, and against the time the interrupted plan had left.
#include "planner/resume.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "coverage/geometry.h"
#include "coverage/site.h"
#include "dynamics/machine.h"
#include "planner/check.h"
#include "planner/plan.h"
#include "tests/support/plan_logs.h"
#include "tests/support/run_trowel.h"

namespace trowel::planner {
namespace {

struct SiteCase {
  std::string name;  // the test's name
  std::string path;  // under the source tree
  bool rotation_in_place = true;
};

std::string PrintName(const ::testing::TestParamInfo<SiteCase>& info) { return info.param.name; }

class Rest : public ::testing::TestWithParam<SiteCase> {};

TEST_P(Rest, FinishesEveryPassFromWhereTheMachineStands) {
  const SiteCase& c = GetParam();
  std::string error;
  const std::optional<coverage::Site> site =
      coverage::ReadSiteFile(trowel::testing::SourcePath(c.path), &error);
  ASSERT_TRUE(site) << error;
  const dynamics::Machine machine = dynamics::Machine{};
  PlanOptions options;
  options.rotation_in_place = c.rotation_in_place;
  const Plan plan = PlanSite(*site, machine, options);
  ASSERT_EQ(plan.status, PlanStatus::kComplete) << plan.status_message;
  const double end_s = plan.metrics.duration_s;
  const InterruptedPlan interrupted = testing::InterruptedOf(plan, options.passes);

  struct Interruption {
    double fraction;
    bool push;
  };
  for (const Interruption& at : {Interruption{0.2, false}, Interruption{0.5, false},
                                 Interruption{0.9, false}, Interruption{0.5, true}}) {
    SCOPED_TRACE("interrupted at " + std::to_string(at.fraction) + (at.push ? ", pushed" : ""));
    // Pushed to whichever side leaves the machine where it fits.
    std::optional<Resumption> resume;
    std::string log_text;
    for (const double side : at.push ? std::vector<double>{1.0, -1.0} : std::vector<double>{0.0}) {
      testing::RunLogOptions lo;
      lo.stop_at_s = at.fraction * end_s;
      lo.push_left_m = 0.5 * side;
      lo.push_turn_rad = at.push ? 20.0 * dynamics::kPi / 180.0 : 0.0;
      log_text = testing::MakeRunLog(testing::ForLog(plan), lo);
      const std::optional<ResumeLog> log = ParseResumeLog(log_text, "run.csv", &error);
      ASSERT_TRUE(log) << error;
      LogReading reading;
      resume = ResumptionFromLog(*log, interrupted, *site, machine, {}, &reading);
      EXPECT_GT(reading.glitches, 0);  // the maker's glitches are found
      if (coverage::Contains(plan.coverage.region.admissible_centres,
                             {resume->start.x_m, resume->start.y_m}))
        break;
    }
    const Plan rest = PlanRest(*site, machine, options, *resume);
    // What each pass covers with what was logged: 99.5 % (the check's default).
    const CheckReport report = CheckPlan(*site, RecordOf(rest));
    EXPECT_TRUE(report.ok()) << report.first_violation;
    EXPECT_EQ(rest.status, PlanStatus::kComplete) << rest.status_message;
    ASSERT_EQ(report.passes.size(), static_cast<size_t>(options.passes));
    for (size_t k = 0; k < report.passes.size(); ++k)
      EXPECT_GE(report.passes[k].coverage_ratio, 0.995) << "pass " << k + 1;
    EXPECT_TRUE(report.contact_ok) << report.first_violation;
    // It starts where the log's last row puts the machine.
    ASSERT_FALSE(rest.trajectory.empty());
    const dynamics::State& first = rest.trajectory.front().state;
    EXPECT_LE(std::hypot(first.x_m - resume->start.x_m, first.y_m - resume->start.y_m), 0.01);
    const size_t last_line = log_text.rfind('\n', log_text.size() - 2) + 1;
    double t = 0, x = 0, y = 0;
    ASSERT_EQ(std::sscanf(log_text.c_str() + last_line, "%lf,%lf,%lf", &t, &x, &y), 3);
    EXPECT_LE(std::hypot(first.x_m - x, first.y_m - y), 0.01);
    // Within 1.15 times what the plan had left, a minute more after a push.
    const double left_s = end_s - resume->resumed_at_s;
    const double bound_s = 1.15 * left_s + (at.push ? 60.0 : 0.0);
    EXPECT_LE(rest.metrics.duration_s, bound_s) << "left " << left_s << " s";
    std::printf("[ resume ] %s %.0f%%%s: left %.1f s, rest %.1f s (%.3f), passes", c.name.c_str(),
                100 * at.fraction, at.push ? " pushed" : "", left_s, rest.metrics.duration_s,
                rest.metrics.duration_s / left_s);
    for (const auto& p : report.passes) std::printf(" %.2f %%", 100.0 * p.coverage_ratio);
    std::printf("\n");
  }
}

INSTANTIATE_TEST_SUITE_P(
    Sites, Rest,
    ::testing::Values(
        SiteCase{"rectangle_turning", "maps/rectangle.geojson", true},
        SiteCase{"rectangle_no_rotation", "maps/rectangle.geojson", false},
        SiteCase{"l_shape_turning", "maps/l_shape.geojson", true},
        SiteCase{"l_shape_no_rotation", "maps/l_shape.geojson", false},
        SiteCase{"curved_edge_turning", "maps/curved_edge.geojson", true},
        SiteCase{"curved_edge_no_rotation", "maps/curved_edge.geojson", false},
        SiteCase{"narrow_strip_turning", "maps/narrow_strip.geojson", true},
        SiteCase{"narrow_strip_no_rotation", "maps/narrow_strip.geojson", false},
        SiteCase{"deck_with_holes_turning", "maps/deck_with_holes.geojson", true},
        SiteCase{"deck_with_holes_no_rotation", "maps/deck_with_holes.geojson", false},
        SiteCase{"warehouse_bay_turning", "maps/warehouse_bay.geojson", true},
        SiteCase{"warehouse_bay_no_rotation", "maps/warehouse_bay.geojson", false},
        SiteCase{"osm_kaiser_garage_turning", "tests/data/real/osm_kaiser_garage_oakland.geojson",
                 true},
        SiteCase{"osm_kaiser_garage_no_rotation",
                 "tests/data/real/osm_kaiser_garage_oakland.geojson", false},
        SiteCase{"eth_non_convex_turning", "tests/data/real/eth_non_convex.geojson", true},
        SiteCase{"eth_non_convex_no_rotation", "tests/data/real/eth_non_convex.geojson", false}),
    PrintName);

// Logs of the rectangle's plan (planned once for the suite, with the reference machine).
class RestLog : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string error;
    const std::optional<coverage::Site> site =
        coverage::ReadSiteFile(trowel::testing::SourcePath("maps/rectangle.geojson"), &error);
    if (!site) throw std::runtime_error(error);
    site_ = new coverage::Site(*site);
    plan_ = new Plan(PlanSite(*site_, dynamics::Machine{}, PlanOptions{}));
  }
  static void TearDownTestSuite() {
    delete plan_;
    delete site_;
  }
  static const coverage::Site* site_;
  static const Plan* plan_;
};
const coverage::Site* RestLog::site_ = nullptr;
const Plan* RestLog::plan_ = nullptr;

// Bad logs: refused naming the line, before anything is planned.
TEST_F(RestLog, BadRowsAreRefusedNamingTheLine) {
  std::string error;
  const coverage::Site* site = site_;
  const Plan& plan = *plan_;
  const dynamics::Machine machine = dynamics::Machine{};
  const InterruptedPlan interrupted{2, plan.segments, plan.metrics.duration_s, {}, {}, {}};
  testing::RunLogOptions lo;
  lo.stop_at_s = 0.3 * plan.metrics.duration_s;
  lo.with_pass_column = true;
  const std::string good = testing::MakeRunLog(testing::ForLog(plan), lo);
  auto refused = [&](const std::string& text) -> std::string {
    const std::optional<ResumeLog> log = ParseResumeLog(text, "run.csv", &error);
    if (!log) return error;
    try {
      ResumptionFromLog(*log, interrupted, *site, machine, {}, nullptr);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(refused(good), "");
  // Line 5 (the fourth row) edited in each way.
  auto with_row = [&](const std::string& row) {
    std::string text = good;
    size_t at = 0;
    for (int i = 0; i < 4; ++i) at = text.find('\n', at) + 1;
    const size_t end = text.find('\n', at);
    return text.replace(at, end - at, row);
  };
  EXPECT_EQ(refused(with_row("0.3,1,1,0,0,0,abc,-10,0")),
            "run.csv line 5, column omega1_radps: 'abc' is not a number");
  EXPECT_EQ(refused(with_row("0.3,1,1,0,0,0,10,-10,1.5")),
            "run.csv line 5, column pass: '1.5' is not a whole number");
  EXPECT_EQ(refused(with_row("0.3,1,1,0,0,0,10,-10,1e30")),
            "run.csv line 5, column pass: '1e30' is no pass of any plan (passes are 0-based)");
  EXPECT_NE(refused(with_row("0.3,1,1,0,0,0,10,-10,7"))
                .find("run.csv line 5: pass 7 is not one "
                      "of the plan's passes"),
            std::string::npos);
  EXPECT_NE(refused(good + "1e9,1,1,0,0,0,10,-10,0\n").find("is beyond the plan's end"),
            std::string::npos);
  // Twenty rows off the slab are no glitch.
  std::string off = good;
  double t = lo.stop_at_s;
  for (int i = 0; i < 20; ++i) {
    char row[120];
    std::snprintf(row, sizeof row, "%.6f,-50,-50,0,0,0,10,-10,0\n", t += 0.1);
    off += row;
  }
  EXPECT_NE(refused(off).find("is off the slab"), std::string::npos) << refused(off);
}

// The check reads a rest's logged poses with rules of its own: nothing is swept across a step
// the machine could not have driven in the time, or across more than 1 s, whatever the record
// marks; a logged pose off the slab fails it.
TEST_F(RestLog, TheCheckSweepsNoJumpAndNoPoseOffTheSlab) {
  std::string error;
  const coverage::Site* site = site_;
  const Plan& plan = *plan_;
  const dynamics::Machine machine = dynamics::Machine{};
  const InterruptedPlan interrupted{2, plan.segments, plan.metrics.duration_s, {}, {}, {}};
  testing::RunLogOptions lo;
  lo.stop_at_s = 0.3 * plan.metrics.duration_s;
  const std::optional<ResumeLog> log =
      ParseResumeLog(testing::MakeRunLog(testing::ForLog(plan), lo), "run.csv", &error);
  ASSERT_TRUE(log) << error;
  const Resumption resume = ResumptionFromLog(*log, interrupted, *site, machine, {}, nullptr);
  const PlanRecord rest = RecordOf(PlanRest(*site, machine, PlanOptions{}, resume));
  ASSERT_TRUE(CheckPlan(*site, rest).ok());

  // Two poses of pass 2 (not begun) 20 m apart, a row apart: two footprints at most, not a
  // 20 m swath.
  PlanRecord jumped = rest;
  std::vector<LoggedPose>& logged = jumped.before->logged;
  const size_t i = logged.size() / 3;
  logged[i] = {logged[i].t_s, 5.0, 10.0, 0.0, 1, false};
  logged[i + 1] = {logged[i + 1].t_s, 25.0, 10.0, 0.0, 1, false};
  ASSERT_LT(logged[i + 1].t_s - logged[i].t_s, 0.5);
  const CheckReport jump = CheckPlan(*site, jumped);
  ASSERT_EQ(jump.passes_before.size(), 2u);
  EXPECT_LT(jump.passes_before[1].covered_area_m2, 2.0 * 2.6);
  // A pose off the slab.
  PlanRecord off = rest;
  off.before->logged[off.before->logged.size() / 2].x_m = -40.0;
  const CheckReport r = CheckPlan(*site, off);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.first_violation.find("resumed.logged["), std::string::npos) << r.first_violation;
}

}  // namespace
}  // namespace trowel::planner
