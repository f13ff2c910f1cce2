#include "planner/check.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <string>

#include "dynamics/steady_state.h"
#include "planner/internal/check_geometry.h"

namespace trowel::planner {
namespace {

namespace geo = check_geometry;
using coverage::Point2;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Sample times within this of a step's end are at that step (times are sums of durations and
// steps, as the simulator forms them, so they agree to far better than this).
constexpr double kSameTime_s = 1e-9;
// Contact tolerance: a disc within 1 µm of an edge touches it, and touching is allowed.
constexpr double kTouch_m = 1e-6;

std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* format, ...) {
  char buffer[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  return buffer;
}

bool Finite(const dynamics::State& s) {
  return std::isfinite(s.x_m) && std::isfinite(s.y_m) && std::isfinite(s.heading_rad);
}

// The simulator's stepping of one segment (dynamics/simulator.h): whole steps, the last one
// shortened so the segment ends on its boundary; a duration within 1e-9 (relative) of a whole
// number of steps takes exactly that many.
long StepCount(double duration_s, double step_s) {
  const double ratio = duration_s / step_s;
  const long whole = std::lround(ratio);
  if (std::fabs(ratio - static_cast<double>(whole)) <= 1e-9 * std::max(1.0, ratio)) return whole;
  return static_cast<long>(std::ceil(ratio));
}

// Turning: the steady turn radius of every command, against L where turns in place are out.
void JudgeTurning(const PlanRecord& plan, const dynamics::Machine& m, CheckReport* r,
                  std::string* problem) {
  r->min_turn_radius_m = kInf;
  for (size_t i = 0; i < plan.segments.size(); ++i) {
    // Off the slab, or standing (the idle command has no steady turn): no turn.
    if (plan.segments[i].role == SegmentRole::kLift || plan.segments[i].role == SegmentRole::kWait)
      continue;
    std::string why;
    if (!dynamics::ValidateCommand(m, plan.segments[i].command, &why)) continue;  // replay says
    const double radius = std::fabs(dynamics::SteadyStateOf(m, plan.segments[i].command).radius_m);
    r->min_turn_radius_m = std::min(r->min_turn_radius_m, radius);
    if (radius < m.disc_half_spacing_m * (1.0 - 1e-6)) {
      ++r->turns_in_place;
      if (problem->empty())
        *problem = Format(
            "segments[%zu] turns with radius %.3g m, below L = %g m, in a plan made without "
            "turns in place",
            i, radius, m.disc_half_spacing_m);
    }
  }
  r->turning_ok = plan.rotation_in_place || r->turns_in_place == 0;
  if (r->turning_ok) problem->clear();
}

// Labels: each segment's pass is one of the plan's, and what it says it drives (a line, a
// rotation) is what its command's steady motion is. A lift's command is never driven.
void JudgeLabels(const PlanRecord& plan, const dynamics::Machine& m, CheckReport* r,
                 std::string* problem) {
  for (size_t i = 0; i < plan.segments.size(); ++i) {
    const PlanSegment& seg = plan.segments[i];
    std::string what;
    if (seg.pass < 0 || seg.pass >= plan.passes) {
      what = Format("is of pass %d, but the plan has passes 0 to %d", seg.pass, plan.passes - 1);
    } else if (seg.role != SegmentRole::kLift) {
      std::string why;
      if (!dynamics::ValidateCommand(m, seg.command, &why)) continue;  // the replay says so
      const dynamics::SteadyMotion motion = dynamics::SteadyStateOf(m, seg.command);
      if (seg.primitive == dynamics::Primitive::kLine &&
          motion.primitive != dynamics::Primitive::kLine)
        what =
            Format("is labelled a line, but its command turns at %.4g rad/s", motion.omega_radps);
      else if (seg.primitive == dynamics::Primitive::kRotate &&
               motion.primitive != dynamics::Primitive::kRotate && motion.u_mps != 0.0)
        what = Format("is labelled a rotation, but its command drives at %.4g m/s", motion.u_mps);
    }
    if (what.empty()) continue;
    ++r->mislabelled_segments;
    if (problem->empty()) *problem = Format("segments[%zu] ", i) + what;
  }
  r->labels_ok = r->mislabelled_segments == 0;
}

// Figures: what the plan states of itself against what the check measured. Both are sums of
// the same terms, so they agree to rounding: 1e-9 relative, or 1e-9 of the unit.
void JudgeFigures(const PlanRecord& plan, CheckReport* r, std::string* problem) {
  for (size_t j = 1; j < plan.trajectory.size(); ++j)
    r->path_length_m += std::hypot(plan.trajectory[j].state.x_m - plan.trajectory[j - 1].state.x_m,
                                   plan.trajectory[j].state.y_m - plan.trajectory[j - 1].state.y_m);
  r->figures_claimed = plan.claims.has_value();
  r->figures_ok = true;
  if (!plan.claims) return;
  const PlanClaims& c = *plan.claims;
  auto compare = [&](const std::string& name, std::optional<double> stated, double measured) {
    if (!stated || std::fabs(*stated - measured) <= 1e-9 * std::max(1.0, std::fabs(measured)))
      return;
    ++r->figures_differing;
    r->figures_differing_names.push_back("metrics." + name);
    if (problem->empty())
      *problem = Format("metrics.%s is %.10g, but the check measures %.10g", name.c_str(), *stated,
                        measured);
  };
  const double start_s = plan.segments.empty() ? 0.0 : plan.segments.front().start_s;
  compare("duration_s", c.duration_s, r->commands_end_s - start_s);
  compare("path_length_m", c.path_length_m, r->path_length_m);
  compare("reachable_area_m2", c.reachable_area_m2, r->reachable_area_m2);
  compare("covered_area_m2", c.covered_area_m2, r->covered_area_m2);
  compare("coverage_ratio", c.coverage_ratio, r->coverage_ratio);
  compare("lift_count", c.lift_count, r->lifts);
  if (c.passes && c.passes->size() != r->passes.size()) {
    ++r->figures_differing;
    r->figures_differing_names.push_back("metrics.pass_coverage");
    if (problem->empty())
      *problem = Format("metrics.pass_coverage has %zu passes, but the plan has %zu",
                        c.passes->size(), r->passes.size());
  }
  for (size_t k = 0; c.passes && k < std::min(c.passes->size(), r->passes.size()); ++k) {
    const PlanClaims::Pass& p = (*c.passes)[k];
    const std::string name = Format("pass_coverage[%zu].", k);
    compare(name + "pass", p.pass, static_cast<double>(k));
    compare(name + "covered_area_m2", p.covered_area_m2, r->passes[k].covered_area_m2);
    compare(name + "coverage_ratio", p.coverage_ratio, r->passes[k].coverage_ratio);
    // (A plan of the rest of a run states each part too; a plan that is not one cannot.)
    auto part = [&](const char* key, std::optional<double> stated,
                    const std::vector<CheckPassCoverage>& measured) {
      if (!stated) return;
      if (k < measured.size()) return compare(name + key, stated, measured[k].covered_area_m2);
      ++r->figures_differing;
      r->figures_differing_names.push_back("metrics." + name + key);
      if (problem->empty())
        *problem = Format("metrics.%s%s is stated, but the plan takes over from no run",
                          name.c_str(), key);
    };
    part("covered_before_m2", p.covered_before_m2, r->passes_before);
    part("covered_by_rest_m2", p.covered_by_rest_m2, r->passes_by_rest);
  }
  r->figures_ok = r->figures_differing == 0;
}

// A plan of the rest of a run: its header (PlanRecord::resumed) must say what its logged poses
// and its first sample say. Where the machine stands is the last logged pose, or up to 1 cm from
// it (moved onto the admissible centres, PlanRest), and the plan's first sample is there; the
// time and pass are those of the last logged pose; no segment drives a pass before it. A
// mismatch fails the figures.
void JudgeResumedHeader(const PlanRecord& plan, const geo::SiteOutline& outline, CheckReport* r,
                        std::string* problem) {
  if (!plan.resumed) return;
  const PlanRecord::Resumed& h = *plan.resumed;
  auto fail = [&](const std::string& what) {
    ++r->figures_differing;
    r->figures_differing_names.push_back("resumed");
    r->figures_ok = false;
    if (problem->empty()) *problem = what;
  };
  if (h.first_pass < 0 || h.first_pass >= plan.passes)
    fail(Format("resumed.first_pass is %d, not one of the plan's %d passes", h.first_pass,
                plan.passes));
  for (size_t i = 0; i < plan.segments.size(); ++i)
    if (plan.segments[i].pass < h.first_pass) {
      fail(Format("segments[%zu] drives pass %d, before resumed.first_pass %d", i,
                  plan.segments[i].pass + 1, h.first_pass + 1));
      break;
    }
  // Every logged pose has the machine's centre on the slab, clear of blockouts and obstacles
  // (where a disc would have been over an edge at best): a log that says otherwise claims a
  // sweep the machine could not have made.
  for (size_t i = 0; plan.before && i < plan.before->logged.size(); ++i) {
    const LoggedPose& q = plan.before->logged[i];
    const geo::Point2 p{q.x_m, q.y_m};
    bool on = std::isfinite(q.x_m) && std::isfinite(q.y_m);
    int inside_rings = 0;
    for (const auto& ring : outline.pour_rings()) inside_rings += geo::RingContains(ring, p);
    on = on && inside_rings % 2 == 1;
    for (const auto& ring : outline.obstacle_rings()) on = on && !geo::RingContains(ring, p);
    for (const auto& c : outline.circles())
      on = on && std::hypot(p.x_m - c.centre.x_m, p.y_m - c.centre.y_m) >= c.bare_radius_m;
    if (!on) {
      fail(
          Format("resumed.logged[%zu] (t = %.3f s) at (%.3f, %.3f) is not on the slab clear of "
                 "its blockouts and obstacles",
                 i, q.t_s, q.x_m, q.y_m));
      break;
    }
  }
  if (plan.before && !plan.before->logged.empty()) {
    const LoggedPose& last = plan.before->logged.back();
    if (std::fabs(last.t_s - h.resumed_at_s) > 1e-9)
      fail(Format("resumed.resumed_at_s is %.6f s, but the last logged pose is at %.6f s",
                  h.resumed_at_s, last.t_s));
    if (last.pass != h.first_pass)
      fail(Format("resumed.first_pass is %d, but the last logged pose is of pass %d", h.first_pass,
                  last.pass));
    if (std::hypot(h.x_m - last.x_m, h.y_m - last.y_m) > 0.01 + 1e-9)
      fail(Format("resumed.start is %.4f m from the last logged pose (at most 0.01 m)",
                  std::hypot(h.x_m - last.x_m, h.y_m - last.y_m)));
  }
  if (!plan.trajectory.empty()) {
    const dynamics::State& q = plan.trajectory.front().state;
    if (std::hypot(q.x_m - h.x_m, q.y_m - h.y_m) > 1e-6 ||
        std::fabs(geo::WrapAngle(q.heading_rad - h.heading_rad)) > 1e-6)
      fail(
          Format("the plan's first sample (%.4f, %.4f, heading %.4f rad) is not at "
                 "resumed.start (%.4f, %.4f, heading %.4f rad)",
                 q.x_m, q.y_m, q.heading_rad, h.x_m, h.y_m, h.heading_rad));
  }
}

// The replay: commands chained from the start pose, every sample compared, every step judged
// for contact and swept for coverage.
class Replay {
 public:
  Replay(const coverage::Site& site, const PlanRecord& plan, const CheckOptions& options,
         CheckReport* report)
      : plan_(plan),
        m_(plan.machine),
        options_(options),
        r_(*report),
        outline_(site),
        contact_(outline_, plan.machine.ring_outer_radius_m),
        left_(plan.machine.ring_outer_radius_m, options.merge_deviation_m, &capsules_),
        right_(plan.machine.ring_outer_radius_m, options.merge_deviation_m, &capsules_) {}

  const geo::SiteOutline& outline() const { return outline_; }
  const std::vector<geo::Capsule>& capsules() const { return capsules_; }
  const std::string& replay_problem() const { return replay_problem_; }
  const std::string& sampling_problem() const { return sampling_problem_; }
  const std::string& contact_problem() const { return contact_problem_; }

  void Run();

 private:
  void ReplayProblem(const std::string& what) {
    r_.replay_ok = false;
    if (replay_problem_.empty()) replay_problem_ = what;
  }
  void Compare(size_t k, const dynamics::State& replayed);
  // A lift (segments[i], starting at t with the machine in state `from`): the machine must be at
  // rest, and is set down where its discs touch nothing; the sweep starts afresh there.
  void Lift(size_t i, const dynamics::State& from, double t);
  // Contact and sweep of the step from `from` to `to`, ending at t.
  void Step(const dynamics::State& from, const dynamics::State& to, double t, int pass);
  // What must hold before the replay can start (samples, segments, step, the start at rest);
  // marks the samples in time order. False where there is nothing to replay.
  bool Preconditions();
  // Whether a sample sits at this time (a segment boundary).
  bool SampleAt(double t_s) const;
  // Replays segments[i] from the cursor (state_, t_, next_sample_), comparing the samples it
  // passes; false where the replay diverges and cannot go on.
  bool ReplayLift(size_t i);
  bool ReplayHeld(size_t i);
  // Sample spacing and segment boundaries, once the replay has ended at t_.
  void CheckSampling(int missing_boundaries, bool diverged);

  const PlanRecord& plan_;
  const dynamics::Machine& m_;
  const CheckOptions& options_;
  CheckReport& r_;
  geo::SiteOutline outline_;
  geo::ContactGeometry contact_;
  std::vector<geo::Capsule> capsules_;
  geo::CapsuleChain left_, right_;
  bool left_free_ = false, right_free_ = false;
  dynamics::State s_before_lift_;  // the state a lift starts from, for a sample at its start
  std::vector<char> in_order_;     // samples in time order (the others are left out)
  // The replay's cursor: the replayed state at time t_, and the next sample to compare.
  dynamics::State state_;
  double t_ = 0.0;
  size_t next_sample_ = 0;
  std::string replay_problem_, sampling_problem_, contact_problem_;
};

void Replay::Compare(size_t k, const dynamics::State& replayed) {
  const dynamics::State& sampled = plan_.trajectory[k].state;
  const double position = std::hypot(sampled.x_m - replayed.x_m, sampled.y_m - replayed.y_m);
  const double heading = std::fabs(geo::WrapAngle(sampled.heading_rad - replayed.heading_rad));
  ++r_.samples_compared;
  r_.max_replay_error_m = std::max(r_.max_replay_error_m, position);
  r_.max_replay_heading_error_rad = std::max(r_.max_replay_heading_error_rad, heading);
  // NaN compares false: a sample the replay cannot match is a difference too.
  if (position <= options_.replay_tolerance_m && heading <= options_.replay_heading_tolerance_rad)
    return;
  ++r_.samples_differing;
  ReplayProblem(
      Format("trajectory[%zu] (t = %.3f s) differs from the replay by %.4g m and %.4g rad: sampled "
             "(%.4f, %.4f, %.4f rad), replayed (%.4f, %.4f, %.4f rad)",
             k, plan_.trajectory[k].t_s, position, heading, sampled.x_m, sampled.y_m,
             sampled.heading_rad, replayed.x_m, replayed.y_m, replayed.heading_rad));
}

void Replay::Step(const dynamics::State& from, const dynamics::State& to, double t, int pass) {
  const auto a = dynamics::DiscCentresAt(m_, from.x_m, from.y_m, from.heading_rad);
  const auto b = dynamics::DiscCentresAt(m_, to.x_m, to.y_m, to.heading_rad);
  const Point2 discs_from[2] = {{a.left_x_m, a.left_y_m}, {a.right_x_m, a.right_y_m}};
  const Point2 discs_to[2] = {{b.left_x_m, b.left_y_m}, {b.right_x_m, b.right_y_m}};
  bool* free[2] = {&left_free_, &right_free_};
  for (int d = 0; d < 2; ++d) {
    const auto c = contact_.Judge(discs_from[d], discs_to[d], *free[d], free[d]);
    r_.min_clearance_m = std::min(r_.min_clearance_m, c.clearance_m);
    if (c.clearance_m < -kTouch_m) {
      ++r_.contact_violations;
      if (contact_problem_.empty()) {
        const bool inside = !*free[d];
        const bool off_slab = inside && outline_.KindOf(c.feature) == geo::SiteOutline::Kind::kPour;
        contact_problem_ = Format(
            "at t = %.3f s disc %d touches %s%s (%.4g m too close)", t, d + 1,
            outline_.Label(c.feature).c_str(),
            off_slab ? " (its centre is off the slab)" : (inside ? " (its centre is inside)" : ""),
            -c.clearance_m);
      }
    }
  }
  left_.Add(discs_to[0], pass);
  right_.Add(discs_to[1], pass);
}

void Replay::Lift(size_t i, const dynamics::State& from, double t) {
  const PlanSegment& seg = plan_.segments[i];
  ++r_.lifts;
  s_before_lift_ = from;
  const dynamics::State& to = seg.set_down;
  if (!(seg.duration_s > 0.0))
    ReplayProblem(Format("segments[%zu] (t = %.3f s): a lift takes no time", i, t));
  if (!Finite(to)) {
    ReplayProblem(
        Format("segments[%zu] (t = %.3f s): the lift's set-down pose is not finite", i, t));
    return;
  }
  // A machine still moving is not lifted: a rest-to-rest move ends at rest.
  constexpr double kAtRest = 1e-3;  // m/s, rad/s
  if (std::fabs(from.u_mps) > kAtRest || std::fabs(from.w_mps) > kAtRest ||
      std::fabs(from.omega_radps) > kAtRest)
    ReplayProblem(
        Format("segments[%zu] (t = %.3f s) lifts the machine while it moves (u = %.3g "
               "m/s, w = %.3g m/s, omega = %.3g rad/s)",
               i, t, from.u_mps, from.w_mps, from.omega_radps));
  left_.Flush();
  right_.Flush();
  const auto discs = dynamics::DiscCentresAt(m_, to.x_m, to.y_m, to.heading_rad);
  left_.Restart({discs.left_x_m, discs.left_y_m}, seg.pass);
  right_.Restart({discs.right_x_m, discs.right_y_m}, seg.pass);
  // Set down: its contact judged afresh, nothing known of where the discs were.
  left_free_ = right_free_ = false;
  dynamics::State down = to;
  down.u_mps = down.w_mps = down.omega_radps = 0.0;
  Step(down, down, t + seg.duration_s, seg.pass);
}

bool Replay::Preconditions() {
  const std::vector<dynamics::Sample>& samples = plan_.trajectory;
  const std::vector<PlanSegment>& segments = plan_.segments;
  if (samples.empty()) {
    ReplayProblem("the trajectory has no samples: there is no start pose to replay from");
    r_.sampling_ok = false;
    return false;
  }
  if (segments.empty()) {
    ReplayProblem("the plan has no segments: there are no commands to replay");
    return false;
  }
  if (!(plan_.step_s > 0.0) || !std::isfinite(plan_.step_s)) {
    ReplayProblem(Format("the step %g s is not a positive number", plan_.step_s));
    return false;
  }
  const double t0 = samples.front().t_s;
  const dynamics::State& first = samples.front().state;
  if (std::fabs(segments.front().start_s - t0) > options_.time_tolerance_s)
    ReplayProblem(
        Format("trajectory[0] (t = %.6f s) is not at the first segment's start (t = "
               "%.6f s)",
               t0, segments.front().start_s));
  if (std::fabs(first.u_mps) > 1e-9 || std::fabs(first.w_mps) > 1e-9 ||
      std::fabs(first.omega_radps) > 1e-9)
    ReplayProblem(
        Format("trajectory[0]: the machine does not start at rest (u = %g m/s, w = %g "
               "m/s, omega = %g rad/s)",
               first.u_mps, first.w_mps, first.omega_radps));
  // Samples out of time order are refused, and left out of the comparison.
  in_order_.assign(samples.size(), 1);
  double last_t = t0;
  for (size_t k = 1; k < samples.size(); ++k) {
    if (!(samples[k].t_s > last_t)) {
      in_order_[k] = 0;
      ReplayProblem(
          Format("trajectory[%zu] (t = %.6f s) is not after the sample before it "
                 "(t = %.6f s)",
                 k, samples[k].t_s, last_t));
    } else {
      last_t = samples[k].t_s;
    }
  }
  // The segments must follow one another from the first sample on.
  for (size_t i = 1; i < segments.size(); ++i) {
    const double end = segments[i - 1].start_s + segments[i - 1].duration_s;
    if (std::fabs(segments[i].start_s - end) > options_.time_tolerance_s) {
      ReplayProblem(
          Format("segments[%zu] starts at t = %.6f s, not where segments[%zu] ends "
                 "(t = %.6f s)",
                 i, segments[i].start_s, i - 1, end));
      break;
    }
  }
  return true;
}

bool Replay::SampleAt(double t_s) const {
  const std::vector<dynamics::Sample>& samples = plan_.trajectory;
  const auto it = std::lower_bound(samples.begin(), samples.end(), t_s - kSameTime_s,
                                   [](const dynamics::Sample& p, double v) { return p.t_s < v; });
  return it != samples.end() && std::fabs(it->t_s - t_s) <= kSameTime_s;
}

bool Replay::ReplayLift(size_t i) {
  const std::vector<dynamics::Sample>& samples = plan_.trajectory;
  const PlanSegment& seg = plan_.segments[i];
  const double t0 = samples.front().t_s, t = t_;
  Lift(i, state_, t);
  if (!Finite(seg.set_down)) return false;
  state_ = seg.set_down;
  state_.u_mps = state_.w_mps = state_.omega_radps = 0.0;
  const double t_to = t + seg.duration_s;
  // No sample while the machine is in the air; the one at the end is the set-down pose.
  size_t& k = next_sample_;
  for (; k < samples.size() && samples[k].t_s <= t_to + kSameTime_s; ++k) {
    if (!in_order_[k]) continue;
    if (samples[k].t_s < t - kSameTime_s)
      ReplayProblem(Format("trajectory[%zu] (t = %.6f s) is before the start (t = %.6f s)", k,
                           samples[k].t_s, t0));
    else if (samples[k].t_s <= t + kSameTime_s)
      Compare(k, s_before_lift_);
    else if (samples[k].t_s < t_to - kSameTime_s)
      ReplayProblem(
          Format("trajectory[%zu] (t = %.6f s) is during the lift of segments[%zu]: "
                 "the machine is off the slab from t = %.6f to %.6f s",
                 k, samples[k].t_s, i, t, t_to));
    else
      Compare(k, state_);
  }
  t_ = t_to;
  return true;
}

bool Replay::ReplayHeld(size_t i) {
  const std::vector<dynamics::Sample>& samples = plan_.trajectory;
  const PlanSegment& seg = plan_.segments[i];
  const double t0 = samples.front().t_s;
  std::string why;
  if (!dynamics::ValidateCommand(m_, seg.command, &why))
    ReplayProblem(Format("segments[%zu] (t = %.3f s): %s", i, t_, why.c_str()));
  // The commands carry the disc speeds, so the replay alone would not see a machine whose
  // discs run at other speeds than those the plan was made for.
  auto other = [](double commanded, double machine) {
    return std::fabs(commanded - machine) > 1e-9 * std::max(1.0, std::fabs(machine));
  };
  if (options_.require_machine_disc_speeds &&
      (other(seg.command.omega1_radps, m_.disc_speed_radps[0]) ||
       other(seg.command.omega2_radps, m_.disc_speed_radps[1])))
    ReplayProblem(
        Format("segments[%zu] (t = %.3f s) runs the discs at (%.6g, %.6g) rad/s, not "
               "at the machine's (%.6g, %.6g) rad/s",
               i, t_, seg.command.omega1_radps, seg.command.omega2_radps, m_.disc_speed_radps[0],
               m_.disc_speed_radps[1]));
  const long steps = StepCount(seg.duration_s, plan_.step_s);
  const double seg_t0 = t_;
  dynamics::State& s = state_;
  size_t& k = next_sample_;
  for (long n = 0; n < steps; ++n) {
    const bool last = n + 1 == steps;
    const double h =
        last ? seg.duration_s - plan_.step_s * static_cast<double>(steps - 1) : plan_.step_s;
    const double t_from = seg_t0 + plan_.step_s * static_cast<double>(n);
    const double t_to =
        last ? seg_t0 + seg.duration_s : seg_t0 + plan_.step_s * static_cast<double>(n + 1);
    const dynamics::State next = dynamics::Propagate(m_, s, seg.command, h, plan_.step_s);
    // Samples up to this step's end: at its start, at its end, or between (a part step from
    // its start, as the simulator would take it; no interpolation).
    for (; k < samples.size() && samples[k].t_s <= t_to + kSameTime_s; ++k) {
      if (!in_order_[k]) continue;
      const double ts = samples[k].t_s;
      if (ts < t_from - kSameTime_s) {
        ReplayProblem(
            Format("trajectory[%zu] (t = %.6f s) is before the start (t = %.6f s)", k, ts, t0));
      } else if (ts <= t_from + kSameTime_s) {
        Compare(k, s);
      } else if (ts >= t_to - kSameTime_s) {
        Compare(k, next);
      } else {
        Compare(k, dynamics::Propagate(m_, s, seg.command, ts - t_from, plan_.step_s));
      }
    }
    if (!Finite(next)) {
      ++r_.contact_violations;
      r_.min_clearance_m = -kInf;
      if (contact_problem_.empty())
        contact_problem_ = Format("at t = %.3f s the replayed disc position is not finite", t_to);
      ReplayProblem(
          Format("the replay diverges at t = %.3f s (segments[%zu]): its position "
                 "is not finite",
                 t_to, i));
      left_.Flush();
      right_.Flush();
      t_ = seg_t0 + seg.duration_s;
      return false;
    }
    Step(s, next, t_to, seg.pass);
    s = next;
  }
  t_ = seg_t0 + seg.duration_s;
  return true;
}

void Replay::Run() {
  const std::vector<dynamics::Sample>& samples = plan_.trajectory;
  const std::vector<PlanSegment>& segments = plan_.segments;
  r_.replay_ok = r_.sampling_ok = true;
  r_.min_clearance_m = kInf;
  if (!Preconditions()) return;

  // The replay proper. Times are the first sample's plus the durations, summed as the
  // simulator sums them.
  state_ = samples.front().state;
  state_.u_mps = state_.w_mps = state_.omega_radps = 0.0;
  t_ = samples.front().t_s;
  next_sample_ = 0;
  int missing_boundaries = 0;
  if (!SampleAt(t_)) ++missing_boundaries;
  const auto discs = dynamics::DiscCentresAt(m_, state_.x_m, state_.y_m, state_.heading_rad);
  left_.Restart({discs.left_x_m, discs.left_y_m}, segments.front().pass);
  right_.Restart({discs.right_x_m, discs.right_y_m}, segments.front().pass);
  Step(state_, state_, t_, segments.front().pass);
  bool diverged = false;
  for (size_t i = 0; i < segments.size() && !diverged; ++i) {
    const PlanSegment& seg = segments[i];
    if (!std::isfinite(seg.duration_s) || seg.duration_s < 0.0) {
      ReplayProblem(
          Format("segments[%zu]: duration_s %g is not a non-negative number", i, seg.duration_s));
      diverged = true;
      break;
    }
    if (seg.role == SegmentRole::kLift) {
      if (!ReplayLift(i)) {
        diverged = true;
        break;
      }
      if (!SampleAt(t_)) ++missing_boundaries;
      continue;
    }
    diverged = !ReplayHeld(i);
    if (!diverged && !SampleAt(t_)) ++missing_boundaries;
  }
  left_.Flush();
  right_.Flush();
  r_.commands_end_s = t_;
  for (size_t& k = next_sample_; k < samples.size(); ++k)
    if (in_order_[k] && !diverged) {
      ReplayProblem(
          Format("trajectory[%zu] (t = %.6f s) is beyond the end of the last command "
                 "(t = %.6f s)",
                 k, samples[k].t_s, t_));
      break;
    }
  if (diverged && r_.samples_compared < static_cast<int>(samples.size()))
    ReplayProblem(Format("%d of %zu samples could not be compared",
                         static_cast<int>(samples.size()) - r_.samples_compared, samples.size()));
  CheckSampling(missing_boundaries, diverged);
}

void Replay::CheckSampling(int missing_boundaries, bool diverged) {
  const std::vector<dynamics::Sample>& samples = plan_.trajectory;
  const std::vector<PlanSegment>& segments = plan_.segments;
  // Sampling (docs/formats.md): no more than 0.1 s apart, the last at the end, one at every
  // segment boundary.
  // (A lift's time has no samples: the gap from its start to its end is not a spacing.)
  auto over_a_lift = [&](double from_s, double to_s) {
    for (const PlanSegment& seg : segments)
      if (seg.role == SegmentRole::kLift && from_s >= seg.start_s - kSameTime_s &&
          to_s <= seg.start_s + seg.duration_s + kSameTime_s)
        return true;
    return false;
  };
  for (size_t j = 1; j < samples.size(); ++j)
    if (samples[j].t_s - samples[j - 1].t_s > options_.max_sample_spacing_s &&
        over_a_lift(samples[j - 1].t_s, samples[j].t_s))
      continue;
    else
      r_.max_sample_spacing_s =
          std::max(r_.max_sample_spacing_s, samples[j].t_s - samples[j - 1].t_s);
  r_.max_sample_spacing_s = std::max(r_.max_sample_spacing_s, t_ - samples.back().t_s);
  if (r_.max_sample_spacing_s > options_.max_sample_spacing_s + 1e-9) {
    r_.sampling_ok = false;
    sampling_problem_ = Format("samples are up to %.3f s apart (at most %.3f s allowed)",
                               r_.max_sample_spacing_s, options_.max_sample_spacing_s);
  }
  if (missing_boundaries > 0 && !diverged) {
    r_.sampling_ok = false;
    if (sampling_problem_.empty())
      sampling_problem_ = Format("%d segment boundaries have no sample", missing_boundaries);
  }
}

// The union of polygons on the rows.
std::vector<geo::Intervals> RowsOf(const std::vector<coverage::PolygonWithHoles>& polygons,
                                   const geo::RowGrid& grid) {
  std::vector<geo::Intervals> rows(static_cast<size_t>(std::max(0, grid.count)));
  for (const coverage::PolygonWithHoles& polygon : polygons) {
    std::vector<std::vector<Point2>> rings{polygon.outer.points};
    for (const coverage::Ring& hole : polygon.holes) rings.push_back(hole.points);
    const std::vector<geo::Intervals> one = geo::PolygonRows(rings, grid);
    for (size_t i = 0; i < rows.size() && i < one.size(); ++i) {
      rows[i].insert(rows[i].end(), one[i].begin(), one[i].end());
      geo::Normalize(&rows[i]);
    }
  }
  return rows;
}

}  // namespace

CheckReport CheckPlan(const coverage::Site& site, const PlanRecord& plan,
                      const CheckOptions& options) {
  CheckReport r;
  const dynamics::Machine& m = plan.machine;
  std::string turning_problem;
  JudgeTurning(plan, m, &r, &turning_problem);

  Replay replay(site, plan, options, &r);
  // A plan of the rest of a run with nothing left: one sample at rest, no command to replay.
  const bool nothing_left = plan.before && plan.segments.empty() && plan.trajectory.size() == 1;
  if (nothing_left) {
    r.replay_ok = r.sampling_ok = true;
    r.min_clearance_m = kInf;
  } else {
    replay.Run();
  }
  r.contact_ok = !plan.trajectory.empty() && (!plan.segments.empty() || nothing_left) &&
                 r.contact_violations == 0;

  // Coverage of the reachable region by the replay's own sweep.
  std::string coverage_problem;
  r.margin_m = plan.clearance_m;
  double min_y = kInf, max_y = -kInf;
  for (const Point2& p : site.pour.outer.points)
    min_y = std::min(min_y, p.y_m), max_y = std::max(max_y, p.y_m);
  const geo::RowGrid grid =
      min_y <= max_y
          ? geo::GridOver(min_y, max_y, options.coverage_row_spacing_m, options.coverage_max_rows)
          : geo::RowGrid{};
  r.coverage_row_spacing_m = grid.h_m;
  const double reach = m.disc_half_spacing_m + m.ring_outer_radius_m;
  const std::vector<geo::Intervals> reachable =
      geo::ReachableRows(replay.outline(), grid, reach, std::max(0.0, plan.clearance_m));
  geo::CoverageFigures figures =
      geo::MeasureCoverage(reachable, grid, replay.capsules(), plan.passes);
  if (plan.before) {
    // The rest of a run: each pass is judged on what was covered before it and what it covers,
    // together; each part is measured alone too.
    r.resumed = true;
    std::vector<geo::Capsule> before;
    std::vector<geo::SweptPose> logged;
    for (const LoggedPose& q : plan.before->logged)
      logged.push_back({q.t_s, q.x_m, q.y_m, q.heading_rad, q.pass, q.after_gap});
    geo::SweepOfLoggedPoses(m, logged, options.merge_deviation_m, &before);
    const std::vector<geo::Intervals> done = RowsOf(plan.before->done, grid);
    auto per_pass = [](const geo::CoverageFigures& f) {
      std::vector<CheckPassCoverage> out;
      for (const geo::AreaFigures& a : f.passes)
        out.push_back({a.covered_area_m2, a.uncovered_area_m2, a.coverage_ratio, {}});
      return out;
    };
    r.passes_by_rest = per_pass(figures);
    r.passes_before = per_pass(geo::MeasureCoverage(reachable, grid, before, plan.passes, &done));
    std::vector<geo::Capsule> both = replay.capsules();
    both.insert(both.end(), before.begin(), before.end());
    figures = geo::MeasureCoverage(reachable, grid, both, plan.passes, &done);
  }
  r.reachable_area_m2 = figures.reachable_area_m2;
  r.covered_area_m2 = figures.overall.covered_area_m2;
  r.uncovered_area_m2 = figures.overall.uncovered_area_m2;
  r.coverage_ratio = figures.overall.coverage_ratio;
  r.coverage_ok = figures.reachable_area_m2 > 0.0 && !plan.trajectory.empty();
  if (figures.reachable_area_m2 <= 0.0)
    coverage_problem = "the site has no reachable region for this machine and margin";
  for (size_t p = 0; p < figures.passes.size(); ++p) {
    const geo::AreaFigures& f = figures.passes[p];
    CheckPassCoverage pass{f.covered_area_m2, f.uncovered_area_m2, f.coverage_ratio, {}};
    for (const auto& g : f.widest_gaps) pass.widest_gaps.push_back({g.y_m, g.x0_m, g.x1_m});
    r.passes.push_back(pass);
    r.pass_coverage_ratio.push_back(f.coverage_ratio);
    if (f.coverage_ratio < options.min_coverage_ratio) {
      r.coverage_ok = false;
      if (coverage_problem.empty()) {
        coverage_problem =
            Format("pass %zu covers %.2f %% of the reachable region (%.3f of %.3f m2; %.3f m2 left",
                   p + 1, 100.0 * f.coverage_ratio, f.covered_area_m2, figures.reachable_area_m2,
                   f.uncovered_area_m2);
        if (!f.widest_gaps.empty()) {
          const auto& g = f.widest_gaps.front();
          coverage_problem += Format(", the widest gap %.3f m at y = %.3f m, x %.3f to %.3f m",
                                     g.x1_m - g.x0_m, g.y_m, g.x0_m, g.x1_m);
        }
        coverage_problem += Format("), below %.2f %%", 100.0 * options.min_coverage_ratio);
      }
    }
  }

  std::string labels_problem, figures_problem;
  JudgeLabels(plan, m, &r, &labels_problem);
  JudgeFigures(plan, &r, &figures_problem);
  JudgeResumedHeader(plan, replay.outline(), &r, &figures_problem);

  for (const std::string& problem :
       {replay.replay_problem(), replay.sampling_problem(), replay.contact_problem(),
        turning_problem, coverage_problem, labels_problem, figures_problem})
    if (!problem.empty()) r.problems.push_back(problem);
  if (!r.problems.empty()) r.first_violation = r.problems.front();
  return r;
}

}  // namespace trowel::planner
