// Runs the real `trowel` binary for CLI tests and captures what it printed.
#pragma once

#include <string>
#include <vector>

namespace trowel::testing {

struct RunResult {
  int exit_code = -1;      // the process's exit status; -1 if it died from a signal
  std::string out;         // standard output
  std::string err;         // standard error
  bool timed_out = false;  // killed for running past its time limit
};

// Runs a program (argv[0] a path; no shell involved) with `environment` entries added to this
// process's environment, stdin from /dev/null, and waits for it.
RunResult RunProgram(const std::vector<std::string>& argv,
                     const std::vector<std::string>& environment = {});

// RunProgram, but a program still running after `limit_s` seconds is killed (SIGKILL) and the
// result says `timed_out`: a test of a promised time bound fails instead of hanging.
RunResult RunProgramWithin(double limit_s, const std::vector<std::string>& argv,
                           const std::vector<std::string>& environment = {});

// Runs `trowel args...` (no shell involved) and waits for it.
RunResult RunTrowel(const std::vector<std::string>& args);

// Runs `trowel args...` and kills it after `limit_s` seconds, scaled by kTimeScale.
RunResult RunTrowelWithin(double limit_s, const std::vector<std::string>& args);

// Slack for wall-clock bounds in tests: 1, or 3 in a sanitizer build (TROWEL_SANITIZE), where
// AddressSanitizer and UndefinedBehaviorSanitizer make the same work several times slower. The
// bound a test promises is met by the normal build; this keeps the sanitizer run from failing on
// speed alone while it still catches a hang.
#ifdef TROWEL_SANITIZED
inline constexpr double kTimeScale = 3.0;
#else
inline constexpr double kTimeScale = 1.0;
#endif

// Path of a file in the source tree, e.g. SourcePath("maps/rectangle.geojson").
std::string SourcePath(const std::string& relative);

// Number of lines in a string (a trailing newline does not start a new line).
int LineCount(const std::string& text);

}  // namespace trowel::testing
