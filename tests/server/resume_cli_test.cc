// `trowel resume` through the real binary on real files: the rest of an interrupted plan, checked
// by `trowel check`; bad logs refused; a run with nothing left.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/refusal.h"
#include "tests/support/run_logs.h"
#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel {
namespace {

using nlohmann::json;
using testing::ReadFile;
using testing::RunTrowel;
using testing::SourcePath;
using testing::TempDir;

testing::PlanForLog ForLog(const json& plan) {
  testing::PlanForLog out;
  for (const json& s : plan["segments"])
    out.segments.push_back({s["start_s"], s["pass"], s["theta1_rad"], s["theta2_rad"],
                            s["omega1_radps"], s["omega2_radps"]});
  for (const json& q : plan["trajectory"])
    out.samples.push_back({q["t_s"], q["x_m"], q["y_m"], q["heading_rad"]});
  return out;
}

class ResumeCli : public ::testing::Test {
 protected:
  void SetUp() override {
    site_ = SourcePath("maps/l_shape.geojson");
    const auto r = RunTrowel({"plan", site_, "-o", in_.File("plan.json")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    plan_ = json::parse(ReadFile(in_.File("plan.json")));
  }
  // A log of the plan stopped at `fraction` of its time, written to `name`.
  std::string Log(double fraction, const std::string& name, bool pass_column = false,
                  double noise_m = 0.005) {
    testing::RunLogOptions o;
    o.noise_m = noise_m;
    o.stop_at_s = fraction * plan_["metrics"]["duration_s"].get<double>();
    o.with_pass_column = pass_column;
    const std::string text = testing::MakeRunLog(ForLog(plan_), o);
    in_.Write(name, text);
    return text;
  }
  TempDir in_;
  std::string site_;
  json plan_;
};

TEST_F(ResumeCli, TheRestFinishesEveryPassAndPassesTheCheck) {
  Log(0.4, "run.csv");
  TempDir out;
  const auto r = RunTrowel({"resume", site_, in_.File("plan.json"), in_.File("run.csv"), "-o",
                            out.File("rest.json"), "--svg", out.File("rest.svg")});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("tracking glitches dropped"), std::string::npos) << r.out;
  const json rest = json::parse(ReadFile(out.File("rest.json")));
  EXPECT_EQ(rest["status"], "complete");
  ASSERT_TRUE(rest.contains("resumed"));
  EXPECT_EQ(rest["resumed"]["first_pass"], 0);
  EXPECT_GT(rest["resumed"]["logged"].size(), 100u);
  const json& passes = rest["metrics"]["pass_coverage"];
  ASSERT_EQ(passes.size(), 2u);
  EXPECT_GT(passes[0]["covered_before_m2"].get<double>(), 50.0);
  EXPECT_GT(passes[0]["covered_by_rest_m2"].get<double>(), 50.0);
  EXPECT_GE(passes[0]["coverage_ratio"].get<double>(), 0.995);
  EXPECT_GE(passes[1]["coverage_ratio"].get<double>(), 0.995);
  // The rest starts where the machine stands.
  EXPECT_NEAR(rest["trajectory"][0]["x_m"].get<double>(),
              rest["resumed"]["start"]["x_m"].get<double>(), 1e-9);
  const std::string svg = ReadFile(out.File("rest.svg"));
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("logged before the interruption"), std::string::npos);
  // Its title says where it takes over, not the whole job's ideal.
  EXPECT_NE(svg.find("trowel rest: L-shaped slab, 2 passes"), std::string::npos);
  EXPECT_NE(svg.find("taken over at"), std::string::npos);
  EXPECT_EQ(svg.find("ideal"), std::string::npos);

  const auto check = RunTrowel({"check", site_, out.File("rest.json")});
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
  // Without what was logged, the rest alone does not finish pass 1: the check counts it.
  json alone = rest;
  alone.erase("resumed");
  alone["metrics"].erase("pass_coverage");
  const auto alone_check = RunTrowel({"check", site_, out.Write("alone.json", alone.dump())});
  EXPECT_NE(alone_check.exit_code, 0) << alone_check.out;
  // A header that does not say what the logged poses and the first sample say is found.
  json moved = rest;
  moved["resumed"]["start"]["x_m"] = rest["resumed"]["start"]["x_m"].get<double>() + 0.02;
  const auto moved_check = RunTrowel({"check", site_, out.Write("moved.json", moved.dump())});
  EXPECT_NE(moved_check.exit_code, 0);
  EXPECT_NE(moved_check.out.find("resumed.start"), std::string::npos) << moved_check.out;
  json later = rest;
  later["resumed"]["first_pass"] = 1;
  const auto later_check = RunTrowel({"check", site_, out.Write("later.json", later.dump())});
  EXPECT_NE(later_check.exit_code, 0);
  EXPECT_NE(later_check.out.find("first_pass"), std::string::npos) << later_check.out;
  // A stated part the check measures otherwise is found.
  json tampered = rest;
  tampered["metrics"]["pass_coverage"][0]["covered_before_m2"] =
      passes[0]["covered_before_m2"].get<double>() + 1.0;
  const auto tampered_check =
      RunTrowel({"check", site_, out.Write("tampered.json", tampered.dump())});
  EXPECT_NE(tampered_check.exit_code, 0);
  EXPECT_NE(tampered_check.out.find("covered_before_m2"), std::string::npos) << tampered_check.out;
}

// Late in the plan, the rest takes the plan up again where it was left and plays it on: planned
// afresh, this rest of the L-shaped slab took 1.21 x the time the plan had left.
TEST_F(ResumeCli, TheRestTakesThePlanUpAgain) {
  Log(0.9, "late.csv");
  TempDir out;
  const auto r = RunTrowel(
      {"resume", site_, in_.File("plan.json"), in_.File("late.csv"), "-o", out.File("rest.json")});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const json rest = json::parse(ReadFile(out.File("rest.json")));
  EXPECT_EQ(rest["resumed"]["first_pass"], 1);
  const double left_s =
      plan_["metrics"]["duration_s"].get<double>() - rest["resumed"]["resumed_at_s"].get<double>();
  EXPECT_LE(rest["metrics"]["duration_s"].get<double>(), 1.15 * left_s);
  // Its U-turns at speed are the plan's own commands, held for the plan's durations.
  size_t played = 0;
  for (const json& s : rest["segments"]) {
    if (s["role"] != "turn" || s["primitive"] != "arc") continue;
    for (const json& p : plan_["segments"])
      if (p["start_s"].get<double>() >= rest["resumed"]["resumed_at_s"].get<double>() &&
          p["primitive"] == "arc" && p["theta1_rad"] == s["theta1_rad"] &&
          p["theta2_rad"] == s["theta2_rad"] && p["duration_s"] == s["duration_s"]) {
        ++played;
        break;
      }
  }
  EXPECT_GE(played, 3u);
  const auto check = RunTrowel({"check", site_, out.File("rest.json")});
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
}

TEST_F(ResumeCli, ARunThatFinishedLeavesAnEmptyCompletePlan) {
  // (Light noise: the plan ends on the edge of the admissible centres, and noise beyond 1 cm
  // there puts the machine over it.)
  Log(1.0, "run.csv", false, 0.001);
  TempDir out;
  const auto r = RunTrowel(
      {"resume", site_, in_.File("plan.json"), in_.File("run.csv"), "-o", out.File("rest.json")});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const json rest = json::parse(ReadFile(out.File("rest.json")));
  EXPECT_EQ(rest["status"], "complete");
  EXPECT_NE(rest["status_message"].get<std::string>().find("nothing is left"), std::string::npos);
  EXPECT_TRUE(rest["segments"].empty());
  EXPECT_EQ(rest["trajectory"].size(), 1u);
  const auto check = RunTrowel({"check", site_, out.File("rest.json")});
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
}

std::string DoneFile(const std::string& ring) {
  return R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{},)"
         R"("geometry":{"type":"Polygon","coordinates":[)" +
         ring + "]}}]}";
}

// A corner finished by hand counts as done in every pass; done files that cannot be meant as
// drawn are refused, naming the feature.
TEST_F(ResumeCli, PolygonsDoneByHandCountInEveryPass) {
  Log(0.4, "run.csv");
  TempDir out;
  const auto plain = RunTrowel(
      {"resume", site_, in_.File("plan.json"), in_.File("run.csv"), "-o", out.File("plain.json")});
  ASSERT_EQ(plain.exit_code, 0) << plain.out << plain.err;
  // A 4 x 5 m patch near the top corner of the L's upright, drawn 1 m past the slab's edge.
  const std::string done =
      in_.Write("done.geojson", DoneFile("[[1,25],[5,25],[5,31],[1,31],[1,25]]"));
  const auto r = RunTrowel({"resume", site_, in_.File("plan.json"), in_.File("run.csv"), "--done",
                            done, "-o", out.File("rest.json")});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const json with = json::parse(ReadFile(out.File("rest.json")));
  const json without = json::parse(ReadFile(out.File("plain.json")));
  // Pass 2 had not begun: what it has before is the patch's 20 m2 on the slab, less the edge
  // band along the top.
  const double before_2 = with["metrics"]["pass_coverage"][1]["covered_before_m2"].get<double>();
  EXPECT_GT(before_2, 15.0);
  EXPECT_LT(before_2, 20.0 + 1e-6);
  EXPECT_LT(with["metrics"]["duration_s"].get<double>(),
            without["metrics"]["duration_s"].get<double>());
  const auto check = RunTrowel({"check", site_, out.File("rest.json")});
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;

  struct Case {
    std::string ring, message;
  };
  const Case cases[] = {
      {"[[1,25],[5,25],[5,29],[1,29]]", "feature 0: ring 0 is not closed"},
      {"[[1,25],[5,29],[5,25],[1,29],[1,25]]", "feature 0: ring 0 crosses itself"},
      {"[[100,100],[104,100],[104,104],[100,104],[100,100]]",
       "feature 0: the polygon lies wholly off the slab"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.ring);
    TempDir bad;
    testing::ExpectRefused(
        bad,
        {"resume", site_, in_.File("plan.json"), in_.File("run.csv"), "--done",
         in_.Write("bad.geojson", DoneFile(c.ring)), "-o", bad.File("rest.json")},
        c.message, 30.0);
  }
  // A named feature is named; a MultiPolygon's polygon is counted within it.
  TempDir bad;
  testing::ExpectRefused(
      bad,
      {"resume", site_, in_.File("plan.json"), in_.File("run.csv"), "--done",
       in_.Write("named.geojson",
                 R"({"type":"FeatureCollection","features":[{"type":"Feature",)"
                 R"("properties":{"name":"edger, north bay"},"geometry":{"type":"MultiPolygon",)"
                 R"("coordinates":[[[[1,25],[5,25],[5,29],[1,29],[1,25]]],)"
                 R"([[[1,25],[5,29],[5,25],[1,29],[1,25]]]]}}]})"),
       "-o", bad.File("rest.json")},
      "feature 0 (\"edger, north bay\"), polygon 1: ring 0 crosses itself", 30.0);
}

TEST_F(ResumeCli, BadLogsAreRefusedNamingTheLine) {
  const std::string good = Log(0.3, "good.csv", true);
  // Line 5 replaced.
  auto row5 = [&](const std::string& row) {
    std::string text = good;
    size_t at = 0;
    for (int i = 0; i < 4; ++i) at = text.find('\n', at) + 1;
    return text.replace(at, text.find('\n', at) - at, row);
  };
  std::string off = good;
  double t = 0.3 * plan_["metrics"]["duration_s"].get<double>();
  for (int i = 0; i < 20; ++i) {
    char row[120];
    std::snprintf(row, sizeof row, "%.6f,-50,-50,0,0,0,10,-10,0\n", t += 0.1);
    off += row;
  }
  struct Case {
    std::string log, message;
  };
  const std::string off_path = in_.Write("off.csv", off);
  const Case cases[] = {
      {off_path, off_path + " line "},
      {in_.Write("late.csv", good + "1e9,1,1,0,0,0,10,-10,0\n"), "is beyond the plan's end"},
      {in_.Write("pass.csv", row5("0.3,1,1,0,0,0,10,-10,9")),
       "line 5: pass 9 is not one of the plan's passes"},
      {in_.Write("word.csv", row5("0.3,1,abc,0,0,0,10,-10,0")),
       "line 5, column y_m: 'abc' is not a number"},
      {in_.Write("back.csv", row5("0,1,1,0,0,0,10,-10,0")), "line 5: t_s = 0 goes back in time"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.log);
    TempDir out;
    testing::ExpectRefused(
        out, {"resume", site_, in_.File("plan.json"), c.log, "-o", out.File("rest.json")},
        c.message, 30.0);
  }
  // A plan of another site, and one file for two outputs.
  {
    ASSERT_EQ(RunTrowel({"plan", SourcePath("maps/rectangle.geojson"), "--passes", "1", "-o",
                         in_.File("rect.json")})
                  .exit_code,
              0);
    TempDir out;
    testing::ExpectRefused(
        out,
        {"resume", site_, in_.File("rect.json"), in_.File("good.csv"), "-o", out.File("rest.json")},
        "the plan is of the site \"Plain rectangle 30 x 20 m\", not of \"L-shaped slab\"", 30.0);
    testing::ExpectRefused(out,
                           {"resume", site_, in_.File("plan.json"), in_.File("good.csv"), "-o",
                            out.File("rest.json"), "--svg", out.File("rest.json")},
                           "given for two outputs", 30.0);
    // Where the site names itself not, its slab tells: the L's plan on an unnamed rectangle.
    json unnamed = json::parse(ReadFile(SourcePath("maps/rectangle.geojson")));
    unnamed.erase("name");
    testing::ExpectRefused(
        out,
        {"resume", in_.Write("unnamed.geojson", unnamed.dump()), in_.File("plan.json"),
         in_.File("good.csv"), "-o", out.File("rest.json")},
        "the plan is of a slab of 768.00 m2, and this site's is 600.00 m2", 30.0);
    // The same slab 100 m along, unnamed: the same area, but the plan drives off it.
    json moved = json::parse(ReadFile(site_));
    moved.erase("name");
    std::function<void(json&)> shift = [&](json& c) {
      if (c.is_array() && c.size() >= 2 && c[0].is_number()) {
        c[0] = c[0].get<double>() + 100.0;
        return;
      }
      if (c.is_array())
        for (json& d : c) shift(d);
    };
    for (json& f : moved["features"]) shift(f["geometry"]["coordinates"]);
    testing::ExpectRefused(
        out,
        {"resume", in_.Write("moved.geojson", moved.dump()), in_.File("plan.json"),
         in_.File("good.csv"), "-o", out.File("rest.json")},
        "the plan drives off this site's slab (at (", 30.0);
  }
  // The off-slab rows are named as such.
  TempDir out;
  const auto r =
      RunTrowel({"resume", site_, in_.File("plan.json"), off_path, "-o", out.File("rest.json")});
  EXPECT_NE(r.err.find("is off the slab"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace trowel
