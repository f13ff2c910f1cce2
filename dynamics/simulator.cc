#include "dynamics/simulator.h"

#include <cmath>
#include <stdexcept>

#include "dynamics/steady_state.h"

namespace trowel::dynamics {
namespace {

// Steps per sample, or 0 to record every step.
long StepsPerSample(const SimulationOptions& o) {
  if (o.sample_period_s == 0.0) return 1;
  return std::lround(o.sample_period_s / o.step_s);
}

// Number of RK4 steps covering duration_s with steps of at most step_s; the last may be shorter.
long StepCount(double duration_s, double step_s) {
  const double ratio = duration_s / step_s;
  const long whole = std::lround(ratio);
  // Durations that are whole multiples up to rounding take exactly that many full steps.
  if (std::fabs(ratio - whole) <= 1e-9 * std::max(1.0, ratio)) return whole;
  return static_cast<long>(std::ceil(ratio));
}

// Integrates one held command over duration_s from *s, calling on_step(steps_done, is_last)
// after each step. The only place that decides how a segment is stepped.
template <typename OnStep>
void StepSegment(const Machine& machine, double inertia, const DiscCommand& command,
                 double duration_s, double step_s, State* s, OnStep on_step) {
  const auto discs = ContactsOf(machine, MortarFitOf(machine), command);
  const long steps = StepCount(duration_s, step_s);
  for (long i = 0; i < steps; ++i) {
    const bool last = (i + 1 == steps);
    const double h = last ? duration_s - step_s * static_cast<double>(steps - 1) : step_s;
    *s = Rk4Step(machine, inertia, discs, *s, h);
    on_step(i + 1, last);
  }
}

}  // namespace

bool SimulationOptions::IsValid(std::string* error) const {
  if (!std::isfinite(step_s) || !(step_s > 0.0)) {
    if (error) *error = "step_s must be a positive number";
    return false;
  }
  if (!std::isfinite(sample_period_s) || sample_period_s < 0.0) {
    if (error) *error = "sample_period_s must be zero or a positive number";
    return false;
  }
  if (sample_period_s > 0.0) {
    const double ratio = sample_period_s / step_s;
    if (ratio < 1.0 - 1e-9 || std::fabs(ratio - std::round(ratio)) > 1e-9 * ratio) {
      if (error) *error = "sample_period_s must be a whole multiple of step_s";
      return false;
    }
  }
  return true;
}

State Propagate(const Machine& machine, const State& start, const DiscCommand& command,
                double duration_s, double step_s) {
  State s = start;
  StepSegment(machine, machine.YawInertia(), command, duration_s, step_s, &s, [](long, bool) {});
  return s;
}

std::vector<Sample> Simulate(const Machine& machine, const State& start,
                             const std::vector<HeldCommand>& schedule,
                             const SimulationOptions& options) {
  return Simulate(machine, start, schedule, options, 0.0);
}

bool ValidateSchedule(const Machine& machine, const std::vector<HeldCommand>& schedule,
                      std::string* error) {
  for (size_t k = 0; k < schedule.size(); ++k) {
    const double d = schedule[k].duration_s;
    std::string why;
    if (!std::isfinite(d) || d < 0.0) why = "duration_s must be a non-negative number";
    if (why.empty() && ValidateCommand(machine, schedule[k].command, &why)) continue;
    if (error) *error = "segment " + std::to_string(k) + ": " + why;
    return false;
  }
  return true;
}

std::vector<Sample> Simulate(const Machine& machine, const State& start,
                             const std::vector<HeldCommand>& schedule,
                             const SimulationOptions& options, double t0_s) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("simulation options: " + error);
  if (!ValidateSchedule(machine, schedule, &error)) throw std::invalid_argument(error);

  const double inertia = machine.YawInertia();
  const long every = StepsPerSample(options);
  std::vector<Sample> samples;
  long total_steps = 0;
  for (const HeldCommand& held : schedule)
    total_steps += StepCount(held.duration_s, options.step_s);
  samples.reserve(static_cast<size_t>(total_steps / every) + schedule.size() + 1);
  State s = start;
  double t0 = t0_s;
  const DiscCommand first = schedule.empty() ? IdleCommand(machine) : schedule.front().command;
  samples.push_back({t0, s, first});
  for (size_t k = 0; k < schedule.size(); ++k) {
    const HeldCommand& held = schedule[k];
    // The command recorded with a segment's end sample is the next one in force.
    const DiscCommand& next = (k + 1 < schedule.size()) ? schedule[k + 1].command : held.command;
    StepSegment(
        machine, inertia, held.command, held.duration_s, options.step_s, &s,
        [&](long done, bool last) {
          if (last) {
            // Boundary times are sums of durations, not of steps, so they do not drift.
            samples.push_back({t0 + held.duration_s, s, next});
          } else if (done % every == 0) {
            samples.push_back({t0 + options.step_s * static_cast<double>(done), s, held.command});
          }
        });
    t0 += held.duration_s;
  }
  return samples;
}

}  // namespace trowel::dynamics
