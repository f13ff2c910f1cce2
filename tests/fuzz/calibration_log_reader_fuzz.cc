// libFuzzer target: the calibration-log reader (dynamics/calibration_log.h) on arbitrary bytes.
//
// Every input gets a run or a one-line error naming the source. A run that was accepted must
// keep the reader's promises: at least one sample, finite numbers, time strictly increasing,
// counter-rotating discs. A broken promise aborts, so the fuzzer reports it.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "dynamics/calibration_log.h"

namespace {

void Require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "calibration-log reader broke its promise: %s\n", what);
  std::abort();
}

bool AllFinite(const trowel::dynamics::LogSample& s) {
  for (double v : {s.t_s, s.x_m, s.y_m, s.heading_rad, s.command.theta1_rad, s.command.theta2_rad,
                   s.command.omega1_radps, s.command.omega2_radps})
    if (!std::isfinite(v)) return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  const auto run = trowel::dynamics::ParseCalibrationLog(text, "fuzz.csv", &error);
  if (!run) {
    Require(error.rfind("fuzz.csv", 0) == 0, "the message names the source");
    Require(error.find('\n') == std::string::npos, "the message is one line");
    return 0;
  }
  Require(!run->samples.empty(), "a run has samples");
  for (size_t i = 0; i < run->samples.size(); ++i) {
    const auto& s = run->samples[i];
    Require(AllFinite(s), "samples are finite");
    Require(s.command.omega1_radps * s.command.omega2_radps < 0.0, "discs counter-rotate");
    if (i > 0) Require(s.t_s > run->samples[i - 1].t_s, "time increases");
  }
  return 0;
}
