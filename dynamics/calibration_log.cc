#include "dynamics/calibration_log.h"

#include <sstream>

#include "dynamics/csv.h"

namespace trowel::dynamics {
namespace {

std::string Number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace

std::optional<CalibrationRun> ParseCalibrationLog(const std::string& text,
                                                  const std::string& source, std::string* error) {
  std::string message;
  const auto table = ParseCsv(text, source, &message);
  if (!table) {
    if (error) *error = message;
    return std::nullopt;
  }
  return CalibrationRunOf(*table, error);
}

std::optional<CalibrationRun> CalibrationRunOf(const CsvTable& table, std::string* error) {
  const std::string& source = table.source;
  std::string message;
  const char* const names[] = {"t_s",        "x_m",        "y_m",          "heading_rad",
                               "theta1_rad", "theta2_rad", "omega1_radps", "omega2_radps"};
  int columns[std::size(names)];
  for (size_t i = 0; i < std::size(names); ++i) {
    columns[i] = RequireCsvColumn(table, names[i], &message);
    if (columns[i] < 0) {
      if (error) *error = message;
      return std::nullopt;
    }
  }
  if (table.rows.empty()) {
    if (error) *error = source + ": no samples (header only)";
    return std::nullopt;
  }

  CalibrationRun run;
  run.source = source;
  run.samples.reserve(table.rows.size());
  for (const CsvRow& row : table.rows) {
    double v[std::size(names)];
    for (size_t i = 0; i < std::size(names); ++i) {
      if (!CsvNumber(table, row, columns[i], &v[i], &message)) {
        if (error) *error = message;
        return std::nullopt;
      }
    }
    const std::string where = source + " line " + std::to_string(row.line) + ": ";
    LogSample s;
    s.line = row.line;
    s.t_s = v[0];
    s.x_m = v[1];
    s.y_m = v[2];
    s.heading_rad = v[3];
    s.command = {v[4], v[5], v[6], v[7]};
    if (!run.samples.empty()) {
      const LogSample& previous = run.samples.back();
      if (s.t_s < previous.t_s) {
        if (error)
          *error = where + "t_s = " + Number(s.t_s) + " goes back in time (line " +
                   std::to_string(previous.line) + " has t_s = " + Number(previous.t_s) + ")";
        return std::nullopt;
      }
      if (s.t_s == previous.t_s) {
        if (error)
          *error = where + "t_s = " + Number(s.t_s) + " repeats the time of line " +
                   std::to_string(previous.line);
        return std::nullopt;
      }
    }
    if (!(s.command.omega1_radps * s.command.omega2_radps < 0.0)) {
      if (error)
        *error = where +
                 "omega1_radps and omega2_radps must be non-zero and of opposite sign "
                 "(counter-rotating discs)";
      return std::nullopt;
    }
    run.samples.push_back(s);
  }
  return run;
}

}  // namespace trowel::dynamics
