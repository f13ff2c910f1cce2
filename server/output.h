// How the CLI fails and how it writes files.
//
// A subcommand reports bad input by throwing `CommandError`; `main` prints its message as one
// line on stderr and exits with status 1. Output files are written only after every input has
// been read and checked, and each through `WriteFileAtomically`, so a failed run leaves no
// half-written file behind.
#pragma once

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace trowel::cli {

class CommandError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Exit statuses of `trowel`: 0 done (a complete plan, a check passed); 1 bad input (CommandError);
// 3 `trowel check` found the plan wanting; 4 `trowel plan` wrote a plan that is incomplete.
inline constexpr int kCheckFailed = 3;
inline constexpr int kPlanIncomplete = 4;

// A check that ran and found the input wanting, or a plan written but incomplete: the summary is
// already printed, main only exits with this status.
class CheckFailed : public std::exception {
 public:
  explicit CheckFailed(int status) : status_(status) {}
  int status() const { return status_; }
  const char* what() const noexcept override { return "check failed"; }

 private:
  int status_;
};

// Reads a whole file; throws CommandError naming the path if it cannot.
std::string ReadTextFile(const std::string& path);

// A file to be written, held in memory until CommitAll.
// A plan file may be gzip'd (a name ending in .gz when written; gzip's magic bytes when read):
// the same JSON in about a sixth of the bytes (the warehouse bay's plan: 21.1 MB, 3.7 MB gzip'd).
bool EndsWithGz(const std::string& path);
std::string Gzipped(const std::string& text);
// `bytes` as they were read from `source`: ungzipped if they are gzip data, else as they are.
// @throws CommandError naming `source` for gzip data that does not decompress whole.
std::string Ungzipped(const std::string& bytes, const std::string& source);

struct PendingFile {
  std::string path;
  std::string contents;
};

// Writes each file to a temporary sibling and renames it into place, so readers never see a
// partial file. Throws CommandError naming the path on failure, after removing any temporary.
void WriteFileAtomically(const std::string& path, const std::string& contents);

// Refuses, before any work, an output path that cannot be written: a folder, or one in a folder
// that does not exist or is not writable (empty paths are outputs not asked for).
// @throws CommandError naming the path.
void CheckWritable(const std::vector<std::string>& paths);

// Writes all files; if any fails, those already renamed are removed again, so a run writes all of
// its outputs or none.
void CommitAll(const std::vector<PendingFile>& files);

// A progress bar on stderr, drawn only on a terminal so logs and pipes stay clean.
class ProgressBar {
 public:
  ProgressBar() : enabled_(::isatty(STDERR_FILENO) == 1) {}
  ~ProgressBar() {
    if (enabled_ && drawn_) std::fprintf(stderr, "\n");
  }
  bool Update(double fraction, const std::string& stage) {
    if (!enabled_) return true;
    // The planner polls thousands of times a plan (planner/plan.h): redraw on a change only.
    const long percent = std::lround(fraction * 100);
    if (drawn_ && percent == percent_ && stage == stage_) return true;
    percent_ = percent;
    stage_ = stage;
    const int width = 30, filled = static_cast<int>(std::lround(fraction * width));
    std::fprintf(stderr, "\r[%s%s] %3d%% %-24s", std::string(filled, '#').c_str(),
                 std::string(width - filled, ' ').c_str(),
                 static_cast<int>(std::lround(fraction * 100)), stage.c_str());
    std::fflush(stderr);
    drawn_ = true;
    return true;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
  long percent_ = -1;
  std::string stage_;
};

}  // namespace trowel::cli
