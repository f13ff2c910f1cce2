// `trowel calibrate` through the real binary: logs made by the real `trowel simulate`, a fitted
// profile that other commands load, the report and picture, and bad input that writes nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "dynamics/calibration_log.h"
#include "dynamics/machine.h"
#include "dynamics/simulator.h"
#include "dynamics/steady_state.h"
#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel {
namespace {

using testing::FileExists;
using testing::ReadFile;
using testing::RunTrowel;
using testing::SourcePath;
using testing::TempDir;

constexpr double kDeg = dynamics::kPi / 180.0;

dynamics::Machine Truth() {
  dynamics::Machine m;
  m.name = "truth";
  m.mortar.stiffness_n_per_m3 = 1.6e5;
  m.mortar.friction = 0.27;
  return m;
}

// Writes a log of the real simulator as `trowel simulate` would (the contract's columns).
std::string LogCsv(const std::vector<dynamics::Sample>& samples) {
  std::string out = "t_s,x_m,y_m,heading_rad,theta1_rad,theta2_rad,omega1_radps,omega2_radps\n";
  for (const auto& s : samples) {
    char row[400];
    std::snprintf(row, sizeof row, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", s.t_s,
                  s.state.x_m, s.state.y_m, s.state.heading_rad, s.command.theta1_rad,
                  s.command.theta2_rad, s.command.omega1_radps, s.command.omega2_radps);
    out += row;
  }
  return out;
}

// Three runs of 20 s at 10 Hz made by `trowel simulate` from command schedules.
std::vector<std::string> SimulatedLogs(const TempDir& dir, const std::vector<std::string>& noise) {
  dir.Write("truth.json", dynamics::MachineToJson(Truth()));
  const double d = kDeg;
  auto row = [](double duration, double t1, double t2) {
    char text[120];
    std::snprintf(text, sizeof text, "%g,%.10g,%.10g\n", duration, t1, t2);
    return std::string(text);
  };
  const std::string header = "duration_s,theta1_rad,theta2_rad\n";
  const std::vector<std::string> schedules = {
      header + row(8, 3 * d, -3 * d) + row(6, 1.5 * d, -1.5 * d) + row(6, 0, 0),
      header + row(10, -1.5 * d, -3 * d) + row(10, 2 * d, -2 * d),
      header + row(6, 2 * d, 2 * d) + row(8, 3 * d, -3 * d) + row(6, -2 * d, -2 * d),
  };
  std::vector<std::string> logs;
  for (size_t i = 0; i < schedules.size(); ++i) {
    const std::string schedule = dir.Write("schedule" + std::to_string(i) + ".csv", schedules[i]);
    const std::string log = dir.File("run" + std::to_string(i) + ".csv");
    std::vector<std::string> args = {"simulate",   "--machine", dir.File("truth.json"),
                                     "--commands", schedule,    "--sample-period-s",
                                     "0.1",        "--seed",    std::to_string(i + 1),
                                     "-o",         log};
    args.insert(args.end(), noise.begin(), noise.end());
    const auto r = RunTrowel(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    logs.push_back(log);
  }
  return logs;
}

dynamics::Machine LoadProfile(const std::string& path) {
  std::string error;
  auto m = dynamics::ReadMachineFile(path, &error);
  EXPECT_TRUE(m) << error;
  return m.value_or(dynamics::Machine{});
}

TEST(CalibrateCli, NoisyLogsFromSimulateGiveAProfileReportAndPicture) {
  TempDir dir;
  const auto logs = SimulatedLogs(
      dir, {"--pose-noise-m", "0.01", "--heading-noise-deg", "1", "--outlier-fraction", "0.02"});
  std::vector<std::string> args = {"calibrate"};
  args.insert(args.end(), logs.begin(), logs.end());
  for (const char* a : {"-o", "fitted.json", "--report", "report.json", "--svg", "fit.svg"})
    args.push_back(std::string(a)[0] == '-' ? std::string(a) : dir.File(a));
  const auto r = RunTrowel(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");

  const dynamics::Machine fitted = LoadProfile(dir.File("fitted.json"));
  EXPECT_EQ(fitted.name, "paper-reference (calibrated)");
  EXPECT_NEAR(fitted.mortar.stiffness_n_per_m3 / 1.6e5, 1.0, 0.02);
  EXPECT_NEAR(fitted.mortar.friction / 0.27, 1.0, 0.02);
  EXPECT_DOUBLE_EQ(fitted.mass_kg, dynamics::Machine{}.mass_kg);

  const auto report = nlohmann::json::parse(ReadFile(dir.File("report.json")));
  EXPECT_EQ(report["status"], "converged");
  EXPECT_EQ(report["termination"], "convergence");
  EXPECT_GT(report["iterations"].get<int>(), 0);
  ASSERT_EQ(report["estimates"].size(), 2u);
  EXPECT_EQ(report["estimates"][0]["parameter"], "stiffness_n_per_m3");
  EXPECT_EQ(report["estimates"][1]["parameter"], "friction");
  for (const auto& e : report["estimates"]) {
    EXPECT_TRUE(e["identifiable"].get<bool>());
    EXPECT_GT(e["std_error"].get<double>(), 0.0);
    EXPECT_LT(e["relative_std_error"].get<double>(), 0.02);
  }
  EXPECT_DOUBLE_EQ(report["estimates"][0]["value"].get<double>(), fitted.mortar.stiffness_n_per_m3);
  ASSERT_EQ(report["runs"].size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const auto& run = report["runs"][i];
    EXPECT_EQ(run["source"], logs[i]);
    EXPECT_EQ(run["samples"], 201);
    // Glitches of 0.5 m make the all-sample RMS exceed the 1 cm noise; the fit itself is good.
    EXPECT_GT(run["position_rms_m"].get<double>(), 0.005);
    EXPECT_LT(run["position_rms_m"].get<double>(), 0.2);
    EXPECT_LT(run["heading_rms_rad"].get<double>(), 0.03);
    // Without the glitches: the 2-D position noise, √2 × 1 cm.
    EXPECT_GT(run["inlier_position_rms_m"].get<double>(), 0.010);
    EXPECT_LT(run["inlier_position_rms_m"].get<double>(), 0.018);
    EXPECT_GT(run["outlier_samples"].get<int>(), 0);
  }

  const std::string svg = ReadFile(dir.File("fit.svg"));
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("forward speed"), std::string::npos);
  EXPECT_NE(svg.find("yaw rate"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(r.out.find("stiffness_n_per_m3 = "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("friction = "), std::string::npos) << r.out;

  // The fitted profile is a complete profile: other commands load it.
  const auto sim = RunTrowel({"simulate", "--machine", dir.File("fitted.json"), "--theta1-deg", "3",
                              "--theta2-deg", "-3", "-o", dir.File("check.csv")});
  EXPECT_EQ(sim.exit_code, 0) << sim.err;
  const auto plan = RunTrowel({"plan", SourcePath("maps/rectangle.geojson"), "--machine",
                               dir.File("fitted.json"), "-o", dir.File("plan.json")});
  EXPECT_EQ(plan.exit_code, 0) << plan.err;
}

TEST(CalibrateCli, NoiseFreeLogsFromSimulateRecoverTheTruth) {
  TempDir dir;
  const auto logs = SimulatedLogs(dir, {});
  std::vector<std::string> args = {"calibrate"};
  args.insert(args.end(), logs.begin(), logs.end());
  args.insert(args.end(), {"--machine", dir.Write("start.json", dynamics::MachineToJson({})), "-o",
                           dir.File("fitted.json")});
  const auto r = RunTrowel(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const dynamics::Machine fitted = LoadProfile(dir.File("fitted.json"));
  EXPECT_NEAR(fitted.mortar.stiffness_n_per_m3 / 1.6e5, 1.0, 1e-4);
  EXPECT_NEAR(fitted.mortar.friction / 0.27, 1.0, 1e-4);
}

TEST(CalibrateCli, SteadyStateRunSaysFrictionIsNotIdentifiable) {
  TempDir dir;
  const dynamics::Machine truth = Truth();
  const dynamics::HeldCommand line{{3 * kDeg, -3 * kDeg, dynamics::kPi, -dynamics::kPi}, 20.0};
  dynamics::State settled;
  settled.u_mps = dynamics::SteadyStateOf(truth, line.command).u_mps;
  dynamics::SimulationOptions sampling;
  sampling.sample_period_s = 0.1;
  const std::string log =
      dir.Write("settled.csv", LogCsv(dynamics::Simulate(truth, settled, {line}, sampling)));
  const auto r = RunTrowel({"calibrate", log, "--fit", "k,mu", "-o", dir.File("fitted.json"),
                            "--report", dir.File("report.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("friction: not identifiable: the runs determine friction only to"),
            std::string::npos)
      << r.out;
  const auto report = nlohmann::json::parse(ReadFile(dir.File("report.json")));
  const auto& mu = report["estimates"][1];
  EXPECT_EQ(mu["parameter"], "friction");
  EXPECT_FALSE(mu["identifiable"].get<bool>());
  // Not identifiable: no standard errors (left out, as protobuf prints an unset wrapper).
  EXPECT_FALSE(mu.contains("std_error"));
  EXPECT_FALSE(mu.contains("relative_std_error"));
  EXPECT_NE(mu["reason"].get<std::string>().find("rise time"), std::string::npos);
  EXPECT_DOUBLE_EQ(LoadProfile(dir.File("fitted.json")).mortar.friction, 0.30);  // held
  EXPECT_NEAR(LoadProfile(dir.File("fitted.json")).mortar.stiffness_n_per_m3 / 1.6e5, 1.0, 1e-4);
}

// A fit whose stiffness leaves the profile's tilt limit beyond the model's range writes nothing.
TEST(CalibrateCli, FittedProfileThatWouldNotLoadIsNotWritten) {
  TempDir dir;
  dynamics::Machine stiff = Truth();
  stiff.mortar.stiffness_n_per_m3 = 2.2e5;  // θ_max = 3.2°, below the 3.5° tilt limit
  const dynamics::HeldCommand go{{2 * kDeg, -2 * kDeg, dynamics::kPi, -dynamics::kPi}, 10.0};
  dynamics::SimulationOptions sampling;
  sampling.sample_period_s = 0.1;
  const std::string log =
      dir.Write("stiff.csv", LogCsv(dynamics::Simulate(stiff, {}, {go}, sampling)));
  const auto before = dir.Entries();
  const auto r = RunTrowel({"calibrate", log, "-o", dir.File("fitted.json")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("error: the fitted profile would not load: machine profile key "
                        "\"tilt_limit_rad\": must be below the model's limit theta_max",
                        0),
            0u)
      << r.err;
  EXPECT_NE(r.err.find("(nothing written; lower tilt_limit_rad in the starting profile)"),
            std::string::npos);
  EXPECT_EQ(testing::LineCount(r.err), 1);
  EXPECT_EQ(dir.Entries(), before);
}

struct BadCase {
  std::string name;
  std::vector<std::string> args;  // "{data}" is tests/data/logs, "{dir}" the output directory
  std::string message;            // expected stderr line without "error: " and the newline
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class CalibrateCliBadInput : public ::testing::TestWithParam<BadCase> {};

// Each bad input: exit 1, one line on stderr naming file and line, and nothing written.
TEST_P(CalibrateCliBadInput, OneLineNonZeroExitNothingWritten) {
  TempDir dir;
  const std::string data = SourcePath("tests/data/logs");
  auto expand = [&](std::string s) {
    for (const auto& [key, value] :
         {std::pair<std::string, std::string>{"{data}", data}, {"{dir}", dir.path()}}) {
      for (auto at = s.find(key); at != std::string::npos; at = s.find(key))
        s.replace(at, key.size(), value);
    }
    return s;
  };
  // A good log to go with the bad one: a bad file anywhere in the list stops the run.
  dir.Write("good.csv", LogCsv(dynamics::Simulate(
                            Truth(), {}, {{{0.05, -0.05, dynamics::kPi, -dynamics::kPi}, 3.0}}, [] {
                              dynamics::SimulationOptions o;
                              o.sample_period_s = 0.1;
                              return o;
                            }())));
  std::vector<std::string> args = {"calibrate", dir.File("good.csv")};
  for (const std::string& a : GetParam().args) args.push_back(expand(a));
  args.insert(args.end(), {"-o", dir.File("fitted.json"), "--report", dir.File("report.json"),
                           "--svg", dir.File("fit.svg")});
  const auto before = dir.Entries();
  const auto r = RunTrowel(args);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "error: " + expand(GetParam().message) + "\n");
  EXPECT_EQ(dir.Entries(), before) << "an output file was written";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CalibrateCliBadInput,
    ::testing::Values(
        BadCase{"MissingColumn",
                {"{data}/missing_column.csv"},
                "{data}/missing_column.csv: missing column theta2_rad"},
        BadCase{"TextInANumber",
                {"{data}/text_in_number.csv"},
                "{data}/text_in_number.csv line 4, column y_m: 'abc' is not a number"},
        BadCase{"TimeGoingBackwards",
                {"{data}/time_backwards.csv"},
                "{data}/time_backwards.csv line 5: t_s = 0.15 goes back in time (line 4 has t_s = "
                "0.2)"},
        BadCase{"EmptyFile", {"{data}/empty.csv"}, "{data}/empty.csv: empty file (no header row)"},
        BadCase{"HeaderOnly",
                {"{data}/header_only.csv"},
                "{data}/header_only.csv: no samples (header only)"},
        BadCase{
            "NoSuchFile", {"{dir}/missing.csv"}, "{dir}/missing.csv: cannot open file for reading"},
        BadCase{"UnknownFitParameter",
                {"--fit", "k,nu"},
                "--fit: unknown parameter 'nu' (choose from k, mu, stick_ratio)"},
        BadCase{"RepeatedFitParameter", {"--fit", "mu,friction"}, "--fit: friction is named twice"},
        BadCase{"BadWindow", {"--window-s", "0"}, "--window-s must be a positive number"}));

}  // namespace
}  // namespace trowel
