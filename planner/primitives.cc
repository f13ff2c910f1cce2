#include "planner/primitives.h"

#include <cmath>
#include <stdexcept>

namespace trowel::planner {
namespace {

using dynamics::DiscCommand;
using dynamics::Primitive;
using dynamics::State;

DiscCommand MustAllocate(const dynamics::Machine& m, double u_mps, double omega_radps) {
  std::string error;
  const auto command = dynamics::Allocate(m, u_mps, omega_radps, &error);
  if (!command) throw std::invalid_argument("primitive command: " + error);
  return *command;
}

// d/dt1 of the amount covered by BangBang(t1): w·(1 − e/(2 − e)), e = e^{−t1/τ}.
double AmountRate(double t1_s, double w, double tau_s) {
  const double e = std::exp(-t1_s / tau_s);
  return w * (1.0 - e / (2.0 - e));
}

struct Phase {
  DiscCommand command;
  double duration_s;
  Primitive primitive;
};

State PlayPhases(const dynamics::Machine& m, State s, const std::vector<Phase>& phases,
                 double step_s) {
  for (const Phase& p : phases) s = dynamics::Propagate(m, s, p.command, p.duration_s, step_s);
  return s;
}

}  // namespace

const char* SegmentRoleName(SegmentRole role) {
  switch (role) {
    case SegmentRole::kLane:
      return "lane";
    case SegmentRole::kTurn:
      return "turn";
    case SegmentRole::kTransit:
      return "transit";
  }
  return "?";
}

double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * dynamics::kPi);
  if (a <= -dynamics::kPi) a += 2.0 * dynamics::kPi;
  return a;
}

double BangBangBrakeTime(double t1_s, double tau_s) {
  return tau_s * std::log(2.0 - std::exp(-t1_s / tau_s));
}

double BangBangSwitchTime(double amount, double w, double tau_s) {
  if (!(amount > 0.0)) return 0.0;
  // amount/w = t1 − τ·ln(2 − e^{−t1/τ}) is increasing in t1 and tends to t1 − τ·ln 2; Newton from
  // the long-move asymptote (or the short-move estimate √(2·amount·τ/w)) converges in a few steps.
  const double target = amount / w;
  double t1 = std::max(target + tau_s * std::log(2.0), std::sqrt(2.0 * target * tau_s));
  for (int i = 0; i < 60; ++i) {
    const double f = t1 - BangBangBrakeTime(t1, tau_s) - target;
    const double step = f / (AmountRate(t1, w, tau_s) / w);
    t1 = std::max(t1 - step, 0.5 * t1);
    if (std::fabs(step) < 1e-15 * std::max(1.0, t1)) break;
  }
  return t1;
}

Executor::Executor(const dynamics::Machine& machine, const State& start, double step_s)
    : machine_(machine), step_s_(step_s), state_(start) {
  std::string error;
  if (!dynamics::ValidateMachine(machine, &error)) throw std::invalid_argument(error);
  v_max_mps_ = dynamics::MaxSpeed(machine);
  yaw_max_radps_ = dynamics::MaxYawRate(machine);
  forward_ = MustAllocate(machine, v_max_mps_, 0.0);
  backward_ = MustAllocate(machine, -v_max_mps_, 0.0);
  turn_left_ = MustAllocate(machine, 0.0, yaw_max_radps_);
  turn_right_ = MustAllocate(machine, 0.0, -yaw_max_radps_);
  surge_tau_s_ = dynamics::TimeConstantsOf(machine, forward_).surge_s;
  yaw_tau_s_ = dynamics::TimeConstantsOf(machine, turn_left_).yaw_s;
}

void Executor::Hold(const DiscCommand& command, double duration_s, Primitive primitive,
                    SegmentRole role, int pass) {
  if (!(duration_s > 0.0)) return;
  if (recording_) {
    // The segment's samples from the state it starts in, at its start time: the simulator steps
    // each segment from its own start, so these are the samples of the whole plan.
    const std::vector<dynamics::Sample> more =
        dynamics::Simulate(machine_, state_, {{command, duration_s}}, sampling_, time_s_);
    samples_.back().command = command;
    samples_.insert(samples_.end(), more.begin() + 1, more.end());
    state_ = samples_.back().state;
  } else {
    state_ = dynamics::Propagate(machine_, state_, command, duration_s, step_s_);
  }
  segments_.push_back({primitive, role, pass, time_s_, duration_s, command});
  time_s_ += duration_s;
}

void Executor::RecordSamples(double sample_period_s) {
  if (!segments_.empty())
    throw std::invalid_argument("RecordSamples: segments have been laid already");
  const dynamics::SimulationOptions sampling{step_s_, sample_period_s};
  std::string error;
  if (!sampling.IsValid(&error)) throw std::invalid_argument("RecordSamples: " + error);
  recording_ = true;
  sampling_ = sampling;
  samples_ = {{time_s_, state_, dynamics::IdleCommand(machine_)}};
}

void Executor::RotateTo(double heading_rad, SegmentRole role, int pass) {
  RotateBy(WrapAngle(heading_rad - state_.heading_rad), role, pass);
}

void Executor::RotateBy(double angle, SegmentRole role, int pass) {
  if (!std::isfinite(angle)) throw std::invalid_argument("RotateBy: angle_rad must be finite");
  if (std::fabs(angle) < 1e-9) return;
  const double target = state_.heading_rad + angle;
  const DiscCommand& go = angle > 0 ? turn_left_ : turn_right_;
  const DiscCommand& stop = angle > 0 ? turn_right_ : turn_left_;
  double t1 = BangBangSwitchTime(std::fabs(angle), yaw_max_radps_, yaw_tau_s_);
  auto phases = [&](double switch_s) {
    return std::vector<Phase>{{go, switch_s, Primitive::kRotate},
                              {stop, BangBangBrakeTime(switch_s, yaw_tau_s_), Primitive::kRotate}};
  };
  // One Newton step on what the simulator actually gives.
  const State trial = PlayPhases(machine_, state_, phases(t1), step_s_);
  const double error = target - trial.heading_rad;
  t1 += (angle > 0 ? error : -error) / AmountRate(t1, yaw_max_radps_, yaw_tau_s_);
  for (const Phase& p : phases(t1)) Hold(p.command, p.duration_s, p.primitive, role, pass);
}

void Executor::Advance(double distance_m, double speed_mps, SegmentRole role, int pass) {
  if (!std::isfinite(distance_m) || distance_m < 0.0)
    throw std::invalid_argument("Advance: distance_m must be a non-negative number");
  if (!(speed_mps > 0.0) || speed_mps > v_max_mps_ * (1.0 + 1e-12))
    throw std::invalid_argument("Advance: speed_mps must be in (0, v_max]");
  if (distance_m < 1e-9) return;
  const double tau = surge_tau_s_, v = v_max_mps_;
  const bool cruise = speed_mps < v * (1.0 - 1e-9);
  const double accel_s = cruise ? tau * std::log(v / (v - speed_mps)) : 0.0;
  const double brake_s = cruise ? tau * std::log((speed_mps + v) / v) : 0.0;
  const double shortest_cruise_m = v * (accel_s - brake_s);
  const bool with_cruise = cruise && distance_m > shortest_cruise_m;
  const DiscCommand hold = with_cruise ? MustAllocate(machine_, speed_mps, 0.0) : forward_;

  // The free parameter: the cruise time, or the switch time of a plain bang-bang.
  double free_s = with_cruise ? (distance_m - shortest_cruise_m) / speed_mps
                              : BangBangSwitchTime(distance_m, v, tau);
  auto phases = [&](double x) {
    if (with_cruise)
      return std::vector<Phase>{{forward_, accel_s, Primitive::kLine},
                                {hold, x, Primitive::kLine},
                                {backward_, brake_s, Primitive::kLine}};
    return std::vector<Phase>{{forward_, x, Primitive::kLine},
                              {backward_, BangBangBrakeTime(x, tau), Primitive::kLine}};
  };
  const double c = std::cos(state_.heading_rad), s = std::sin(state_.heading_rad);
  const State trial = PlayPhases(machine_, state_, phases(free_s), step_s_);
  const double covered = (trial.x_m - state_.x_m) * c + (trial.y_m - state_.y_m) * s;
  const double rate = with_cruise ? speed_mps : AmountRate(free_s, v, tau);
  free_s = std::max(0.0, free_s + (distance_m - covered) / rate);
  for (const Phase& p : phases(free_s)) Hold(p.command, p.duration_s, p.primitive, role, pass);
}

void Executor::MoveTo(Point target, double speed_mps, SegmentRole role, int pass) {
  const double dx = target.x_m - state_.x_m, dy = target.y_m - state_.y_m;
  const double distance = std::hypot(dx, dy);
  if (distance < 1e-6) return;
  RotateTo(std::atan2(dy, dx), role, pass);
  // Measure again after the rotation (it leaves the centre where it was, to rounding).
  const double dx2 = target.x_m - state_.x_m, dy2 = target.y_m - state_.y_m;
  Advance(dx2 * std::cos(state_.heading_rad) + dy2 * std::sin(state_.heading_rad), speed_mps, role,
          pass);
}

}  // namespace trowel::planner
