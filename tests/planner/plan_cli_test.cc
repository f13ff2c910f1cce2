// `trowel plan` and `trowel check` through the real binary on real files.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>

#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel {
namespace {

using nlohmann::json;
using testing::ReadFile;
using testing::RunTrowel;
using testing::SourcePath;
using testing::TempDir;

TEST(PlanCli, PlansChecksAndWritesTheContractFields) {
  TempDir dir;
  const std::string site = SourcePath("maps/rectangle.geojson");
  const auto r = RunTrowel({"plan", site, "--passes", "1", "--lane-speed-mps", "0.8", "-o",
                            dir.File("plan.json"), "--svg", dir.File("plan.svg"), "--geojson",
                            dir.File("path.geojson")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << "no progress bar off a terminal: " << r.err;
  const json plan = json::parse(ReadFile(dir.File("plan.json")));
  for (const char* key :
       {"site", "machine", "options", "metrics", "segments", "trajectory", "edge_bands"})
    EXPECT_TRUE(plan.contains(key)) << key;
  for (const char* key :
       {"pour_area_m2", "reachable_area_m2", "edge_band_area_m2", "covered_area_m2",
        "coverage_ratio", "path_length_m", "duration_s", "lane_count", "turn_count",
        "lower_bound_duration_s", "planning_time_s", "ideal_duration_s"})
    EXPECT_TRUE(plan["metrics"].contains(key)) << key;
  EXPECT_EQ(plan["status"], "complete");
  EXPECT_EQ(plan["options"]["min_coverage"], 0.995);
  const json& segment = plan["segments"][0];
  for (const char* key : {"primitive", "role", "pass", "start_s", "duration_s", "theta1_rad",
                          "theta2_rad", "omega1_radps", "omega2_radps"})
    EXPECT_TRUE(segment.contains(key)) << key;
  for (const char* key : {"t_s", "x_m", "y_m", "heading_rad", "u_mps", "w_mps", "omega_radps"})
    EXPECT_TRUE(plan["trajectory"][0].contains(key)) << key;
  EXPECT_EQ(plan["options"]["lane_speed_mps"], 0.8);
  EXPECT_EQ(plan["machine"]["name"], "paper-reference");
  EXPECT_NE(ReadFile(dir.File("plan.svg")).find("<svg"), std::string::npos);
  const json path = json::parse(ReadFile(dir.File("path.geojson")));
  EXPECT_EQ(path["type"], "FeatureCollection");
  EXPECT_EQ(path["features"][0]["geometry"]["type"], "LineString");

  const auto check = RunTrowel({"check", site, dir.File("plan.json")});
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
  EXPECT_NE(check.out.find("plan OK"), std::string::npos) << check.out;
}

// A plan written to a name ending in .gz is gzip'd, several times smaller, and `trowel check`
// reads it as it reads the plain file; gzip data cut short is refused, naming the file.
TEST(PlanCli, APlanNamedDotGzIsGzippedAndChecked) {
  TempDir dir;
  const std::string site = SourcePath("maps/rectangle.geojson");
  ASSERT_EQ(RunTrowel({"plan", site, "--passes", "1", "-o", dir.File("plan.json")}).exit_code, 0);
  const auto r = RunTrowel({"plan", site, "--passes", "1", "-o", dir.File("plan.json.gz")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string plain = ReadFile(dir.File("plan.json"));
  const std::string gz = ReadFile(dir.File("plan.json.gz"));
  ASSERT_GE(gz.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(gz[0]), 0x1f);
  EXPECT_EQ(static_cast<unsigned char>(gz[1]), 0x8b);
  EXPECT_LT(3 * gz.size(), plain.size());
  const auto check_plain = RunTrowel({"check", site, dir.File("plan.json")});
  const auto check_gz = RunTrowel({"check", site, dir.File("plan.json.gz")});
  EXPECT_EQ(check_gz.exit_code, 0) << check_gz.out << check_gz.err;
  EXPECT_EQ(check_gz.out, check_plain.out);  // the same verdict and figures

  {
    std::FILE* cut = std::fopen(dir.File("cut.json.gz").c_str(), "wb");
    ASSERT_NE(cut, nullptr);
    std::fwrite(gz.data(), 1, gz.size() / 2, cut);
    std::fclose(cut);
  }
  const auto refused = RunTrowel({"check", site, dir.File("cut.json.gz")});
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find(dir.File("cut.json.gz") + ": gzip data"), std::string::npos)
      << refused.err;
}

TEST(PlanCli, WithoutRotationInPlaceTheCheckJudgesTurning) {
  TempDir dir;
  const std::string site = SourcePath("maps/rectangle.geojson");
  const auto r = RunTrowel(
      {"plan", site, "--passes", "1", "--no-rotation-in-place", "-o", dir.File("plan.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json plan = json::parse(ReadFile(dir.File("plan.json")));
  EXPECT_EQ(plan["options"]["rotation_in_place"], false);
  const auto check = RunTrowel({"check", site, dir.File("plan.json")});
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
  EXPECT_NE(check.out.find("ok   turning: 0 segments"), std::string::npos) << check.out;
}

// A plan that cannot finish its passes is still written, every file of it, with its issues on
// stdout, one line each, "incomplete" in the file, and exit status 4 (not 0, and not 1: nothing
// was wrong with the input). Without rotation in place the narrow strip is shuttled, and what its
// discs cannot reach at the corridor's ends is left (99.70 % per pass, by the check): asked for
// 99.9 %, the plan is incomplete, and `trowel check` with the same threshold fails it too.
TEST(PlanCli, AnIncompletePlanIsWrittenListedAndExitsFour) {
  TempDir dir;
  const std::string site = SourcePath("maps/narrow_strip.geojson");
  const auto r = RunTrowel({"plan", site, "--no-rotation-in-place", "--min-coverage", "0.999", "-o",
                            dir.File("plan.json"), "--svg", dir.File("plan.svg"), "--geojson",
                            dir.File("path.geojson")});
  EXPECT_EQ(r.exit_code, 4) << r.out << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  for (int k = 0; k < 2; ++k) {
    const std::string line = "\nnot covered: pass " + std::to_string(k + 1) + " covers 99.";
    const auto at = r.out.find(line);
    ASSERT_NE(at, std::string::npos) << r.out;
    const std::string rest = r.out.substr(at + 1, r.out.find('\n', at + 1) - at - 1);
    EXPECT_NE(rest.find("short of the 99.90 % asked"), std::string::npos) << rest;
    EXPECT_NE(rest.find("m2 not covered, 4 patches"), std::string::npos) << rest;
    EXPECT_NE(rest.find("without turning in place"), std::string::npos) << rest;
  }
  // One line per issue and no more: the two passes' shortfalls.
  size_t issue_lines = 0;
  for (size_t at = r.out.find("not covered: "); at != std::string::npos;
       at = r.out.find("not covered: ", at + 1))
    ++issue_lines;
  EXPECT_EQ(issue_lines, 2u) << r.out;
  EXPECT_NE(r.out.find("\nplan incomplete: pass 1 covers"), std::string::npos) << r.out;
  const json plan = json::parse(ReadFile(dir.File("plan.json")));
  EXPECT_EQ(plan["status"], "incomplete");
  EXPECT_EQ(plan["status_message"].get<std::string>().rfind("incomplete: pass 1 covers 99.", 0), 0u)
      << plan["status_message"];
  ASSERT_EQ(plan["issues"].size(), 2u);
  EXPECT_GT(plan["segments"].size(), 10u);
  EXPECT_NE(ReadFile(dir.File("plan.svg")).find("incomplete"), std::string::npos);
  EXPECT_EQ(json::parse(ReadFile(dir.File("path.geojson")))["type"], "FeatureCollection");
  const auto check = RunTrowel({"check", site, dir.File("plan.json"), "--min-coverage", "0.999"});
  EXPECT_EQ(check.exit_code, 3) << check.out;

  // Asking for less than the plan covers makes the same plan complete, and `trowel check` with
  // the same threshold passes it.
  const auto lenient = RunTrowel({"plan", site, "--no-rotation-in-place", "--min-coverage", "0.995",
                                  "-o", dir.File("lenient.json")});
  EXPECT_EQ(lenient.exit_code, 0) << lenient.out << lenient.err;
  EXPECT_EQ(lenient.out.find("not covered: "), std::string::npos) << lenient.out;
  const json complete = json::parse(ReadFile(dir.File("lenient.json")));
  EXPECT_EQ(complete["status"], "complete");
  EXPECT_EQ(complete["options"]["min_coverage"], 0.995);
  EXPECT_EQ(complete["segments"], plan["segments"]);
  EXPECT_EQ(
      RunTrowel({"check", site, dir.File("lenient.json"), "--min-coverage", "0.995"}).exit_code, 0);
}

// A 2.4 m square slab leaves no room for a three-point turn and is no corridor: without rotation
// in place no pass is planned, and the plan has no segment at all. It used to be written with
// exit status 0; now it is written, incomplete, with exit status 4.
TEST(PlanCli, AnEmptyPlanIsIncomplete) {
  TempDir dir;
  const std::string site = dir.Write(
      "square.geojson",
      R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"role":
          "pour"}, "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [2.4, 0], [2.4, 2.4],
          [0, 2.4], [0, 0]]]}}]})");
  const auto r = RunTrowel({"plan", site, "--no-rotation-in-place", "-o", dir.File("p.json")});
  EXPECT_EQ(r.exit_code, 4) << r.out << r.err;
  EXPECT_NE(r.out.find("\nnot covered: the plan has no segment"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nnot covered: pass 1 has no lanes"), std::string::npos) << r.out;
  const json plan = json::parse(ReadFile(dir.File("p.json")));
  EXPECT_EQ(plan["status"], "incomplete");
  EXPECT_TRUE(plan["segments"].empty());
  EXPECT_EQ(plan["issues"].size(), 3u);
}

// The plain rectangle is finished: exit status 0, "complete", and the summary names the ideal
// and the lower bound.
TEST(PlanCli, ACompletePlanExitsZero) {
  TempDir dir;
  const auto r =
      RunTrowel({"plan", SourcePath("maps/rectangle.geojson"), "-o", dir.File("p.json")});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.out.find("not covered: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" x ideal "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(lower bound "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nplan complete: "), std::string::npos) << r.out;
  const json plan = json::parse(ReadFile(dir.File("p.json")));
  EXPECT_EQ(plan["status"], "complete");
  EXPECT_TRUE(plan["issues"].empty());
  const double duration = plan["metrics"]["duration_s"];
  const double bound = plan["metrics"]["lower_bound_duration_s"];
  const double ideal = plan["metrics"]["ideal_duration_s"];
  EXPECT_GT(bound, 0.0);
  EXPECT_LT(bound, ideal);
  EXPECT_GE(duration, bound);
}

TEST(PlanCli, SameInputsGiveTheSamePlanFile) {
  TempDir dir;
  const std::string site = SourcePath("maps/l_shape.geojson");
  for (const char* name : {"a.json", "b.json"})
    ASSERT_EQ(RunTrowel({"plan", site, "-o", dir.File(name)}).exit_code, 0);
  json a = json::parse(ReadFile(dir.File("a.json"))), b = json::parse(ReadFile(dir.File("b.json")));
  a["metrics"].erase("planning_time_s");
  b["metrics"].erase("planning_time_s");
  EXPECT_EQ(a.dump(), b.dump());
}

TEST(PlanCli, CheckRejectsATamperedPlan) {
  TempDir dir;
  const std::string site = SourcePath("maps/rectangle.geojson");
  ASSERT_EQ(RunTrowel({"plan", site, "--passes", "1", "-o", dir.File("plan.json")}).exit_code, 0);
  json plan = json::parse(ReadFile(dir.File("plan.json")));
  plan["segments"][5]["duration_s"] = plan["segments"][5]["duration_s"].get<double>() * 1.5;
  dir.Write("tampered.json", plan.dump());
  const auto r = RunTrowel({"check", site, dir.File("tampered.json")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.out.find("FAIL"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("plan FAILED"), std::string::npos) << r.out;
}

// A one-pass plan of the rectangle in dir/plan.json, read back.
json PlanTheRectangle(const TempDir& dir) {
  const auto r = RunTrowel(
      {"plan", SourcePath("maps/rectangle.geojson"), "--passes", "1", "-o", dir.File("plan.json")});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return json::parse(ReadFile(dir.File("plan.json")));
}

testing::RunResult CheckEdited(TempDir& dir, const json& plan,
                               const std::vector<std::string>& extra = {}) {
  dir.Write("edited.json", plan.dump());
  std::vector<std::string> args = {"check", SourcePath("maps/rectangle.geojson"),
                                   dir.File("edited.json")};
  args.insert(args.end(), extra.begin(), extra.end());
  return RunTrowel(args);
}

// What a plan file says of itself besides its commands: a pass it does not have, a turn
// relabelled a straight lane, a duration and a coverage it did not reach. Each fails the check,
// named, and the untouched plan passes with both lines ok.
TEST(PlanCli, CheckHoldsTheLabelsAndTheStatedFiguresToTheCommands) {
  TempDir dir;
  const json plan = PlanTheRectangle(dir);
  const auto good = CheckEdited(dir, plan);
  EXPECT_EQ(good.exit_code, 0) << good.out;
  EXPECT_NE(good.out.find("\nok   labels: 0 of "), std::string::npos) << good.out;
  EXPECT_NE(good.out.find("\nok   figures: 0 of the plan's stated metrics differ"),
            std::string::npos)
      << good.out;

  json edited = plan;
  edited["segments"][5]["pass"] = 7;
  auto r = CheckEdited(dir, edited);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("FAIL labels: 1 of "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("first problem: segments[5] is of pass 7, but the plan has passes 0 to 0"),
            std::string::npos)
      << r.out;

  edited = plan;
  size_t turn = 0;
  while (edited["segments"][turn]["primitive"] != "rotate") ++turn;
  edited["segments"][turn]["primitive"] = "line";
  edited["segments"][turn]["role"] = "lane";
  r = CheckEdited(dir, edited);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("segments[" + std::to_string(turn) +
                       "] is labelled a line, but its "
                       "command turns at"),
            std::string::npos)
      << r.out;

  edited = plan;
  edited["metrics"]["duration_s"] = 100.0;
  edited["metrics"]["coverage_ratio"] = 1.0;
  r = CheckEdited(dir, edited);
  EXPECT_EQ(r.exit_code, 3);
  // Both named on the figures' line; the first one's values on its problem line.
  EXPECT_NE(r.out.find("FAIL figures: 2 of the plan's stated metrics differ from the check's own "
                       "(metrics.duration_s, metrics.coverage_ratio; path "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("first problem: metrics.duration_s is 100, but the check measures "),
            std::string::npos)
      << r.out;
}

// `trowel check --help` says what its exit statuses mean, as `plan --help` does for 4.
TEST(PlanCli, CheckHelpNamesItsExitStatuses) {
  const auto r = RunTrowel({"check", "--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(
      r.out.find("Exit status: 0 where every part passes, 3 where one fails, 1 on bad input."),
      std::string::npos)
      << r.out;
  const auto plan = RunTrowel({"plan", "--help"});
  EXPECT_NE(plan.out.find("(exit status 4)"), std::string::npos) << plan.out;
}

// A sample in the middle of a lane, between two segment boundaries, moved by 5 cm.
TEST(PlanCli, CheckNamesASampleMovedInTheMiddleOfASegment) {
  TempDir dir;
  json plan = PlanTheRectangle(dir);
  size_t longest = 0;
  for (size_t i = 0; i < plan["segments"].size(); ++i)
    if (plan["segments"][i]["duration_s"].get<double>() >
        plan["segments"][longest]["duration_s"].get<double>())
      longest = i;
  const json& lane = plan["segments"][longest];
  const double mid = lane["start_s"].get<double>() + 0.5 * lane["duration_s"].get<double>();
  size_t k = 0;
  while (plan["trajectory"][k]["t_s"].get<double>() < mid) ++k;
  plan["trajectory"][k]["y_m"] = plan["trajectory"][k]["y_m"].get<double>() + 0.05;
  const auto r = CheckEdited(dir, plan);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("FAIL replay"), std::string::npos) << r.out;
  char when[32];
  std::snprintf(when, sizeof when, "%.3f", plan["trajectory"][k]["t_s"].get<double>());
  EXPECT_NE(r.out.find("first problem: trajectory[" + std::to_string(k) + "] (t = " + when +
                       " s) differs from the replay by 0.05 m"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("plan FAILED"), std::string::npos) << r.out;
}

// Commands that never move the machine, with the samples of the real plan kept: the check plays
// the commands, so it sees both that the samples are not their outcome and that nothing is
// covered.
TEST(PlanCli, CheckFailsIdleCommandsUnderTheOriginalSamples) {
  TempDir dir;
  json plan = PlanTheRectangle(dir);
  for (json& segment : plan["segments"]) segment["theta1_rad"] = segment["theta2_rad"] = 0.0;
  const auto r = CheckEdited(dir, plan);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("FAIL replay"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FAIL coverage"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("problem: pass 1 covers 0."), std::string::npos) << r.out;
}

TEST(PlanCli, CheckReplaysWithTheMachineItIsGiven) {
  TempDir dir;
  const json plan = PlanTheRectangle(dir);
  // The plan's own machine, from a file: the same replay.
  dir.Write("same.json", plan["machine"].dump());
  auto r = CheckEdited(dir, plan, {"--machine", dir.File("same.json")});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("max error 0 m, 0 rad"), std::string::npos) << r.out;
  // Wetter mortar (less friction): the same commands drive elsewhere.
  json wet = plan["machine"];
  wet["name"] = "wet";
  wet["mortar"]["friction"] = 0.25;
  dir.Write("wet.json", wet.dump());
  r = CheckEdited(dir, plan, {"--machine", dir.File("wet.json")});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("machine: wet (from " + dir.File("wet.json")), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FAIL replay"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("first problem: trajectory["), std::string::npos) << r.out;
  // Discs that turn slower than the commands say.
  json slow = plan["machine"];
  slow["disc_speed_radps"] = {2.5, -2.5};
  dir.Write("slow.json", slow.dump());
  r = CheckEdited(dir, plan, {"--machine", dir.File("slow.json")});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("first problem: segments[0] (t = 0.000 s) runs the discs at (3.14159, "
                       "-3.14159) rad/s, not at the machine's (2.5, -2.5) rad/s"),
            std::string::npos)
      << r.out;
  // A profile that is not one: refused as `trowel plan` refuses it.
  dir.Write("bad.json", "{\"mass_kg\": 1}");
  r = CheckEdited(dir, plan, {"--machine", dir.File("bad.json")});
  EXPECT_NE(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err.rfind("error: " + dir.File("bad.json") + ": machine profile key", 0), 0u)
      << r.err;
}

// The plan's own profile is read as a profile file is: every key there, no other, and values
// the model takes, each fault naming the key.
TEST(PlanCli, CheckNamesTheFaultOfThePlansMachine) {
  TempDir dir;
  const json plan = PlanTheRectangle(dir);
  const std::string prefix =
      "error: " + dir.File("edited.json") + ": machine: machine profile key ";
  struct Case {
    std::function<void(json&)> edit;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](json& m) { m.erase("tilt_limit_rad"); }, "\"tilt_limit_rad\": missing"},
      {[](json& m) { m["mortar"].erase("friction"); }, "\"mortar.friction\": missing"},
      {[](json& m) { m["mass_kilograms"] = 350; }, "\"mass_kilograms\": unknown key"},
      {[](json& m) { m["mass_kg"] = "350"; }, "\"mass_kg\": must be a number"},
      {[](json& m) { m["mass_kg"] = -1; }, "\"mass_kg\": must be greater than 0, got -1"},
      {[](json& m) {
         m["disc_speed_radps"] = {3, -3, 1};
       },
       "\"disc_speed_radps\": must be an array of two numbers [left, right]"},
      {[](json& m) { m["mortar"]["stick_ratio"] = 1.5; },
       "\"mortar.stick_ratio\": must not exceed 1"},
  };
  for (const Case& c : cases) {
    json edited = plan;
    c.edit(edited["machine"]);
    const auto r = CheckEdited(dir, edited);
    EXPECT_NE(r.exit_code, 0) << c.message;
    EXPECT_EQ(r.out, "") << c.message;
    EXPECT_EQ(r.err.rfind(prefix + c.message, 0), 0u) << r.err;
  }
}

TEST(PlanCli, CheckRefusesSamplesBeyondTheLastCommand) {
  TempDir dir;
  json plan = PlanTheRectangle(dir);
  json extra = plan["trajectory"].back();
  extra["t_s"] = extra["t_s"].get<double>() + 0.05;
  plan["trajectory"].push_back(extra);
  const auto r = CheckEdited(dir, plan);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("first problem: trajectory[" +
                       std::to_string(plan["trajectory"].size() - 1) + "]"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("is beyond the end of the last command"), std::string::npos) << r.out;
}

struct BadCase {
  std::string name;
  std::vector<std::string> args;  // "{dir}" and "{src}" are replaced
  std::string message;            // the expected start of the one stderr line, after "error: "
};
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class PlanCliBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(PlanCliBadInput, OneLineNonZeroExitNoOutput) {
  TempDir dir;
  dir.Write("not_a_plan.json", "{\"segments\": 3}");
  dir.Write("bad_machine.json", "{\"mass_kg\": 1}");
  std::vector<std::string> args;
  auto expand = [&](std::string a) {
    for (const auto& [key, value] :
         {std::pair<std::string, std::string>{"{dir}", dir.path()}, {"{src}", SourcePath("")}}) {
      const auto at = a.find(key);
      if (at != std::string::npos) a.replace(at, key.size(), value);
    }
    return a;
  };
  for (const std::string& a : GetParam().args) args.push_back(expand(a));
  const auto before = dir.Entries();
  const auto r = RunTrowel(args);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(testing::LineCount(r.err), 1) << r.err;
  const std::string expected = "error: " + expand(GetParam().message);
  EXPECT_EQ(r.err.rfind(expected, 0), 0u) << r.err;
  EXPECT_EQ(dir.Entries(), before) << "an output file was written";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, PlanCliBadInput,
    ::testing::Values(
        BadCase{"SiteWithTwoPours",
                {"plan", "{src}/tests/data/sites/two_pours.geojson", "-o", "{dir}/p.json", "--svg",
                 "{dir}/p.svg"},
                "{src}/tests/data/sites/two_pours.geojson: "},
        BadCase{"MissingSite",
                {"plan", "{dir}/none.geojson", "-o", "{dir}/p.json"},
                "{dir}/none.geojson: "},
        BadCase{"BadMachine",
                {"plan", "{src}/maps/rectangle.geojson", "--machine", "{dir}/bad_machine.json",
                 "-o", "{dir}/p.json"},
                "{dir}/bad_machine.json: machine profile key \"yaw_inertia_kg_m2\": missing"},
        BadCase{
            "LaneSpeedTooHigh",
            {"plan", "{src}/maps/rectangle.geojson", "--lane-speed-mps", "3", "-o", "{dir}/p.json"},
            "--lane-speed-mps must be at most the machine's v_max of 1.129 m/s, got 3"},
        BadCase{"BadOverlap",
                {"plan", "{src}/maps/rectangle.geojson", "--overlap", "1.2", "-o", "{dir}/p.json"},
                "--overlap must be in [0, 1), got 1.2"},
        BadCase{
            "MinCoverageAboveOne",
            {"plan", "{src}/maps/rectangle.geojson", "--min-coverage", "1.5", "-o", "{dir}/p.json"},
            "--min-coverage must be in (0, 1], the fraction of the reachable region each pass "
            "must cover, got 1.5"},
        BadCase{
            "MinCoverageZero",
            {"plan", "{src}/maps/rectangle.geojson", "--min-coverage", "0", "-o", "{dir}/p.json"},
            "--min-coverage must be in (0, 1], the fraction of the reachable region each pass "
            "must cover, got 0"},
        BadCase{
            "ClearanceBelowOneCentimetre",
            {"plan", "{src}/maps/rectangle.geojson", "--clearance-m", "0.005", "-o",
             "{dir}/p.json"},
            "--clearance-m must be in [0.01, 0.5] m, the least distance every disc keeps from the "
            "slab's edges and obstacles, got 0.005"},
        BadCase{"NotAPlan",
                {"check", "{src}/maps/rectangle.geojson", "{dir}/not_a_plan.json"},
                "{dir}/not_a_plan.json: missing \"machine\""},
        // The check's threshold is checked as the plan's is (not a "plan OK" at 0 or NaN).
        BadCase{"CheckMinCoverageZero",
                {"check", "{src}/maps/rectangle.geojson", "{dir}/not_a_plan.json", "--min-coverage",
                 "0"},
                "--min-coverage must be in (0, 1], the fraction of the reachable region each pass "
                "must cover, got 0"},
        BadCase{"CheckMinCoverageNaN",
                {"check", "{src}/maps/rectangle.geojson", "{dir}/not_a_plan.json", "--min-coverage",
                 "nan"},
                "--min-coverage must be in (0, 1], the fraction of the reachable region each pass "
                "must cover, got nan"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

}  // namespace
}  // namespace trowel
