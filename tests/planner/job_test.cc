// `trowel job` through the real binary on real files, each schedule judged by CheckSchedule on
// what the schedule file holds (each machine's plan read back as `trowel check` reads a plan
// file): the check shares nothing with the scheduler. The cases of the issue: the warehouse bay
// in three zones an hour apart (one machine meets every window), twenty minutes apart with
// 30-minute windows (one machine cannot and says so, two can), one zone with wide windows (two
// and four machines against one); and schedules tampered with, which the check must refuse.
#include "planner/job.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "planner/job_check.h"
#include "server/job_io.h"
#include "server/plan_io.h"
#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel {
namespace {

using nlohmann::json;
using testing::ReadFile;
using testing::RunTrowel;
using testing::SourcePath;
using testing::TempDir;

json Machine(const std::string& name, double x, double y, double heading) {
  return {{"name", name},
          {"profile", nullptr},
          {"entry", {{"x_m", x}, {"y_m", y}, {"heading_rad", heading}}}};
}

json BayJob(double apart_s, double float0, double float1, double trowel0, double trowel1,
            const std::vector<json>& machines) {
  json zones = json::array();
  for (int i = 0; i < 3; ++i)
    zones.push_back({{"name", "Z" + std::to_string(i + 1)},
                     {"polygon", {{24 * i, 0}, {24 * i + 24, 0}, {24 * i + 24, 48}, {24 * i, 48}}},
                     {"placed_at_s", apart_s * i}});
  return {{"name", "bay in three pours"},
          {"site", SourcePath("maps/warehouse_bay.geojson")},
          {"zones", zones},
          {"passes",
           {{{"name", "float"}, {"earliest_s", float0}, {"latest_s", float1}},
            {{"name", "trowel"}, {"earliest_s", trowel0}, {"latest_s", trowel1}}}},
          {"machines", machines},
          {"separation_m", 1.0}};
}

json OneZoneJob(const std::vector<json>& machines) {
  return {
      {"name", "bay in one pour"},
      {"site", SourcePath("maps/warehouse_bay.geojson")},
      {"zones",
       {{{"name", "all"}, {"polygon", {{0, 0}, {72, 0}, {72, 48}, {0, 48}}}, {"placed_at_s", 0}}}},
      {"passes",
       {{{"name", "float"}, {"earliest_s", 0}, {"latest_s", 36000}},
        {{"name", "trowel"}, {"earliest_s", 0}, {"latest_s", 72000}}}},
      {"machines", machines},
      {"separation_m", 1.0}};
}

const json kT1 = Machine("T1", 2, 2, 0);
const json kT2 = Machine("T2", 70, 46, 3.14159);
const json kT3 = Machine("T3", 70, 2, 3.14159);
const json kT4 = Machine("T4", 2, 46, 0);

// A job scheduled by the binary and read back: the job as the CLI reads it, the schedule file,
// and each machine's plan as `trowel check` reads a plan file.
struct Scheduled {
  int exit_code = -1;
  std::string out, err;
  planner::Job job;
  json schedule;
  std::vector<planner::PlanRecord> plans;
};

Scheduled Schedule(const TempDir& dir, const json& job, const std::string& name) {
  Scheduled s;
  const std::string job_path = dir.Write(name + ".json", job.dump(1));
  const auto r = RunTrowel({"job", job_path, "-o", dir.File(name + ".schedule.json"), "--svg",
                            dir.File(name + ".svg"), "--gantt", dir.File(name + ".gantt.svg")});
  s.exit_code = r.exit_code;
  s.out = r.out;
  s.err = r.err;
  if (r.exit_code != 0 && r.exit_code != 4) return s;
  s.job = cli::LoadJob(job_path);
  s.schedule = json::parse(ReadFile(dir.File(name + ".schedule.json")));
  for (const json& m : s.schedule["machines"]) {
    if (!m.contains("plan")) {
      planner::PlanRecord empty;
      empty.machine = s.job.machines.front().machine;
      s.plans.push_back(empty);
      continue;
    }
    s.plans.push_back(
        cli::ParsePlanJson(m["plan"].dump(), name + " " + m["name"].get<std::string>()));
  }
  return s;
}

// The check's verdict, with every (zone, pass) figure printed for the notes.
planner::JobCheckReport Judge(const Scheduled& s, const std::string& label) {
  const planner::JobCheckReport r = planner::CheckSchedule(s.job, s.plans);
  for (const planner::ZonePassCoverage& c : r.coverage)
    std::printf("[ job ] %s: zone %s pass %d covered %.2f %% of %.1f m2 inside its window\n",
                label.c_str(), s.job.zones[static_cast<size_t>(c.zone)].name.c_str(), c.pass,
                100.0 * c.coverage_ratio, c.reachable_area_m2);
  std::printf("[ job ] %s: makespan %.1f s, least separation %s m\n", label.c_str(),
              s.schedule["metrics"]["makespan_s"].get<double>(),
              r.least_separation_m ? std::to_string(*r.least_separation_m).c_str() : "-");
  return r;
}

void ExpectMeetsEveryWindow(const Scheduled& s, const std::string& label) {
  ASSERT_EQ(s.exit_code, 0) << s.out << s.err;
  EXPECT_EQ(s.schedule["status"], "complete");
  EXPECT_TRUE(s.schedule["issues"].empty()) << s.schedule["issues"].dump(1);
  const planner::JobCheckReport r = Judge(s, label);
  EXPECT_TRUE(r.ok()) << (r.problems.empty() ? "" : r.problems.front());
  ASSERT_EQ(r.coverage.size(), s.job.zones.size() * s.job.passes.size());
  for (const planner::ZonePassCoverage& c : r.coverage) EXPECT_GE(c.coverage_ratio, 0.995);
  for (size_t m = 0; m < r.machine_ok.size(); ++m)
    EXPECT_TRUE(r.machine_ok[m]) << r.machine_problems[m];
  EXPECT_TRUE(r.green_ok) << r.first_green_violation;
  EXPECT_TRUE(r.separation_ok) << r.first_separation_violation;
  // Every (zone, pass) part is driven inside its window, by the schedule's own account too.
  for (const json& a : s.schedule["assignments"]) {
    EXPECT_GE(a["start_s"].get<double>(), a["window_start_s"].get<double>() - 1e-6);
    EXPECT_LE(a["end_s"].get<double>(), a["window_end_s"].get<double>() + 1e-6);
  }
}

TEST(JobSchedule, BayInThreePoursAnHourApartOneMachineMeetsEveryWindow) {
  TempDir dir;
  const Scheduled s = Schedule(dir, BayJob(3600, 7200, 12600, 10800, 18000, {kT1}), "hourly");
  ExpectMeetsEveryWindow(s, "bay hourly, one machine");
  EXPECT_TRUE(testing::FileExists(dir.File("hourly.svg")));
  EXPECT_NE(ReadFile(dir.File("hourly.gantt.svg")).find("Z3 trowel"), std::string::npos);
  // Waits are segments of role wait, with no tilt.
  int waits = 0;
  for (const planner::PlanSegment& seg : s.plans.front().segments)
    if (seg.role == planner::SegmentRole::kWait) {
      ++waits;
      EXPECT_EQ(seg.command.theta1_rad, 0.0);
      EXPECT_EQ(seg.command.theta2_rad, 0.0);
    }
  EXPECT_GT(waits, 0);
}

TEST(JobSchedule, TwentyMinutesApartOneMachineCannotAndSaysSoTwoCan) {
  TempDir dir;
  const Scheduled one = Schedule(dir, BayJob(1200, 7200, 9000, 10800, 12600, {kT1}), "one");
  ASSERT_EQ(one.exit_code, 4) << one.out << one.err;
  EXPECT_EQ(one.schedule["status"], "incomplete");
  int late = 0;
  for (const json& i : one.schedule["issues"])
    if (i["shortfall_s"].get<double>() > 0.0) {
      ++late;
      EXPECT_NE(i["message"].get<std::string>().find("after its window closes"), std::string::npos);
    }
  EXPECT_GT(late, 0) << one.schedule["issues"].dump(1);
  EXPECT_EQ(one.schedule["machines_needed"], 2);
  EXPECT_NE(one.out.find("2 machines of this profile would meet every window"), std::string::npos)
      << one.out;
  // The check agrees: some (zone, pass) is not finished inside its window.
  EXPECT_FALSE(planner::CheckSchedule(one.job, one.plans).coverage_ok);

  const Scheduled two = Schedule(dir, BayJob(1200, 7200, 9000, 10800, 12600, {kT1, kT2}), "two");
  ExpectMeetsEveryWindow(two, "bay 20 min apart, two machines");
}

TEST(JobSchedule, OneZoneTwoMachinesTakeAtMostSixTenthsFourAtMostThirtyFiveHundredths) {
  TempDir dir;
  const Scheduled one = Schedule(dir, OneZoneJob({kT1}), "one");
  ExpectMeetsEveryWindow(one, "one zone, one machine");
  const Scheduled two = Schedule(dir, OneZoneJob({kT1, kT2}), "two");
  ExpectMeetsEveryWindow(two, "one zone, two machines");
  const Scheduled four = Schedule(dir, OneZoneJob({kT1, kT2, kT3, kT4}), "four");
  ExpectMeetsEveryWindow(four, "one zone, four machines");
  const double t1 = one.schedule["metrics"]["makespan_s"];
  const double t2 = two.schedule["metrics"]["makespan_s"];
  const double t4 = four.schedule["metrics"]["makespan_s"];
  std::printf(
      "[ job ] one zone: makespan 1 machine %.1f s, 2: %.1f s (%.3f x), 4: %.1f s (%.3f x)\n", t1,
      t2, t2 / t1, t4, t4 / t1);
  EXPECT_LE(t2, 0.6 * t1);
  EXPECT_LE(t4, 0.35 * t1);
}

// A site of a new user's (tests/data/jobs): an L-shaped slab in three zones with slanted seams,
// one through a column and one across a blockout, three machines kept 5 m apart. It once drove
// a machine onto another that stood where it had finished, with that one idle at the zone.
TEST(JobSchedule, AnLShapedSlabInThreeZonesThreeMachinesFiveMetresApart) {
  TempDir dir;
  const json job = json::parse(ReadFile(SourcePath("tests/data/jobs/l_slab_three_zones.job.json")));
  json inline_site = job;
  inline_site["site"] = json::parse(ReadFile(SourcePath("tests/data/jobs/l_slab.geojson")));
  const Scheduled s = Schedule(dir, inline_site, "l_slab");
  ExpectMeetsEveryWindow(s, "L slab, three machines 5 m apart");
}

// A small slab in two zones for the quick cases.
json SmallJob(const std::vector<json>& machines, double apart_s = 600) {
  json site = {
      {"type", "FeatureCollection"},
      {"name", "small"},
      {"features",
       {{{"type", "Feature"},
         {"properties", {{"role", "pour"}}},
         {"geometry",
          {{"type", "Polygon"}, {"coordinates", {{{0, 0}, {16, 0}, {16, 8}, {0, 8}, {0, 0}}}}}}}}}};
  return {{"name", "small"},
          {"site", site},
          {"zones",
           {{{"name", "west"}, {"polygon", {{0, 0}, {8, 0}, {8, 8}, {0, 8}}}, {"placed_at_s", 0}},
            {{"name", "east"},
             {"polygon", {{8, 0}, {16, 0}, {16, 8}, {8, 8}}},
             {"placed_at_s", apart_s}}}},
          {"passes",
           {{{"name", "float"}, {"earliest_s", 600}, {"latest_s", 3600}},
            {{"name", "trowel"}, {"earliest_s", 900}, {"latest_s", 7200}}}},
          {"machines", machines},
          {"separation_m", 1.0}};
}

TEST(JobScheduleQuick, ASmallSlabInTwoZonesPassesTheCheckAndIsDeterministic) {
  TempDir dir;
  const Scheduled a = Schedule(dir, SmallJob({Machine("A", 1.5, 1.5, 0)}), "a");
  ExpectMeetsEveryWindow(a, "small, one machine");
  const Scheduled b = Schedule(dir, SmallJob({Machine("A", 1.5, 1.5, 0)}), "b");
  ASSERT_EQ(b.exit_code, 0);
  json sa = a.schedule, sb = b.schedule;
  sa["metrics"].erase("planning_time_s");
  sb["metrics"].erase("planning_time_s");
  for (json* s : {&sa, &sb})
    for (json& m : (*s)["machines"])
      if (m.contains("plan")) m["plan"]["metrics"].erase("planning_time_s");
  EXPECT_EQ(sa, sb) << "same job, same schedule";
}

TEST(JobScheduleQuick, TheCheckRefusesTamperedSchedules) {
  TempDir dir;
  const Scheduled s =
      Schedule(dir, SmallJob({Machine("A", 1.5, 1.5, 0), Machine("B", 14.5, 6.5, 3.14159)}), "s");
  ExpectMeetsEveryWindow(s, "small, two machines");
  ASSERT_EQ(s.plans.size(), 2u);

  // The same schedule ten minutes early: the discs are on the zones before they carry them, and
  // the passes are driven outside their windows.
  {
    std::vector<planner::PlanRecord> early = s.plans;
    for (planner::PlanRecord& p : early) {
      for (planner::PlanSegment& seg : p.segments) seg.start_s -= 600.0;
      for (dynamics::Sample& q : p.trajectory) q.t_s -= 600.0;
    }
    const planner::JobCheckReport r = planner::CheckSchedule(s.job, early);
    EXPECT_FALSE(r.ok());
    EXPECT_FALSE(r.green_ok);
    EXPECT_FALSE(r.coverage_ok);
  }
  // The CLI's own reading of the schedule file agrees, and refuses it tampered with.
  {
    const auto ok = RunTrowel({"job", dir.File("s.json"), "--check", dir.File("s.schedule.json")});
    EXPECT_EQ(ok.exit_code, 0) << ok.out << ok.err;
    EXPECT_NE(ok.out.find("schedule OK"), std::string::npos) << ok.out;
    json tampered = s.schedule;
    for (json& q : tampered["machines"][0]["plan"]["trajectory"])
      q["t_s"] = q["t_s"].get<double>() - 600.0;
    for (json& q : tampered["machines"][0]["plan"]["segments"])
      q["start_s"] = q["start_s"].get<double>() - 600.0;
    const std::string path = dir.Write("tampered.json", tampered.dump());
    const auto bad = RunTrowel({"job", dir.File("s.json"), "--check", path});
    EXPECT_EQ(bad.exit_code, 3) << bad.out << bad.err;
    EXPECT_NE(bad.out.find("schedule FAILED"), std::string::npos) << bad.out;
  }
  // Both machines driving the one plan: they are on top of each other.
  {
    std::vector<planner::PlanRecord> twins = {s.plans[0], s.plans[0]};
    const planner::JobCheckReport r = planner::CheckSchedule(s.job, twins);
    EXPECT_FALSE(r.separation_ok);
    EXPECT_NE(r.first_separation_violation.find("closer than the separation"), std::string::npos);
  }
  // A machine's plan whose samples do not follow from its commands.
  {
    std::vector<planner::PlanRecord> moved = s.plans;
    for (size_t i = moved[0].trajectory.size() / 2; i < moved[0].trajectory.size(); ++i)
      moved[0].trajectory[i].state.x_m += 0.2;
    const planner::JobCheckReport r = planner::CheckSchedule(s.job, moved);
    EXPECT_FALSE(r.machine_ok[0]);
    EXPECT_FALSE(r.ok());
  }
  // One machine's share left out: its (zone, pass) parts are not covered.
  if (!s.plans[1].trajectory.empty()) {
    std::vector<planner::PlanRecord> half = s.plans;
    half[1] = planner::PlanRecord{};
    half[1].machine = s.job.machines[1].machine;
    EXPECT_FALSE(planner::CheckSchedule(s.job, half).coverage_ok);
  }
}

}  // namespace
}  // namespace trowel
