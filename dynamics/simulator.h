// The rigid-body simulator: plays a schedule of held disc commands from a start pose.
//
// Fixed-step classical RK4 on the six states of docs/dynamics-model.md ("The rigid body"),
// commands held piecewise constant. Each command segment is integrated from its own start in
// steps of `step_s`, the last step of a segment shortened so that the segment ends exactly on its
// boundary. So replaying one segment from the state sampled at its start reproduces, bit for bit,
// the state sampled at its end: the property plans are checked by.
#pragma once

#include <string>
#include <vector>

#include "dynamics/machine.h"
#include "dynamics/model.h"

namespace trowel::dynamics {

using State = BodyState<double>;

struct HeldCommand {
  DiscCommand command;
  double duration_s = 0.0;
};

struct SimulationOptions {
  double step_s = 0.01;  // RK4 step; the seed paper used 0.01 s
  // Time between recorded samples; a whole multiple of step_s. 0 records every step. Segment
  // boundaries are always recorded.
  double sample_period_s = 0.0;

  bool IsValid(std::string* error) const;
};

struct Sample {
  double t_s = 0.0;
  State state;
  // The command in force from this sample on (at the last sample: the last command).
  DiscCommand command;
};

// Whether every segment of the schedule can be played: a finite, non-negative duration and a
// command passing ValidateCommand. Else false with "segment K: " and the reason in *error.
bool ValidateSchedule(const Machine& machine, const std::vector<HeldCommand>& schedule,
                      std::string* error);

// Simulates the schedule. Throws std::invalid_argument (message naming the segment and field)
// when the options are invalid ("simulation options: " + the reason) or the schedule is
// (ValidateSchedule's message): bad input is for callers to reject first, with their own message.
std::vector<Sample> Simulate(const Machine& machine, const State& start,
                             const std::vector<HeldCommand>& schedule,
                             const SimulationOptions& options = {});
// As above, with the schedule starting at t0_s instead of 0. Segments are stepped from their own
// start, so a schedule played in pieces, each piece from the last sample of the one before and
// at its time, gives the samples of the whole schedule bit for bit (less each piece's first
// sample, which repeats the last one; the command recorded there is the next piece's first).
std::vector<Sample> Simulate(const Machine& machine, const State& start,
                             const std::vector<HeldCommand>& schedule,
                             const SimulationOptions& options, double t0_s);

// Integrates one held command for duration_s with the simulator's stepping, without recording.
State Propagate(const Machine& machine, const State& start, const DiscCommand& command,
                double duration_s, double step_s = 0.01);

}  // namespace trowel::dynamics
