// Calibration logs: measured runs of a trowel, as the calibration reads them.
//
// One CSV file per run, in the layout of docs/formats.md ("Calibration log"):
// `t_s,x_m,y_m,heading_rad,theta1_rad,theta2_rad,omega1_radps,omega2_radps`, one row per sample,
// time increasing. The pose is what the tracking system measured (site frame, metres, heading
// CCW from +x); the disc columns are the commands in force from that row's time on. Any other
// column is ignored, so the output of `trowel simulate` (which appends u_mps, w_mps, omega_radps)
// is a valid log. Gaps in time are allowed.
//
// The reader checks the format and what can be checked without a machine profile (finite
// numbers, time strictly increasing, counter-rotating discs). Whether a logged tilt is inside the
// model's valid range depends on the mortar stiffness, so `Calibrate` checks that. Every message
// names the file and, for a bad row, its line.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "dynamics/csv.h"
#include "dynamics/model.h"

namespace trowel::dynamics {

struct LogSample {
  int line = 0;  // 1-based line of the row in the source, for messages
  double t_s = 0.0;
  double x_m = 0.0;  // measured pose, site frame
  double y_m = 0.0;
  double heading_rad = 0.0;  // may be wrapped or not; calibration compares headings modulo 2π
  DiscCommand command;       // the command in force from t_s on
};

struct CalibrationRun {
  std::string source;  // file name (or any label), for messages and reports
  std::vector<LogSample> samples;
};

// Parses one log. On bad input returns nullopt and writes a message to *error:
//   "<source>: empty file (no header row)", "<source>: missing column theta2_rad",
//   "<source>: no samples (header only)",
//   "<source> line 7, column x_m: 'abc' is not a number",
//   "<source> line 9: t_s = 0.3 goes back in time (line 8 has t_s = 0.4)",
//   "<source> line 9: t_s = 0.4 repeats the time of line 8",
//   "<source> line 4: omega1_radps and omega2_radps must be non-zero and of opposite sign".
std::optional<CalibrationRun> ParseCalibrationLog(const std::string& text,
                                                  const std::string& source, std::string* error);

// The same, of a CSV table already read (ParseCsv): for a reader that needs other columns of it
// too (planner/resume.h, the `pass` column of a resume log).
std::optional<CalibrationRun> CalibrationRunOf(const CsvTable& table, std::string* error);

}  // namespace trowel::dynamics
