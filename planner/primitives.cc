#include "planner/primitives.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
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

// Three-point turns below this angle are the pivot arc alone (Executor::ThreePointTurn).
constexpr double kArcAlone_rad = 2.0 * dynamics::kPi / 180.0;

// U-turn: braking phase in units of τ_u, and the forward share of the counter-yaw command.
constexpr double kUTurnBrakeTaus = 0.75;
constexpr double kCounterForward = 0.15;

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

// Secant iteration for f(t) = 0 from t_a and t_b, each step kept above a fifth of the last t, for
// at most 20 steps or until |f| ≤ tol; f returns NaN where it cannot be evaluated, which ends the
// iteration. Returns the last t, with f there in *f_t and the secant slope to the one before in
// *slope (0 if none): f was last evaluated at the returned t.
double Secant(const std::function<double(double)>& f, double t_a, double t_b, double tol,
              double* f_t, double* slope) {
  double f_a = f(t_a), f_b = std::isfinite(f_a) ? f(t_b) : f_a;
  *slope = 0.0;
  for (int i = 0; i < 20 && std::isfinite(f_b) && std::fabs(f_b) > tol; ++i) {
    if (!(std::fabs(f_b - f_a) > 1e-15)) break;
    const double t_c = std::max(0.2 * t_b, t_b - f_b * (t_b - t_a) / (f_b - f_a));
    t_a = t_b;
    f_a = f_b;
    t_b = t_c;
    f_b = f(t_b);
  }
  if (std::fabs(t_b - t_a) > 1e-12 && std::isfinite(f_a) && std::isfinite(f_b))
    *slope = (f_b - f_a) / (t_b - t_a);
  *f_t = f_b;
  return t_b;
}

// Plays phases from s at the simulator's step, and says whether every state is allowed.
bool StaysAllowed(const dynamics::Machine& m, State s, const std::vector<Phase>& phases,
                  double step_s, const std::function<bool(const State&)>& allowed) {
  for (const Phase& p : phases)
    for (double t = 0.0; t < p.duration_s - 1e-12; t += step_s) {
      s = dynamics::Propagate(m, s, p.command, std::min(step_s, p.duration_s - t), step_s);
      if (!allowed(s)) return false;
    }
  return true;
}

// A pivot arc from rest: `go` for t1, `stop` (its reverse) until the yaw rate is zero (found to
// the step by stepping, then by bisection within it), and a straight brake (`forward` or
// `backward`, full command: the surge lag in closed form) until the surge is. `sign` is that of
// the yaw rate under `go`. Returns the state at the end and the phases in *phases.
struct ArcCommands {
  DiscCommand go, stop, forward, backward;
  double sign;
};
State PivotArc(const dynamics::Machine& m, const State& from, double t1, const ArcCommands& c,
               double v_max, double surge_tau_s, double step_s, std::vector<Phase>* phases) {
  phases->clear();
  phases->push_back({c.go, t1, Primitive::kArc});
  State s = dynamics::Propagate(m, from, c.go, t1, step_s);
  double t2 = 0.0;
  State before_step = s;
  for (int i = 0; i < 2000 && s.omega_radps * c.sign > 0.0; ++i) {
    before_step = s;
    s = dynamics::Propagate(m, s, c.stop, step_s, step_s);
    t2 += step_s;
  }
  if (t2 > 0.0) {
    double lo = 0.0, hi = step_s;
    for (int i = 0; i < 30; ++i) {
      const double mid = 0.5 * (lo + hi);
      const State q = dynamics::Propagate(m, before_step, c.stop, mid, step_s);
      (q.omega_radps * c.sign > 0.0 ? lo : hi) = mid;
    }
    t2 += hi - step_s;
    s = dynamics::Propagate(m, before_step, c.stop, hi, step_s);
    phases->push_back({c.stop, t2, Primitive::kArc});
  }
  if (std::fabs(s.u_mps) > 1e-9) {
    const double brake = surge_tau_s * std::log((std::fabs(s.u_mps) + v_max) / v_max);
    phases->push_back({s.u_mps > 0 ? c.backward : c.forward, brake, Primitive::kLine});
    s = dynamics::Propagate(m, s, phases->back().command, brake, step_s);
  }
  return s;
}

}  // namespace

const char* SegmentRoleName(SegmentRole role) {
  switch (role) {
    case SegmentRole::kLane:
      return "lane";
    case SegmentRole::kTurn:
      return "turn";
    case SegmentRole::kLift:
      return "lift";
    case SegmentRole::kTransit:
      return "transit";
    case SegmentRole::kWait:
      return "wait";
  }
  return "?";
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

Executor::Executor(const dynamics::Machine& machine, const State& start, double step_s,
                   double start_time_s)
    : machine_(machine), step_s_(step_s), state_(start), time_s_(start_time_s) {
  std::string error;
  if (!dynamics::ValidateMachine(machine, &error)) throw std::invalid_argument(error);
  v_max_mps_ = dynamics::MaxSpeed(machine);
  yaw_max_radps_ = dynamics::MaxYawRate(machine);
  forward_ = MustAllocate(machine, v_max_mps_, 0.0);
  backward_ = MustAllocate(machine, -v_max_mps_, 0.0);
  turn_left_ = MustAllocate(machine, 0.0, yaw_max_radps_);
  turn_right_ = MustAllocate(machine, 0.0, -yaw_max_radps_);
  // The U-turn's counter-yaw: 85 % of the diamond |u| + L·|Ω| ≤ v_max on yaw, the rest forward
  // (the best of the mixes tried on the simulator, by a little).
  counter_left_ =
      MustAllocate(machine, kCounterForward * v_max_mps_, (1.0 - kCounterForward) * yaw_max_radps_);
  counter_right_ = MustAllocate(machine, kCounterForward * v_max_mps_,
                                -(1.0 - kCounterForward) * yaw_max_radps_);
  surge_tau_s_ = dynamics::TimeConstantsOf(machine, forward_).surge_s;
  yaw_tau_s_ = dynamics::TimeConstantsOf(machine, turn_left_).yaw_s;
  // |u| = L·|Ω| = v_max/2: one disc's centre at rest, the other at v_max.
  const double pu = 0.5 * v_max_mps_, pw = 0.5 * yaw_max_radps_;
  pivot_forward_left_ = MustAllocate(machine, pu, pw);
  pivot_forward_right_ = MustAllocate(machine, pu, -pw);
  pivot_back_left_ = MustAllocate(machine, -pu, pw);
  pivot_back_right_ = MustAllocate(machine, -pu, -pw);
}

void Executor::ForbidTurnsInPlace(std::function<bool(const State&)> allowed) {
  if (!allowed) throw std::invalid_argument("ForbidTurnsInPlace: allowed must be callable");
  allowed_ = std::move(allowed);
}

void Executor::Confine(std::function<bool(const State&)> within) {
  if (!within) throw std::invalid_argument("Confine: within must be callable");
  within_ = std::move(within);
}

Moved Executor::Play(const PlanSegment& segment) {
  if (segment.role == SegmentRole::kLift || !(segment.duration_s >= 0.0))
    return Moved::Refused("a lift, or a segment of no duration, is not played");
  return Hold(segment.command, segment.duration_s, segment.primitive, segment.role, segment.pass);
}

Moved Executor::Hold(const DiscCommand& command, double duration_s, Primitive primitive,
                     SegmentRole role, int pass) {
  if (!(duration_s > 0.0)) return {};
  const State* stray = nullptr;
  if (recording_) {
    // The segment's samples from the state it starts in, at its start time: the simulator steps
    // each segment from its own start, so these are the samples of the whole plan.
    const std::vector<dynamics::Sample> more =
        dynamics::Simulate(machine_, state_, {{command, duration_s}}, sampling_, time_s_);
    samples_.back().command = command;
    const size_t first = samples_.size();
    samples_.insert(samples_.end(), more.begin() + 1, more.end());
    state_ = samples_.back().state;
    if (within_)
      for (size_t i = first; i < samples_.size() && !stray; ++i)
        if (!within_(samples_[i].state)) stray = &samples_[i].state;
  } else {
    state_ = dynamics::Propagate(machine_, state_, command, duration_s, step_s_);
  }
  segments_.push_back({primitive, role, pass, time_s_, duration_s, command, {}});
  time_s_ += duration_s;
  if (stray) {
    char where[160];
    std::snprintf(where, sizeof where, "the move leaves the admissible centres at (%.3f, %.3f)",
                  stray->x_m, stray->y_m);
    return Moved::Refused(where);
  }
  return {};
}

Moved Executor::Wait(double duration_s, int pass) {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s))
    throw std::invalid_argument("Wait: duration_s must be a positive number");
  return Hold(dynamics::IdleCommand(machine_), duration_s, Primitive::kLine, SegmentRole::kWait,
              pass);
}

Moved Executor::Lift(const dynamics::State& to, double duration_s, int pass) {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s))
    throw std::invalid_argument("Lift: duration_s must be a positive number");
  if (!std::isfinite(to.x_m) || !std::isfinite(to.y_m) || !std::isfinite(to.heading_rad))
    throw std::invalid_argument("Lift: the set-down pose must be finite");
  dynamics::State down = to;
  down.u_mps = down.w_mps = down.omega_radps = 0.0;
  const dynamics::DiscCommand idle = dynamics::IdleCommand(machine_);
  // A machine is lifted at rest: what a move leaves (the slip of a three-point turn's last
  // arc, say) dies out first under the idle command, in the last move's pass.
  auto moving = [&]() {
    constexpr double kAtRest = 1e-4;  // m/s, rad/s: `trowel check` allows 1e-3
    return std::fabs(state_.u_mps) > kAtRest || std::fabs(state_.w_mps) > kAtRest ||
           std::fabs(state_.omega_radps) > kAtRest;
  };
  const int settle_pass = segments_.empty() ? pass : segments_.back().pass;
  for (int i = 0; i < 40 && moving(); ++i)
    if (Moved m = Hold(idle, 0.25, Primitive::kLine, SegmentRole::kTransit, settle_pass); !m)
      return m;
  const PlanSegment segment{
      Primitive::kLine, SegmentRole::kLift, pass, time_s_, duration_s, idle, down};
  segments_.push_back(segment);
  time_s_ += duration_s;
  state_ = down;
  if (recording_) {
    samples_.back().command = idle;
    samples_.push_back({time_s_, down, idle});
  }
  if (within_ && !within_(down)) {
    char where[160];
    std::snprintf(where, sizeof where,
                  "the machine is set down off the admissible centres at (%.3f, %.3f)", down.x_m,
                  down.y_m);
    return Moved::Refused(where);
  }
  return {};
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

Moved Executor::RotateTo(double heading_rad, SegmentRole role, int pass) {
  return RotateBy(coverage::WrapAngle(heading_rad - state_.heading_rad), role, pass);
}

Moved Executor::RotateBy(double angle, SegmentRole role, int pass) {
  if (!std::isfinite(angle)) throw std::invalid_argument("RotateBy: angle_rad must be finite");
  if (std::fabs(angle) < 1e-9) return {};
  if (allowed_) {
    // A full turn (and more) in parts of at most 120°, each a three-point turn (or two), all
    // about the spot the machine is on now.
    const coverage::Point2 spot{state_.x_m, state_.y_m};
    const Mark before = mark();
    const int parts =
        static_cast<int>(std::ceil(std::fabs(angle) / (2.0 * dynamics::kPi / 3.0) - 1e-9));
    for (int i = 0; i < parts; ++i) {
      const std::optional<Moved> turned = ThreePointTurn(angle / parts, spot, role, pass);
      if (turned && !*turned) return *turned;  // its samples left where the executor is confined
      if (!turned) {
        char where[160];
        std::snprintf(where, sizeof where,
                      "no three-point turn by %.1f° fits at (%.2f, %.2f) heading %.1f°",
                      angle / parts * 180.0 / dynamics::kPi, state_.x_m, state_.y_m,
                      state_.heading_rad * 180.0 / dynamics::kPi);
        Rollback(before);  // nothing of the turn is left laid
        return Moved::Refused(where);
      }
    }
    return {};
  }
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
  for (const Phase& p : phases(t1))
    if (Moved m = Hold(p.command, p.duration_s, p.primitive, role, pass); !m) return m;
  return {};
}

Moved Executor::Advance(double distance_m, double speed_mps, SegmentRole role, int pass) {
  if (!std::isfinite(distance_m) || distance_m < 0.0)
    throw std::invalid_argument("Advance: distance_m must be a non-negative number");
  if (!(speed_mps > 0.0) || speed_mps > v_max_mps_ * (1.0 + 1e-12))
    throw std::invalid_argument("Advance: speed_mps must be in (0, v_max]");
  if (distance_m < 1e-9) return {};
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
  for (const Phase& p : phases(free_s))
    if (Moved m = Hold(p.command, p.duration_s, p.primitive, role, pass); !m) return m;
  return {};
}

Moved Executor::Back(double distance_m, SegmentRole role, int pass) {
  if (!std::isfinite(distance_m) || distance_m < 0.0)
    throw std::invalid_argument("Back: distance_m must be a non-negative number");
  if (distance_m < 1e-9) return {};
  const double tau = surge_tau_s_, v = v_max_mps_;
  double t1 = BangBangSwitchTime(distance_m, v, tau);
  auto phases = [&](double x) {
    return std::vector<Phase>{{backward_, x, Primitive::kLine},
                              {forward_, BangBangBrakeTime(x, tau), Primitive::kLine}};
  };
  const double c = std::cos(state_.heading_rad), s = std::sin(state_.heading_rad);
  const State trial = PlayPhases(machine_, state_, phases(t1), step_s_);
  const double covered = -((trial.x_m - state_.x_m) * c + (trial.y_m - state_.y_m) * s);
  t1 = std::max(0.0, t1 + (distance_m - covered) / AmountRate(t1, v, tau));
  for (const Phase& p : phases(t1))
    if (Moved m = Hold(p.command, p.duration_s, p.primitive, role, pass); !m) return m;
  return {};
}

namespace {
// How far MoveTo without turns in place moves along its heading to find room for a turn it has
// no room for on the spot, in the order tried (0: on the spot; negative: backing up).
constexpr double kRoomSteps_m[] = {0.0, 0.6, -0.6, 1.2, -1.2, 2.4, -2.4};
}  // namespace

Moved Executor::MoveTo(coverage::Point2 target, double speed_mps, SegmentRole role, int pass) {
  const double dx = target.x_m - state_.x_m, dy = target.y_m - state_.y_m;
  const double distance = std::hypot(dx, dy);
  if (distance < 1e-6) return {};
  const double bearing = std::atan2(dy, dx);
  if (allowed_) {
    // Facing the target or backing up to it, the smaller turn first; the other if it does not
    // fit, then either of them the long way round. Where none fits on the spot (beside a
    // column's edging run, say, with no room on one side), the machine first moves along its
    // heading, ahead or back, by kRoomSteps_m and turns there: a tangent leaves a convex
    // boundary, so a little way on there is room.
    const Mark before = mark();
    std::string why = "no room";
    for (const double step_m : kRoomSteps_m) {
      for (const int way : {0, 1, 2, 3}) {
        // The smaller turn first, facing or backing as it gives; then the other; then each of
        // them the long way round (away from a wall on the short side).
        const bool smaller = way % 2 == 0, long_way = way >= 2;
        auto attempt = [&]() -> Moved {
          if (step_m > 0.0) {
            if (Moved m = Advance(step_m, v_max_mps_, role, pass); !m) return m;
          } else if (step_m < 0.0) {
            if (Moved m = Back(-step_m, role, pass); !m) return m;
          }
          if (step_m != 0.0 && !allowed_(state_)) return Moved::Refused("no room to move on first");
          const double to = std::atan2(target.y_m - state_.y_m, target.x_m - state_.x_m);
          const bool back = (std::fabs(coverage::WrapAngle(to - state_.heading_rad)) >
                             0.5 * dynamics::kPi) == smaller;
          const double turn =
              coverage::WrapAngle((back ? to + dynamics::kPi : to) - state_.heading_rad);
          if (Moved m = RotateBy(long_way ? turn - std::copysign(2.0 * dynamics::kPi, turn) : turn,
                                 role, pass);
              !m)
            return m;
          const double dx2 = target.x_m - state_.x_m, dy2 = target.y_m - state_.y_m;
          const double along =
              dx2 * std::cos(state_.heading_rad) + dy2 * std::sin(state_.heading_rad);
          return back ? Back(std::max(0.0, -along), role, pass)
                      : Advance(std::max(0.0, along), speed_mps, role, pass);
        };
        Moved moved = attempt();
        if (moved) return moved;
        Rollback(before);
        if (step_m == 0.0) why = moved.why();
      }
    }
    return Moved::Refused(why);
  }
  if (Moved m = RotateTo(bearing, role, pass); !m) return m;
  // Measure again after the rotation (it leaves the centre where it was, to rounding).
  const double dx2 = target.x_m - state_.x_m, dy2 = target.y_m - state_.y_m;
  return Advance(dx2 * std::cos(state_.heading_rad) + dy2 * std::sin(state_.heading_rad), speed_mps,
                 role, pass);
}

void Executor::Rollback(const Mark& m) {
  if (m.segments > segments_.size()) throw std::invalid_argument("Rollback: mark is not from here");
  if (m.samples > samples_.size()) throw std::invalid_argument("Rollback: mark is not from here");
  segments_.resize(m.segments);
  samples_.resize(m.samples);
  if (!samples_.empty()) samples_.back().command = m.last_sample_command;
  state_ = m.state;
  time_s_ = m.time_s;
}

namespace {

// Time to cover `distance` holding a line command of steady speed s from speed u0 under the
// surge lag τ: d(t) = s·t − (s − u0)·τ·(1 − e^{−t/τ}), solved by Newton from the steady guess.
double CruiseTime(double distance, double s, double u0, double tau) {
  if (!(distance > 0.0)) return 0.0;
  double t = distance / s + (s - u0) / s * tau;
  for (int i = 0; i < 50; ++i) {
    const double e = std::exp(-t / tau);
    const double f = s * t - (s - u0) * tau * (1.0 - e) - distance;
    const double rate = std::max(s - (s - u0) * e, 1e-6);
    const double step = f / rate;
    t = std::max(t - step, 0.5 * t);
    if (std::fabs(step) < 1e-12) break;
  }
  return t;
}

}  // namespace

Moved Executor::Cruise(double distance_m, double along_heading_rad, double speed_mps,
                       SegmentRole role, int pass) {
  if (!std::isfinite(distance_m) || distance_m < 0.0)
    throw std::invalid_argument("Cruise: distance_m must be a non-negative number");
  if (!(std::fabs(speed_mps) > 0.0) || std::fabs(speed_mps) > v_max_mps_ * (1.0 + 1e-12))
    throw std::invalid_argument("Cruise: |speed_mps| must be in (0, v_max]");
  if (distance_m < 1e-9) return {};
  const DiscCommand hold = MustAllocate(machine_, speed_mps, 0.0);
  // Backwards the same, mirrored: speeds and distance along the way of travel.
  const double way = speed_mps > 0.0 ? 1.0 : -1.0;
  double t = CruiseTime(distance_m, way * speed_mps, way * state_.u_mps, surge_tau_s_);
  const double c = way * std::cos(along_heading_rad), s = way * std::sin(along_heading_rad);
  // One correction on the simulator; backwards, where the reverse command's lag is not the
  // forward τ the closed form takes (one correction left 1.2 cm over 16 m), up to three.
  for (int i = 0; i < (way > 0.0 ? 1 : 3); ++i) {
    const State trial = dynamics::Propagate(machine_, state_, hold, t, step_s_);
    const double covered = (trial.x_m - state_.x_m) * c + (trial.y_m - state_.y_m) * s;
    if (i > 0 && std::fabs(distance_m - covered) < 1e-4) break;
    t = std::max(0.0, t + (distance_m - covered) / std::max(way * trial.u_mps, 1e-3));
  }
  return Hold(hold, t, Primitive::kLine, role, pass);
}

Moved Executor::CruiseToStop(double distance_m, double along_heading_rad, double speed_mps,
                             SegmentRole role, int pass) {
  if (!std::isfinite(distance_m) || distance_m < 0.0)
    throw std::invalid_argument("CruiseToStop: distance_m must be a non-negative number");
  if (!(speed_mps > 0.0) || speed_mps > v_max_mps_ * (1.0 + 1e-12))
    throw std::invalid_argument("CruiseToStop: speed_mps must be in (0, v_max]");
  if (std::fabs(state_.u_mps) < 1e-9) return Advance(distance_m, speed_mps, role, pass);
  const double tau = surge_tau_s_, v = v_max_mps_, s = speed_mps, u0 = state_.u_mps;
  const DiscCommand hold = MustAllocate(machine_, speed_mps, 0.0);
  // Distance of hold x then full reverse until rest: d(x) + u1·τ − v·τ·ln((u1 + v)/v).
  auto speed_after = [&](double x) { return s - (s - u0) * std::exp(-x / tau); };
  auto brake_s = [&](double x) { return tau * std::log((speed_after(x) + v) / v); };
  auto total = [&](double x) {
    const double u1 = speed_after(x);
    return s * x - (s - u0) * tau * (1.0 - std::exp(-x / tau)) + u1 * tau - v * brake_s(x);
  };
  double lo = 0.0, hi = distance_m / std::max(1e-3, std::min(s, u0)) + 10.0 * tau;
  for (int i = 0; i < 100 && hi - lo > 1e-9; ++i) {
    const double mid = 0.5 * (lo + hi);
    (total(mid) < distance_m ? lo : hi) = mid;
  }
  double x = 0.5 * (lo + hi);
  const double c = std::cos(along_heading_rad), sn = std::sin(along_heading_rad);
  State trial = dynamics::Propagate(machine_, state_, hold, x, step_s_);
  trial = dynamics::Propagate(machine_, trial, backward_, brake_s(x), step_s_);
  const double covered = (trial.x_m - state_.x_m) * c + (trial.y_m - state_.y_m) * sn;
  x = std::max(0.0, x + (distance_m - covered) / std::max(speed_after(x), 1e-3));
  const double b = brake_s(x);
  if (Moved m = Hold(hold, x, Primitive::kLine, role, pass); !m) return m;
  return Hold(backward_, b, Primitive::kLine, role, pass);
}

Moved Executor::UTurn(coverage::Point2 lane_start, double lane_heading_rad, double speed_mps,
                      const std::function<bool(const State&)>& allowed, SegmentRole role,
                      int pass) {
  if (!(speed_mps > 0.0) || speed_mps > v_max_mps_ * (1.0 + 1e-12))
    throw std::invalid_argument("UTurn: speed_mps must be in (0, v_max]");
  const double dx = lane_start.x_m - state_.x_m, dy = lane_start.y_m - state_.y_m;
  const double c0 = std::cos(state_.heading_rad), s0 = std::sin(state_.heading_rad);
  const bool left = c0 * dy - s0 * dx > 0.0;  // the lane lies to the left
  // Turns in place forbidden: a forward pivot towards the lane, and one away from it.
  const DiscCommand& yaw = allowed_ ? (left ? pivot_forward_left_ : pivot_forward_right_)
                                    : (left ? turn_left_ : turn_right_);
  const DiscCommand& counter = allowed_ ? (left ? pivot_forward_right_ : pivot_forward_left_)
                                        : (left ? counter_right_ : counter_left_);
  const double brake_s = kUTurnBrakeTaus * surge_tau_s_;
  const State braked = dynamics::Propagate(machine_, state_, backward_, brake_s, step_s_);
  const DiscCommand lane = MustAllocate(machine_, speed_mps, 0.0);
  const double lc = std::cos(lane_heading_rad), ls = std::sin(lane_heading_rad);
  // Long enough under the line command for the yaw and lateral lags to die out (several τ_Ω).
  const double settle_s = 6.0 * yaw_tau_s_;
  struct Miss {
    double heading, offset;
  };
  auto miss = [&](double t1, double t2) {
    State s = dynamics::Propagate(machine_, braked, yaw, t1, step_s_);
    s = dynamics::Propagate(machine_, s, counter, t2, step_s_);
    s = dynamics::Propagate(machine_, s, lane, settle_s, step_s_);
    return Miss{coverage::WrapAngle(s.heading_rad - lane_heading_rad),
                lc * (s.y_m - lane_start.y_m) - ls * (s.x_m - lane_start.x_m)};
  };
  // Start from the switch times measured at 0.9 m spacing on the reference machine (t1 ≈ 1.7 s,
  // t2 ≈ 0.5 s, scaled by τ_u); Newton's method with finite differences does the rest.
  // Pivoting (turns in place forbidden), from a search on the simulator at the same spacing:
  // t1 ≈ 5.3 s, t2 ≈ 1.05 s.
  double t1 = (allowed_ ? 7.76 : 2.3) * surge_tau_s_, t2 = (allowed_ ? 1.54 : 0.7) * surge_tau_s_;
  bool converged = false;
  for (int i = 0; i < 12; ++i) {
    const Miss m = miss(t1, t2);
    if (std::fabs(m.heading) < 1e-5 && std::fabs(m.offset) < 1e-3) {
      converged = true;
      break;
    }
    const double h = 1e-4;
    const Miss a = miss(t1 + h, t2), b = miss(t1, t2 + h);
    const double j11 = (a.heading - m.heading) / h, j12 = (b.heading - m.heading) / h;
    const double j21 = (a.offset - m.offset) / h, j22 = (b.offset - m.offset) / h;
    const double det = j11 * j22 - j12 * j21;
    if (!std::isfinite(det) || std::fabs(det) < 1e-12) break;
    double d1 = (j22 * m.heading - j12 * m.offset) / det;
    double d2 = (-j21 * m.heading + j11 * m.offset) / det;
    // Damped: at most 0.3 s a step.
    const double scale = std::min(1.0, 0.3 / std::max(std::fabs(d1), std::fabs(d2)));
    t1 -= scale * d1;
    t2 -= scale * d2;
    if (!(t1 > 0.0) || !(t2 >= 0.0) || t1 > 10.0 || t2 > 10.0)
      return Moved::Refused("no U-turn onto the lane found");
  }
  if (!converged) return Moved::Refused("no U-turn onto the lane found");
  // Every state of the turn and of the lane's first seconds must be allowed.
  const double check_s = step_s_;
  State s = state_;
  for (const auto& [command, duration] :
       {std::pair{backward_, brake_s}, std::pair{yaw, t1}, std::pair{counter, t2},
        std::pair{lane, 2.0 * yaw_tau_s_}}) {
    for (double t = 0.0; t < duration - 1e-12; t += check_s) {
      s = dynamics::Propagate(machine_, s, command, std::min(check_s, duration - t), step_s_);
      if (!allowed(s)) return Moved::Refused("no room for a U-turn onto the lane");
    }
  }
  if (Moved m = Hold(backward_, brake_s, Primitive::kLine, role, pass); !m) return m;
  if (Moved m = Hold(yaw, t1, allowed_ ? Primitive::kArc : Primitive::kRotate, role, pass); !m)
    return m;
  return Hold(counter, t2, Primitive::kArc, role, pass);
}

std::optional<Executor::SwerveArcs> Executor::SolveSwerve(const State& from,
                                                          coverage::Point2 line_point,
                                                          double line_heading_rad, double speed_mps,
                                                          const double* guess) const {
  if (!(speed_mps > 0.0) || speed_mps > v_max_mps_ * (1.0 + 1e-12))
    throw std::invalid_argument("Swerve: speed_mps must be in (0, v_max]");
  const double h0 = line_heading_rad, c = std::cos(h0), s = std::sin(h0);
  // Where the machine is, across the line (left positive) and along it.
  auto lateral = [&](const State& q) {
    return c * (q.y_m - line_point.y_m) - s * (q.x_m - line_point.x_m);
  };
  auto along = [&](const State& q) {
    return c * (q.x_m - line_point.x_m) + s * (q.y_m - line_point.y_m);
  };
  const double offset_m = -lateral(from);
  if (!std::isfinite(offset_m) || std::fabs(offset_m) > kMaxSwerve_m || std::fabs(offset_m) < 1e-3)
    return std::nullopt;
  const double radius = kSwerveRadius_m, side = offset_m > 0.0 ? 1.0 : -1.0;
  // The fastest arc of this radius: on the diamond's edge, u + L·|Ω| = v_max.
  const double u =
      std::min(speed_mps, v_max_mps_ * radius / (radius + machine_.disc_half_spacing_m));
  SwerveArcs arcs;
  std::string error;
  const auto toward = dynamics::Allocate(machine_, u, side * u / radius, &error);
  const auto away = dynamics::Allocate(machine_, u, -side * u / radius, &error);
  if (!toward || !away) return std::nullopt;
  arcs.toward = *toward;
  arcs.away = *away;
  arcs.line = MustAllocate(machine_, speed_mps, 0.0);
  const double settle_s = 4.0 * yaw_tau_s_;
  // Three arcs: towards the line, away (the heading back), and towards again until the yaw
  // rate is zero, so that nothing is left for the yaw lag to carry on under the line command
  // (two arcs alone end yawing, and the lag then turns the machine on for metres).
  auto miss = [&](const double t[3], double m[3]) {
    State q = dynamics::Propagate(machine_, from, arcs.toward, t[0], step_s_);
    q = dynamics::Propagate(machine_, q, arcs.away, t[1], step_s_);
    q = dynamics::Propagate(machine_, q, arcs.toward, t[2], step_s_);
    m[2] = q.omega_radps * yaw_tau_s_;  // the heading the lag would still add
    q = dynamics::Propagate(machine_, q, arcs.line, settle_s, step_s_);
    m[0] = coverage::WrapAngle(q.heading_rad - h0);
    m[1] = lateral(q);
  };
  auto det3 = [](const double a[3][3]) {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  };
  // Two arcs of radius R through φ each move the line by 2R(1 − cos φ); the third starts short.
  const double phi = std::acos(1.0 - std::min(1.0, std::fabs(offset_m) / (2.0 * radius)));
  double t[3] = {radius * phi / u, radius * phi / u, 0.3 * yaw_tau_s_};
  if (guess) std::copy(guess, guess + 3, t);
  bool converged = false;
  for (int i = 0; i < 24; ++i) {
    double m[3];
    miss(t, m);
    if (std::fabs(m[0]) < 1e-5 && std::fabs(m[1]) < 1e-3 && std::fabs(m[2]) < 1e-3) {
      converged = true;
      break;
    }
    // Newton's method, the Jacobian by finite differences, the step by Cramer's rule.
    double j[3][3];
    const double h = 1e-4;
    for (int col = 0; col < 3; ++col) {
      double tp[3] = {t[0], t[1], t[2]}, mp[3];
      tp[col] += h;
      miss(tp, mp);
      for (int row = 0; row < 3; ++row) j[row][col] = (mp[row] - m[row]) / h;
    }
    const double det = det3(j);
    if (!std::isfinite(det) || std::fabs(det) < 1e-15) break;
    double d[3], largest = 0.0;
    for (int col = 0; col < 3; ++col) {
      double a[3][3];
      for (int r = 0; r < 3; ++r)
        for (int q = 0; q < 3; ++q) a[r][q] = q == col ? m[r] : j[r][q];
      d[col] = det3(a) / det;
      largest = std::max(largest, std::fabs(d[col]));
    }
    const double scale = std::min(1.0, 0.3 / largest);  // damped: at most 0.3 s a step
    for (int col = 0; col < 3; ++col) t[col] -= scale * d[col];
    if (!(t[0] > 0.0) || !(t[1] > 0.0) || t[2] < 0.0 || t[0] > 10.0 || t[1] > 10.0 || t[2] > 10.0)
      return std::nullopt;
  }
  if (!converged) return std::nullopt;
  arcs.t1_s = t[0];
  arcs.t2_s = t[1];
  arcs.t3_s = t[2];
  State q = dynamics::Propagate(machine_, from, arcs.toward, t[0], step_s_);
  q = dynamics::Propagate(machine_, q, arcs.away, t[1], step_s_);
  q = dynamics::Propagate(machine_, q, arcs.toward, t[2], step_s_);
  for (double tt = 0.0; tt < settle_s && std::fabs(lateral(q)) > 0.03; tt += step_s_)
    q = dynamics::Propagate(machine_, q, arcs.line, step_s_, step_s_);
  arcs.along_m = along(q) - along(from);
  return arcs;
}

const std::optional<Executor::SwerveArcs>& Executor::SteadySwerve(double offset_m,
                                                                  double speed_mps) const {
  const std::pair<long, long> key{std::lround(offset_m * 1e2), std::lround(speed_mps * 1e6)};
  auto it = steady_swerves_.find(key);
  if (it == steady_swerves_.end()) {
    // (A plan holds one lane speed: the key's speed is the one solved for.)
    State cruising;
    cruising.u_mps = speed_mps;
    it =
        steady_swerves_.emplace(key, SolveSwerve(cruising, {0.0, key.first * 1e-2}, 0.0, speed_mps))
            .first;
  }
  return it->second;
}

double Executor::SwerveLength_m(double offset_m, double speed_mps) const {
  const std::optional<SwerveArcs>& arcs = SteadySwerve(offset_m, speed_mps);
  return arcs ? arcs->along_m : std::numeric_limits<double>::infinity();
}

Moved Executor::Swerve(coverage::Point2 line_point, double line_heading_rad, double speed_mps,
                       const std::function<bool(const State&)>& allowed, SegmentRole role,
                       int pass) {
  // Newton's method starts from the swerve by the same offset from a steady cruise.
  const double across = std::cos(line_heading_rad) * (line_point.y_m - state_.y_m) -
                        std::sin(line_heading_rad) * (line_point.x_m - state_.x_m);
  if (!(std::fabs(across) <= kMaxSwerve_m)) return Moved::Refused("no swerve that wide");
  const std::optional<SwerveArcs>& steady = SteadySwerve(across, speed_mps);
  const double guess[3] = {steady ? steady->t1_s : 0.0, steady ? steady->t2_s : 0.0,
                           steady ? steady->t3_s : 0.0};
  const std::optional<SwerveArcs> arcs =
      SolveSwerve(state_, line_point, line_heading_rad, speed_mps, steady ? guess : nullptr);
  if (!arcs) return Moved::Refused("no swerve onto the line found");
  const std::vector<Phase> phases{{arcs->toward, arcs->t1_s, Primitive::kArc},
                                  {arcs->away, arcs->t2_s, Primitive::kArc},
                                  {arcs->toward, arcs->t3_s, Primitive::kArc},
                                  {arcs->line, yaw_tau_s_, Primitive::kLine}};
  if (!StaysAllowed(machine_, state_, phases, step_s_, allowed))
    return Moved::Refused("no room to swerve round an obstacle");
  if (Moved m = Hold(arcs->toward, arcs->t1_s, Primitive::kArc, role, pass); !m) return m;
  if (Moved m = Hold(arcs->away, arcs->t2_s, Primitive::kArc, role, pass); !m) return m;
  return Hold(arcs->toward, arcs->t3_s, Primitive::kArc, role, pass);
}

std::optional<Moved> Executor::ThreePointTurn(double angle, coverage::Point2 spot, SegmentRole role,
                                              int pass) {
  if (std::fabs(angle) < 1e-9) return Moved{};
  const Mark before = mark();
  auto halves = [&]() -> std::optional<Moved> {
    for (int half = 0; half < 2; ++half) {
      const std::optional<Moved> turned = ThreePointTurn(0.5 * angle, spot, role, pass);
      if (!turned) {
        Rollback(before);
        return std::nullopt;
      }
      if (!*turned || half == 1) return turned;
    }
    return std::nullopt;
  };
  const State start = state_;
  const double target = start.heading_rad + angle;
  const bool left = angle > 0;
  const double v = v_max_mps_, tau = surge_tau_s_;
  // A straight move by `d` (either sign) from rest to rest.
  auto line = [&](double d) {
    if (std::fabs(d) < 1e-9) return std::vector<Phase>{};
    const double t1 = BangBangSwitchTime(std::fabs(d), v, tau);
    const DiscCommand& go = d > 0 ? forward_ : backward_;
    const DiscCommand& stop = d > 0 ? backward_ : forward_;
    return std::vector<Phase>{{go, t1, Primitive::kLine},
                              {stop, BangBangBrakeTime(t1, tau), Primitive::kLine}};
  };
  for (const bool forward_arc : {true, false}) {
    const DiscCommand& go = forward_arc ? (left ? pivot_forward_left_ : pivot_forward_right_)
                                        : (left ? pivot_back_left_ : pivot_back_right_);
    const DiscCommand& stop = forward_arc ? (left ? pivot_back_right_ : pivot_back_left_)
                                          : (left ? pivot_forward_right_ : pivot_forward_left_);
    const ArcCommands commands{go, stop, forward_, backward_, left ? 1.0 : -1.0};
    auto arc = [&](const State& from, double t1, std::vector<Phase>* phases) {
      return PivotArc(machine_, from, t1, commands, v, tau, step_s_, phases);
    };
    // The switch time for the angle: the arc's heading change rises with t1 (secant).
    std::vector<Phase> arc_phases;
    auto turned = [&](double t1) {
      return (arc(start, t1, &arc_phases).heading_rad - start.heading_rad) * (left ? 1.0 : -1.0);
    };
    const double t_guess = BangBangSwitchTime(std::fabs(angle), 0.5 * yaw_max_radps_, yaw_tau_s_);
    double miss = 0.0, dh_dt1 = 0.0;
    double t1 = Secant([&](double t) { return turned(t) - std::fabs(angle); }, t_guess,
                       1.2 * t_guess, 1e-7, &miss, &dh_dt1);
    if (!(std::fabs(miss) < 1e-5)) continue;
    // The straight move first puts the arc where it ends on the line through the spot with the
    // target heading: moving the start by d along the heading moves the arc's end by as much,
    // so its offset from that line changes by −d·sin(angle). The last straight move, by e, comes
    // back along that line to the spot. Corrected on the whole manoeuvre as simulated (the
    // lateral slip left after the arc dies out during the last move).
    const double cx = std::cos(target), cy = std::sin(target), nx = -cy, ny = cx;
    if (std::fabs(angle) < kArcAlone_rad) {
      // Too small a turn to aim with straight moves (they would grow as 1/sin(angle)): the arc
      // alone, which moves the centre by millimetres.
      if (!StaysAllowed(machine_, start, arc_phases, step_s_, allowed_)) continue;
      for (const Phase& p : arc_phases)
        if (Moved m = Hold(p.command, p.duration_s, p.primitive, role, pass); !m) return m;
      return Moved{};
    }
    const State end0 = arc(start, t1, &arc_phases);
    double d = (nx * (end0.x_m - spot.x_m) + ny * (end0.y_m - spot.y_m)) / std::sin(angle);
    double e = 0.0;
    std::vector<Phase> all;
    bool converged = false;
    for (int i = 0; i < 8 && !converged; ++i) {
      all = line(d);
      State s = PlayPhases(machine_, start, all, step_s_);
      s = arc(s, t1, &arc_phases);
      all.insert(all.end(), arc_phases.begin(), arc_phases.end());
      if (i == 0) e = -(cx * (s.x_m - spot.x_m) + cy * (s.y_m - spot.y_m));
      const std::vector<Phase> last = line(e);
      all.insert(all.end(), last.begin(), last.end());
      s = PlayPhases(machine_, s, last, step_s_);
      const double heading_miss = coverage::WrapAngle(s.heading_rad - target) * (left ? 1.0 : -1.0);
      // The lateral slip still left dies out under the next straight move, as the surge lag
      // does (m/(D1 + D2)), carrying the centre w·τ_u further sideways.
      const double offset =
          nx * (s.x_m - spot.x_m) + ny * (s.y_m - spot.y_m) + s.w_mps * surge_tau_s_;
      const double along = cx * (s.x_m - spot.x_m) + cy * (s.y_m - spot.y_m);
      converged =
          std::fabs(heading_miss) < 1e-5 && std::fabs(offset) < 1e-3 && std::fabs(along) < 1e-3;
      if (converged) break;
      if (dh_dt1 > 1e-9) t1 = std::max(0.0, t1 - heading_miss / dh_dt1);
      d += offset / std::sin(angle);
      e -= along;
    }
    if (!converged || !StaysAllowed(machine_, start, all, step_s_, allowed_)) continue;
    for (const Phase& p : all)
      if (Moved m = Hold(p.command, p.duration_s, p.primitive, role, pass); !m) return m;
    return Moved{};
  }
  // Neither arc fits whole: two smaller turns keep closer to the spot.
  if (std::fabs(angle) > dynamics::kPi / 6.0) return halves();
  return std::nullopt;
}

Moved Executor::Sidestep(double offset_m, const std::function<bool(const State&)>& allowed,
                         SegmentRole role, int pass) {
  if (!std::isfinite(offset_m)) throw std::invalid_argument("Sidestep: offset_m must be finite");
  if (std::fabs(offset_m) < 1e-6) return {};
  const bool left = offset_m > 0.0;
  auto commands_for = [&](bool turn_left) {
    return turn_left
               ? ArcCommands{pivot_forward_left_, pivot_back_right_, forward_, backward_, 1.0}
               : ArcCommands{pivot_forward_right_, pivot_back_left_, forward_, backward_, -1.0};
  };
  const ArcCommands out = commands_for(left), back = commands_for(!left);
  const State start = state_;
  const double h0 = start.heading_rad, nx = -std::sin(h0), ny = std::cos(h0);
  const double v = v_max_mps_, tau = surge_tau_s_;
  std::vector<Phase> first, second;
  // The second arc, for t_out of the first: its switch time brings the heading back (secant).
  auto pair = [&](double t_out, State* end) {
    const State mid = PivotArc(machine_, start, t_out, out, v, tau, step_s_, &first);
    const double turned = std::fabs(coverage::WrapAngle(mid.heading_rad - h0));
    auto back_by = [&](double t) {
      return std::fabs(coverage::WrapAngle(
                 PivotArc(machine_, mid, t, back, v, tau, step_s_, &second).heading_rad -
                 mid.heading_rad)) -
             turned;
    };
    const double t_guess = BangBangSwitchTime(turned, 0.5 * yaw_max_radps_, yaw_tau_s_);
    double miss = 0.0, slope = 0.0;
    const double t_back = Secant(back_by, t_guess, 1.1 * t_guess, 1e-7, &miss, &slope);
    *end = PivotArc(machine_, mid, t_back, back, v, tau, step_s_, &second);
    return std::fabs(coverage::WrapAngle(end->heading_rad - h0)) < 1e-5;
  };
  auto moved = [&](const State& end) {
    return nx * (end.x_m - start.x_m) + ny * (end.y_m - start.y_m) + end.w_mps * tau;
  };
  // The first arc's angle for the offset, were both arcs of radius 0.55 m (slip widens L).
  const double cos_angle = 1.0 - std::fabs(offset_m) / (2.0 * 0.55);
  if (!(cos_angle > -0.5))  // more than two 120° arcs: not a sidestep
    return Moved::Refused("the offset is too wide for a sidestep");
  const double t_guess = BangBangSwitchTime(std::acos(cos_angle), 0.5 * yaw_max_radps_, yaw_tau_s_);
  auto miss_by = [&](double t_out) {
    State end;
    if (t_out > 10.0 || !pair(t_out, &end)) return std::nan("");
    return moved(end) - offset_m;
  };
  double miss = 0.0, slope = 0.0;
  Secant(miss_by, t_guess, 1.1 * t_guess, 1e-3, &miss, &slope);
  if (!(std::fabs(miss) <= 1e-3)) return Moved::Refused("no sidestep by the offset found");
  std::vector<Phase> all = first;
  all.insert(all.end(), second.begin(), second.end());
  if (!StaysAllowed(machine_, start, all, step_s_, allowed))
    return Moved::Refused("no room for the sidestep");
  for (const Phase& p : all)
    if (Moved m = Hold(p.command, p.duration_s, p.primitive, role, pass); !m) return m;
  return {};
}

double Executor::UTurnBrakeDistance(double speed_mps) const {
  const double tau = surge_tau_s_, v = v_max_mps_, t = kUTurnBrakeTaus * surge_tau_s_;
  return -v * t + (speed_mps + v) * tau * (1.0 - std::exp(-t / tau));
}

}  // namespace trowel::planner
