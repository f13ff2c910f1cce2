#include "planner/resume.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "coverage/geometry.h"
#include "dynamics/csv.h"
#include "dynamics/steady_state.h"

namespace trowel::planner {
namespace {

// Outliers (resume.h): the least residual that makes a glitch, in position and heading, and the
// multiple of the log's median residual that does where the noise is larger.
constexpr double kOutlierFloor_m = 0.05;
constexpr double kOutlierFloor_rad = 0.2;
constexpr double kOutlierMedians = 8.0;
// Nothing is counted as swept across a stretch of the log longer than this with no kept row.
constexpr double kGap_s = 1.0;
// Times may reach past the plan's end by rounding only.
constexpr double kTimeTolerance_s = 1e-6;

std::string Format(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buffer[200];
  std::snprintf(buffer, sizeof buffer, format, a, b, c);
  return buffer;
}

// Where the rows i1, i2 (in that order of distance from i, on one side) put the machine at
// row i's time, moving at constant velocity; position and heading.
struct Predicted {
  double x = 0, y = 0, h = 0;
};
Predicted Extrapolate(const std::vector<dynamics::LogSample>& s, size_t i, size_t near,
                      size_t far) {
  const double dt = s[near].t_s - s[far].t_s;
  const double f = dt != 0.0 ? (s[i].t_s - s[near].t_s) / dt : 0.0;
  const double dh = coverage::WrapAngle(s[near].heading_rad - s[far].heading_rad);
  return {s[near].x_m + f * (s[near].x_m - s[far].x_m),
          s[near].y_m + f * (s[near].y_m - s[far].y_m), s[near].heading_rad + f * dh};
}

}  // namespace

std::vector<dynamics::State> SegmentStartStates(const std::vector<PlanSegment>& segments,
                                                const std::vector<dynamics::Sample>& samples) {
  std::vector<dynamics::State> starts;
  size_t k = 0;
  for (const PlanSegment& seg : segments) {
    while (k < samples.size() && samples[k].t_s < seg.start_s - 1e-9) ++k;
    if (k == samples.size() || samples[k].t_s > seg.start_s + 1e-9) return {};
    starts.push_back(samples[k].state);
  }
  return starts;
}

std::optional<ResumeLog> ParseResumeLog(const std::string& text, const std::string& source,
                                        std::string* error) {
  std::string message;
  const std::optional<dynamics::CsvTable> table = dynamics::ParseCsv(text, source, &message);
  if (!table) {
    if (error) *error = message;
    return std::nullopt;
  }
  std::optional<dynamics::CalibrationRun> run = dynamics::CalibrationRunOf(*table, error);
  if (!run) return std::nullopt;
  ResumeLog log{std::move(*run), {}};
  const int column = table->Column("pass");
  log.pass.assign(log.run.samples.size(), std::nullopt);
  if (column < 0) return log;
  for (size_t i = 0; i < table->rows.size() && i < log.pass.size(); ++i) {
    double v = 0.0;
    if (!dynamics::CsvNumber(*table, table->rows[i], column, &v, &message)) {
      if (error) *error = message;
      return std::nullopt;
    }
    if (v != std::floor(v) || std::fabs(v) > 1e6) {
      // (A number too large for a pass is one, but of no plan: ResumptionFromLog, which knows
      // the plan's passes, names them.)
      if (error)
        *error = source + " line " + std::to_string(table->rows[i].line) + ", column pass: '" +
                 table->rows[i].fields[static_cast<size_t>(column)] +
                 (v != std::floor(v) ? "' is not a whole number"
                                     : "' is no pass of any plan (passes are 0-based)");
      return std::nullopt;
    }
    log.pass[i] = static_cast<int>(v);
  }
  return log;
}

Resumption ResumptionFromLog(const ResumeLog& log, const InterruptedPlan& plan,
                             const coverage::Site& site, const dynamics::Machine& machine,
                             std::vector<coverage::PolygonWithHoles> done, LogReading* reading) {
  const std::vector<dynamics::LogSample>& s = log.run.samples;
  const std::string& source = log.run.source;
  auto fail = [&](size_t i, const std::string& what) {
    throw std::invalid_argument(source + " line " + std::to_string(s[i].line) + ": " + what);
  };
  if (s.empty()) throw std::invalid_argument(source + ": no samples (header only)");
  // Times and passes first: they do not depend on the poses.
  std::vector<int> pass(s.size(), 0);
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i].t_s < -kTimeTolerance_s)
      fail(i, Format("t_s = %.6g is before the plan's start (0 s)", s[i].t_s));
    if (s[i].t_s > plan.end_s + kTimeTolerance_s)
      fail(i, Format("t_s = %.6g is beyond the plan's end (%.6g s): is the log on the plan's "
                     "clock?",
                     s[i].t_s, plan.end_s));
    if (log.pass[i]) {
      pass[i] = *log.pass[i];
      if (pass[i] < 0 || pass[i] >= plan.passes)
        fail(i, "pass " + std::to_string(pass[i]) + " is not one of the plan's passes (0 to " +
                    std::to_string(plan.passes - 1) + ", 0-based)");
      continue;
    }
    // The pass of the segment in force at the row's time.
    const auto after =
        std::upper_bound(plan.segments.begin(), plan.segments.end(), s[i].t_s + kTimeTolerance_s,
                         [](double t, const PlanSegment& seg) { return t < seg.start_s; });
    pass[i] = after == plan.segments.begin() ? 0 : std::prev(after)->pass;
  }

  // Residuals of each row against the rows before it and after it (resume.h), in two rounds:
  // the second extrapolates past the rows the first found to be glitches, so that a glitch next
  // to a row (the last one, judged on one side only) does not make that row one too.
  const size_t n = s.size();
  std::vector<char> glitch(n, 0);
  std::vector<double> back_m(n), ahead_m(n), back_rad(n), ahead_rad(n);
  // The two rows nearest to i on one side (step −1 or +1) that are no glitch, within a few rows
  // and without a gap; false where there are none.
  auto pair_of = [&](size_t i, int step, size_t* near, size_t* far) {
    size_t found[2];
    int count = 0;
    for (long j = static_cast<long>(i) + step; j >= 0 && j < static_cast<long>(n) && count < 2 &&
                                               std::labs(j - static_cast<long>(i)) <= 4;
         j += step) {
      if (glitch[static_cast<size_t>(j)]) continue;
      found[count++] = static_cast<size_t>(j);
    }
    if (count < 2 || std::fabs(s[found[1]].t_s - s[i].t_s) > 2.0 * kGap_s) return false;
    *near = found[0];
    *far = found[1];
    return true;
  };
  double residual_m = 0.0;
  for (int round = 0; round < 2; ++round) {
    for (size_t i = 0; i < n; ++i) {
      back_m[i] = ahead_m[i] = back_rad[i] = ahead_rad[i] = -1;
      size_t near = 0, far = 0;
      if (pair_of(i, -1, &near, &far)) {
        const Predicted p = Extrapolate(s, i, near, far);
        back_m[i] = std::hypot(s[i].x_m - p.x, s[i].y_m - p.y);
        back_rad[i] = std::fabs(coverage::WrapAngle(s[i].heading_rad - p.h));
      }
      if (pair_of(i, +1, &near, &far)) {
        const Predicted p = Extrapolate(s, i, near, far);
        ahead_m[i] = std::hypot(s[i].x_m - p.x, s[i].y_m - p.y);
        ahead_rad[i] = std::fabs(coverage::WrapAngle(s[i].heading_rad - p.h));
      }
    }
    auto median = [](std::vector<double> v) {
      v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return x < 0; }), v.end());
      if (v.empty()) return 0.0;
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    residual_m = median(back_m);
    const double residual_rad = median(back_rad);
    const double limit_m = std::max(kOutlierFloor_m, kOutlierMedians * residual_m);
    const double limit_rad = std::max(kOutlierFloor_rad, kOutlierMedians * residual_rad);
    auto off = [](double r, double limit) { return r < 0 || r > limit; };
    std::vector<char> next(n, 0);
    for (size_t i = 0; i < n; ++i) {
      const bool judged = back_m[i] >= 0 || ahead_m[i] >= 0;
      // Far on every side that has rows: the last row has none after it, and is judged on the
      // rows before alone.
      const bool off_m = off(back_m[i], limit_m) && off(ahead_m[i], limit_m);
      const bool off_rad = off(back_rad[i], limit_rad) && off(ahead_rad[i], limit_rad);
      next[i] = judged && (off_m || off_rad);
    }
    glitch = std::move(next);
  }

  LogReading r;
  r.rows = static_cast<int>(n);
  r.residual_m = residual_m;
  Resumption resume;
  const double v_max = dynamics::MaxSpeed(machine);
  const coverage::Region pour{site.pour};
  for (size_t i = 0; i < n; ++i) {
    if (glitch[i]) {
      ++r.glitches;
      continue;
    }
    const coverage::Point2 p{s[i].x_m, s[i].y_m};
    if (!coverage::Contains(pour, p))
      fail(i, Format("the pose (%.3f, %.3f) is off the slab (outside the pour or in a blockout)",
                     p.x_m, p.y_m));
    for (const coverage::Obstacle& o : site.obstacles) {
      const bool inside = o.is_circle()
                              ? std::hypot(p.x_m - o.centre.x_m, p.y_m - o.centre.y_m) < o.radius_m
                              : coverage::Contains(coverage::Region{o.polygon}, p);
      if (inside)
        fail(i, Format("the pose (%.3f, %.3f) is inside ", p.x_m, p.y_m) +
                    coverage::DescribeFeature(o.feature_index, o.name, "an obstacle"));
    }
    LoggedPose q{s[i].t_s, p.x_m, p.y_m, s[i].heading_rad, pass[i], false};
    if (!resume.before.logged.empty()) {
      const LoggedPose& before = resume.before.logged.back();
      const double dt = q.t_s - before.t_s;
      const double d = std::hypot(q.x_m - before.x_m, q.y_m - before.y_m);
      q.after_gap = dt > kGap_s || d > 2.0 * v_max * dt + 0.1;
      r.gaps += q.after_gap;
    }
    resume.before.logged.push_back(q);
  }
  if (resume.before.logged.empty())
    throw std::invalid_argument(source +
                                ": every row is a tracking glitch: no pose to resume from");
  const LoggedPose& last = resume.before.logged.back();
  // The plan is continued from the last pose where the machine still followed it (within 10 cm
  // of the plan's pose at that time): a machine pushed aside did not drive the plan while it
  // was being pushed. Not over more than a minute: a log that long off the plan is of another.
  double followed_until_s = last.t_s;
  if (!plan.samples.empty()) {
    std::vector<double> off;
    for (const LoggedPose& q : resume.before.logged) {
      const auto at =
          std::lower_bound(plan.samples.begin(), plan.samples.end(), q.t_s,
                           [](const dynamics::Sample& a, double t) { return a.t_s < t; });
      const dynamics::Sample& p = at == plan.samples.end() ? plan.samples.back() : *at;
      off.push_back(std::hypot(q.x_m - p.state.x_m, q.y_m - p.state.y_m));
    }
    for (size_t i = off.size(); i-- > 0;) {
      const double t = resume.before.logged[i].t_s;
      if (last.t_s - t > 60.0) break;
      if (off[i] <= 0.1) {
        followed_until_s = t;
        break;
      }
    }
    std::nth_element(off.begin(), off.begin() + static_cast<long>(off.size() / 2), off.end());
    r.median_off_plan_m = off[off.size() / 2];
  }
  // Nor was the machine on the plan's pass of the time once it no longer followed the plan: a
  // push across a pass's end leaves it on the pass it was on (a row's own pass column aside).
  if (!log.pass.empty()) {
    std::optional<int> on_pass;
    for (size_t i = 0, kept = 0; i < n; ++i) {
      if (glitch[i]) continue;
      LoggedPose& q = resume.before.logged[kept++];
      if (q.t_s <= followed_until_s)
        on_pass = q.pass;
      else if (on_pass && !log.pass[i])
        q.pass = *on_pass;
    }
  }
  resume.start.x_m = last.x_m;
  resume.start.y_m = last.y_m;
  resume.start.heading_rad = last.heading_rad;
  resume.first_pass = last.pass;
  resume.resumed_at_s = last.t_s;
  resume.before.done = std::move(done);
  resume.plan_pass_ratios = plan.pass_ratios;
  if (plan.segment_starts.size() == plan.segments.size())
    for (size_t j = 0; j < plan.segments.size(); ++j)
      if (plan.segments[j].start_s >= followed_until_s) {
        resume.continuation.push_back(plan.segments[j]);
        resume.continuation_starts.push_back(plan.segment_starts[j]);
      }
  if (reading) *reading = r;
  return resume;
}

}  // namespace trowel::planner
