// Runs the real `trowel` binary for CLI tests and captures what it printed.
#pragma once

#include <string>
#include <vector>

namespace trowel::testing {

struct RunResult {
  int exit_code = -1;  // the process's exit status; -1 if it died from a signal
  std::string out;     // standard output
  std::string err;     // standard error
};

// Runs a program (argv[0] a path; no shell involved) with `environment` entries added to this
// process's environment, stdin from /dev/null, and waits for it.
RunResult RunProgram(const std::vector<std::string>& argv,
                     const std::vector<std::string>& environment = {});

// Runs `trowel args...` (no shell involved) and waits for it.
RunResult RunTrowel(const std::vector<std::string>& args);

// Path of a file in the source tree, e.g. SourcePath("maps/rectangle.geojson").
std::string SourcePath(const std::string& relative);

// Number of lines in a string (a trailing newline does not start a new line).
int LineCount(const std::string& text);

}  // namespace trowel::testing
