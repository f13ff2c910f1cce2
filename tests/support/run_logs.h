// Logs of executed runs made from a plan, for the tests of `trowel resume`: what a tracking
// system would have recorded had the machine driven the plan up to an interruption.
#pragma once

#include <string>
#include <vector>

namespace trowel::testing {

// What the log maker needs of a plan: its segments (start, pass, commands) and its samples.
struct PlanForLog {
  struct Segment {
    double start_s = 0.0;
    int pass = 0;
    double theta1_rad = 0.0, theta2_rad = 0.0, omega1_radps = 0.0, omega2_radps = 0.0;
  };
  struct Sample {
    double t_s = 0.0, x_m = 0.0, y_m = 0.0, heading_rad = 0.0;
  };
  std::vector<Segment> segments;
  std::vector<Sample> samples;
};

struct RunLogOptions {
  double stop_at_s = 0.0;    // the interruption, on the plan's clock
  double noise_m = 0.005;    // tracking noise (Gaussian, per axis), position
  double noise_rad = 0.005;  // and heading
  int glitch_every = 97;     // every n-th row jumps 1 m aside (0: none); never the last
  // After the interruption, the machine pushed this far to its left (negative: right) and
  // turned by push_turn_rad, over 3 s of rows 0.1 s apart.
  double push_left_m = 0.0;
  double push_turn_rad = 0.0;
  bool with_pass_column = false;
  unsigned seed = 1;
};

// The log as CSV text (docs/formats.md, "Resume log"): one row per sample up to stop_at_s (rows
// at least 0.05 s apart), the commands those of the segment in force. The true last pose (before
// noise) goes in *last_x/y/heading, if given.
std::string MakeRunLog(const PlanForLog& plan, const RunLogOptions& options,
                       double* last_x = nullptr, double* last_y = nullptr,
                       double* last_heading = nullptr);

}  // namespace trowel::testing
