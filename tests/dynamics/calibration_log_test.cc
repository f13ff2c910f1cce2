// The calibration-log reader (dynamics/calibration_log.h): the contract's columns, extra columns
// ignored, and a message naming file and line for each kind of bad row.
#include "dynamics/calibration_log.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "tests/support/run_trowel.h"

namespace trowel::dynamics {
namespace {

using testing::SourcePath;

const char kHeader[] = "t_s,x_m,y_m,heading_rad,theta1_rad,theta2_rad,omega1_radps,omega2_radps\n";

std::string ErrorOf(const std::string& text, const std::string& source = "run.csv") {
  std::string error;
  EXPECT_FALSE(ParseCalibrationLog(text, source, &error));
  return error;
}

// The message for a bad log of tests/data/logs, named by its file name.
std::string FileErrorOf(const std::string& fixture) {
  std::ifstream in(SourcePath("tests/data/logs/" + fixture), std::ios::binary);
  EXPECT_TRUE(in) << fixture;
  std::ostringstream text;
  text << in.rdbuf();
  return ErrorOf(text.str(), fixture);
}

TEST(CalibrationLog, ReadsSamplesAndIgnoresExtraColumns) {
  // Column order is free and extra columns (those `trowel simulate` appends) are ignored.
  const std::string text =
      "u_mps,t_s,x_m,y_m,heading_rad,theta1_rad,theta2_rad,omega1_radps,omega2_radps,note\n"
      "9,0,1,2,0.5,0.05,-0.04,3.1,-3.2,7\n"
      "\n"
      "9,0.1,1.1,2.05,0.51,0.03,-0.02,1.5,-1.6,7\n";
  std::string error;
  const auto run = ParseCalibrationLog(text, "sim.csv", &error);
  ASSERT_TRUE(run) << error;
  EXPECT_EQ(run->source, "sim.csv");
  ASSERT_EQ(run->samples.size(), 2u);
  const LogSample& s = run->samples[1];
  EXPECT_EQ(s.line, 4);  // the blank line counts
  EXPECT_DOUBLE_EQ(s.t_s, 0.1);
  EXPECT_DOUBLE_EQ(s.x_m, 1.1);
  EXPECT_DOUBLE_EQ(s.y_m, 2.05);
  EXPECT_DOUBLE_EQ(s.heading_rad, 0.51);
  EXPECT_DOUBLE_EQ(s.command.theta1_rad, 0.03);
  EXPECT_DOUBLE_EQ(s.command.theta2_rad, -0.02);
  EXPECT_DOUBLE_EQ(s.command.omega1_radps, 1.5);
  EXPECT_DOUBLE_EQ(s.command.omega2_radps, -1.6);
}

TEST(CalibrationLog, GapsInTimeAreAllowed) {
  std::string error;
  const auto run = ParseCalibrationLog(std::string(kHeader) +
                                           "0,0,0,0,0,0,3,-3\n"
                                           "0.1,0,0,0,0,0,3,-3\n"
                                           "7.5,0,0,0,0,0,3,-3\n",
                                       "gap.csv", &error);
  ASSERT_TRUE(run) << error;
  EXPECT_EQ(run->samples.size(), 3u);
}

TEST(CalibrationLog, BadFilesNameFileAndLine) {
  EXPECT_EQ(FileErrorOf("missing_column.csv"), "missing_column.csv: missing column theta2_rad");
  EXPECT_EQ(FileErrorOf("text_in_number.csv"),
            "text_in_number.csv line 4, column y_m: 'abc' is not a number");
  EXPECT_EQ(FileErrorOf("time_backwards.csv"),
            "time_backwards.csv line 5: t_s = 0.15 goes back in time (line 4 has t_s = 0.2)");
  EXPECT_EQ(FileErrorOf("empty.csv"), "empty.csv: empty file (no header row)");
  EXPECT_EQ(FileErrorOf("header_only.csv"), "header_only.csv: no samples (header only)");
}

TEST(CalibrationLog, OtherBadRows) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,0,0,0,3,-3\n0,1,0,0,0,0,3,-3\n"),
            "run.csv line 3: t_s = 0 repeats the time of line 2");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,0,0,0,3,3\n"),
            "run.csv line 2: omega1_radps and omega2_radps must be non-zero and of opposite sign "
            "(counter-rotating discs)");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,0,0,0,3,-3\n0.1,0,0,0,0,3,-3\n"),
            "run.csv line 3: 7 fields, but the header has 8");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,inf,0,0,3,-3\n"),
            "run.csv line 2, column heading_rad: 'inf' is not a finite number");
}

}  // namespace
}  // namespace trowel::dynamics
