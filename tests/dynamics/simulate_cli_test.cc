// `trowel simulate` through the real binary on real files.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "dynamics/csv.h"
#include "dynamics/machine.h"
#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel {
namespace {

using testing::FileExists;
using testing::ReadFile;
using testing::RunTrowel;
using testing::TempDir;

dynamics::CsvTable ReadLog(const std::string& path) {
  std::string error;
  auto table = dynamics::ParseCsv(ReadFile(path), path, &error);
  EXPECT_TRUE(table) << error;
  return table.value_or(dynamics::CsvTable{});
}

double LastValue(const dynamics::CsvTable& t, const std::string& column) {
  return std::stod(t.rows.back().fields[static_cast<size_t>(t.Column(column))]);
}

TEST(SimulateCli, PaperStraightLineWritesLogAndPicture) {
  TempDir dir;
  const auto r = RunTrowel({"simulate", "--theta1-deg", "3", "--theta2-deg", "-3", "-o",
                            dir.File("line.csv"), "--svg", dir.File("line.svg")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto log = ReadLog(dir.File("line.csv"));
  const std::vector<std::string> header = {
      "t_s",          "x_m",          "y_m",   "heading_rad", "theta1_rad", "theta2_rad",
      "omega1_radps", "omega2_radps", "u_mps", "w_mps",       "omega_radps"};
  EXPECT_EQ(log.header, header);
  ASSERT_EQ(log.rows.size(), 1001u);
  EXPECT_NEAR(LastValue(log, "t_s"), 10.0, 1e-9);
  EXPECT_NEAR(LastValue(log, "u_mps"), 0.86650, 1e-5);
  EXPECT_NEAR(LastValue(log, "theta1_rad"), 3 * dynamics::kPi / 180, 1e-9);
  const std::string svg = ReadFile(dir.File("line.svg"));
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("Yaw rate"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(r.out.find("u = 0.86650 m/s"), std::string::npos) << r.out;
}

TEST(SimulateCli, ScheduleMachineStartAndSampling) {
  TempDir dir;
  dynamics::Machine m;
  m.name = "slow discs";
  m.disc_speed_radps = {dynamics::kPi / 2, -dynamics::kPi / 2};
  dir.Write("machine.json", dynamics::MachineToJson(m));
  dir.Write("schedule.csv",
            "duration_s,theta1_rad,theta2_rad\n1.05,0.05,-0.05\n2,0.03,0.03\n0.95,-0.02,-0.05\n");
  const auto r = RunTrowel({"simulate", "--machine", dir.File("machine.json"), "--commands",
                            dir.File("schedule.csv"), "--sample-period-s", "0.1", "--start-x-m",
                            "2", "--start-heading-deg", "90", "-o", dir.File("run.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto log = ReadLog(dir.File("run.csv"));
  // 0, 0.1, … with the boundaries at 1.05 and 3.05 added: 41 regular samples + 1 boundary.
  EXPECT_EQ(log.rows.size(), 42u);
  EXPECT_NEAR(std::stod(log.rows.front().fields[1]), 2.0, 1e-12);
  EXPECT_NEAR(std::stod(log.rows.front().fields[3]), dynamics::kPi / 2, 1e-9);
  EXPECT_NEAR(std::stod(log.rows.front().fields[6]), dynamics::kPi / 2, 1e-9);
  EXPECT_NEAR(LastValue(log, "t_s"), 4.0, 1e-9);
  EXPECT_NEAR(LastValue(log, "theta2_rad"), -0.05, 1e-12);
}

TEST(SimulateCli, NoiseIsSeededAndOnlyTouchesThePose) {
  TempDir dir;
  auto run = [&](const std::string& name, const std::string& seed) {
    const auto r =
        RunTrowel({"simulate", "--theta1-deg", "2", "--theta2-deg", "-1", "--duration-s", "5",
                   "--sample-period-s", "0.1", "--pose-noise-m", "0.01", "--heading-noise-deg", "1",
                   "--outlier-fraction", "0.05", "--seed", seed, "-o", dir.File(name)});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return ReadLog(dir.File(name));
  };
  const auto a = run("a.csv", "7"), b = run("b.csv", "7"), c = run("c.csv", "8");
  EXPECT_EQ(ReadFile(dir.File("a.csv")), ReadFile(dir.File("b.csv")));
  EXPECT_NE(ReadFile(dir.File("a.csv")), ReadFile(dir.File("c.csv")));
  ASSERT_TRUE(RunTrowel({"simulate", "--theta1-deg", "2", "--theta2-deg", "-1", "--duration-s", "5",
                         "--sample-period-s", "0.1", "-o", dir.File("clean.csv")})
                  .exit_code == 0);
  const auto clean = ReadLog(dir.File("clean.csv"));
  int outliers = 0;
  for (size_t i = 0; i < clean.rows.size(); ++i) {
    const double dx = std::stod(a.rows[i].fields[1]) - std::stod(clean.rows[i].fields[1]);
    const double dy = std::stod(a.rows[i].fields[2]) - std::stod(clean.rows[i].fields[2]);
    if (std::hypot(dx, dy) > 0.3) ++outliers;
    EXPECT_EQ(a.rows[i].fields[8], clean.rows[i].fields[8]);  // u_mps: the truth, untouched
    EXPECT_EQ(a.rows[i].fields[4], clean.rows[i].fields[4]);  // commands untouched
  }
  EXPECT_GT(outliers, 0);
  EXPECT_LT(outliers, 8);
}

// Each bad input: exit non-zero, exactly one line on stderr, no output file.
struct BadCase {
  std::string name;
  std::vector<std::string> args;  // "{dir}" is replaced by the temporary directory
  std::string message;            // expected stderr line, without "error: " and the newline
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class SimulateCliBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(SimulateCliBadInput, OneLineNonZeroExitNoOutput) {
  TempDir dir;
  dynamics::Machine negative_mass;
  negative_mass.mass_kg = -1.0;
  dir.Write("bad_machine.json", dynamics::MachineToJson(negative_mass));
  dir.Write("bad_schedule.csv", "duration_s,theta1_rad,theta2_rad\n1,0.01,-0.01\n2,abc,0\n");
  dir.Write("steep_schedule.csv", "duration_s,theta1_rad,theta2_rad\n1,0.01,-0.01\n2,0.07,0\n");
  dir.Write("no_theta2.csv", "duration_s,theta1_rad\n1,0.01\n");
  std::vector<std::string> args;
  for (std::string a : GetParam().args) {
    const auto at = a.find("{dir}");
    if (at != std::string::npos) a.replace(at, 5, dir.path());
    args.push_back(a);
  }
  const auto before = dir.Entries();
  const auto r = RunTrowel(args);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(testing::LineCount(r.err), 1) << r.err;
  std::string expected = "error: " + GetParam().message + "\n";
  for (auto at = expected.find("{dir}"); at != std::string::npos; at = expected.find("{dir}"))
    expected.replace(at, 5, dir.path());
  EXPECT_EQ(r.err, expected);
  EXPECT_EQ(dir.Entries(), before) << "an output file was written";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, SimulateCliBadInput,
    ::testing::Values(
        BadCase{"TiltBeyondLimit",
                {"simulate", "--theta1-deg", "4", "--theta2-deg", "-3", "-o", "{dir}/o.csv",
                 "--svg", "{dir}/o.svg"},
                "theta1_rad = 0.0698132 rad (4 deg) exceeds the push-rod tilt limit of 0.0610865 "
                "rad (3.5 deg)"},
        BadCase{"TiltBeyondModel",
                {"simulate", "--theta1-deg", "0", "--theta2-deg", "-6", "-o", "{dir}/o.csv"},
                "theta2_rad = -0.10472 rad (-6 deg) exceeds the push-rod tilt limit of 0.0610865 "
                "rad (3.5 deg)"},
        BadCase{"NanTilt",
                {"simulate", "--theta1-deg", "nan", "--theta2-deg", "0", "-o", "{dir}/o.csv"},
                "theta1_rad must be a finite number"},
        BadCase{"BadMachine",
                {"simulate", "--machine", "{dir}/bad_machine.json", "--theta1-deg", "1",
                 "--theta2-deg", "-1", "-o", "{dir}/o.csv"},
                "{dir}/bad_machine.json: machine profile key \"mass_kg\": must be greater than 0, "
                "got -1"},
        BadCase{"MissingMachine",
                {"simulate", "--machine", "{dir}/none.json", "--theta1-deg", "1", "--theta2-deg",
                 "-1", "-o", "{dir}/o.csv"},
                "{dir}/none.json: cannot open machine profile"},
        BadCase{"TextInSchedule",
                {"simulate", "--commands", "{dir}/bad_schedule.csv", "-o", "{dir}/o.csv"},
                "{dir}/bad_schedule.csv line 3, column theta1_rad: 'abc' is not a number"},
        BadCase{"SteepSchedule",
                {"simulate", "--commands", "{dir}/steep_schedule.csv", "-o", "{dir}/o.csv"},
                "{dir}/steep_schedule.csv line 3: theta1_rad = 0.07 rad (4.0107 deg) exceeds the "
                "push-rod tilt limit of 0.0610865 rad (3.5 deg)"},
        BadCase{"ScheduleMissingColumn",
                {"simulate", "--commands", "{dir}/no_theta2.csv", "-o", "{dir}/o.csv"},
                "{dir}/no_theta2.csv: missing column theta2_rad"},
        BadCase{"BothModes",
                {"simulate", "--commands", "{dir}/bad_schedule.csv", "--theta1-deg", "1",
                 "--theta2-deg", "1", "-o", "{dir}/o.csv"},
                "give either --theta1-deg/--theta2-deg or --commands, not both"},
        BadCase{"OneTilt",
                {"simulate", "--theta1-deg", "1", "-o", "{dir}/o.csv"},
                "give both --theta1-deg and --theta2-deg"},
        BadCase{"NegativeDuration",
                {"simulate", "--theta1-deg", "1", "--theta2-deg", "-1", "--duration-s", "-2", "-o",
                 "{dir}/o.csv"},
                "--duration-s must be a positive number"},
        BadCase{"BadSamplePeriod",
                {"simulate", "--theta1-deg", "1", "--theta2-deg", "-1", "--sample-period-s",
                 "0.015", "-o", "{dir}/o.csv"},
                "--sample-period-s must be a whole multiple of --step-s"},
        BadCase{
            "UnwritableOutput",
            {"simulate", "--theta1-deg", "1", "--theta2-deg", "-1", "-o", "{dir}/missing/o.csv"},
            "{dir}/missing/o.csv: cannot write there: the folder {dir}/missing does not exist"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

}  // namespace
}  // namespace trowel
