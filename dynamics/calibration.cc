#include "dynamics/calibration.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "dynamics/model.h"

namespace trowel::dynamics {
namespace {

constexpr int kMinWindowSamples = 4;     // 12 residuals for the 6 unknowns of a window's state
constexpr int kStateSize = 6;            // x, y, heading, u, w, Ω
constexpr double kChiMedian3 = 1.5382;   // median of √χ²(3): a 3-D residual norm at unit noise
constexpr double kMinNoiseLevel = 1e-3;  // floor of the measured noise (noise-free logs)
constexpr double kSearchFactor = 100.0;  // k and μ stay within this factor of the start
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Number(double v, int precision = 6) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

// The value part of a scalar or a Ceres Jet, for decisions that must not be differentiated.
inline double ScalarOf(double v) { return v; }
template <typename T, int N>
double ScalarOf(const ceres::Jet<T, N>& v) {
  return v.a;
}

// Angle difference wrapped to (−π, π], so that wrapped and unwrapped headings compare alike.
template <typename T>
T WrapAngle(const T& a) {
  using std::atan2;
  using std::cos;
  using std::sin;
  return atan2(sin(a), cos(a));
}

bool SameCommand(const DiscCommand& a, const DiscCommand& b) {
  return a.theta1_rad == b.theta1_rad && a.theta2_rad == b.theta2_rad &&
         a.omega1_radps == b.omega1_radps && a.omega2_radps == b.omega2_radps;
}

// The largest stiffness for which a tilt stays inside the model's range: θ_max(k) =
// 2Δ0/√(R1² + R2²) with Δ0 = W/(2kA) falls with k, so |θ| < θ_max ⇔ k < W/(A·√(R1² + R2²)·|θ|).
double StiffnessLimit(const Machine& m, double tilt_rad) {
  if (tilt_rad == 0.0) return std::numeric_limits<double>::infinity();
  const double r1 = m.ring_inner_radius_m, r2 = m.ring_outer_radius_m;
  const double load_n = m.mass_kg * kGravity_mps2 + 2.0 * AdhesionForce(m);
  return load_n / (RingArea(m) * std::sqrt(r1 * r1 + r2 * r2) * std::fabs(tilt_rad));
}

// Holds Ceres' (glog's) logging to fatal messages while alive. Ceres reports on stderr what the
// calibration handles itself (rejected steps, a rank-deficient Jacobian); the CLI's output must
// stay its own. Not thread-safe, like glog's flags.
class QuietCeresLog {
 public:
  QuietCeresLog() : saved_(FLAGS_minloglevel) { FLAGS_minloglevel = google::GLOG_FATAL; }
  ~QuietCeresLog() { FLAGS_minloglevel = saved_; }
  QuietCeresLog(const QuietCeresLog&) = delete;
  QuietCeresLog& operator=(const QuietCeresLog&) = delete;

 private:
  int saved_;
};

// A stretch of one run replayed from its own initial state.
struct Window {
  int run = 0;
  int first = 0;  // index of the first sample in the run
  int count = 0;
  double stiffness_limit = 0.0;  // the model is valid for k below this (tilts in the window)
};

// Replays samples[first .. first+count) from state s at samples[first].t_s, holding each row's
// command until the next row. Calls on_sample(i, state) for i = 0 .. count−1. The physics is
// model.h's, for T = double and T = Jet alike.
//
// Each interval between samples is cut into equal RK4 steps no longer than max_step_s and than a
// quarter of the fastest time constant under the held command, min(m, I/L²)/(D1 + D2): a fit
// that tries a large friction (say, along a direction the logs do not determine) must not step
// past RK4's stability limit and read the integration error as information.
template <typename T, typename OnSample>
void ReplayWindow(const Machine& m, double yaw_inertia, const MortarFit<T>& p,
                  const std::vector<LogSample>& samples, int first, int count, double max_step_s,
                  BodyState<T> s, OnSample on_sample) {
  constexpr double kStepsPerTimeConstant = 4.0;
  const double half = m.disc_half_spacing_m;
  const double inertia_kg = std::min(m.mass_kg, yaw_inertia / (half * half));
  on_sample(0, s);
  std::array<DiscContact<T>, 2> discs;
  const DiscCommand* held = nullptr;
  double step_s = max_step_s;
  for (int i = 1; i < count; ++i) {
    const LogSample& from = samples[static_cast<size_t>(first + i - 1)];
    const double dt = samples[static_cast<size_t>(first + i)].t_s - from.t_s;
    // Contacts are constant while a command is held: recompute only when it changes.
    if (held == nullptr || !SameCommand(*held, from.command)) {
      discs = ContactsOf(m, p, from.command);
      held = &from.command;
      const double damping =
          ScalarOf(discs[0].damping_n_s_per_m) + ScalarOf(discs[1].damping_n_s_per_m);
      step_s = std::min(max_step_s, inertia_kg / damping / kStepsPerTimeConstant);
    }
    const int steps = std::max(1, static_cast<int>(std::ceil(dt / step_s - 1e-9)));
    const double h = dt / steps;
    for (int k = 0; k < steps; ++k) s = Rk4Step(m, yaw_inertia, discs, s, h);
    on_sample(i, s);
  }
}

// Simulated minus logged pose, in units of the expected noise.
template <typename T>
std::array<T, 3> PoseResidual(const BodyState<T>& s, const LogSample& logged,
                              double inverse_sigma_position, double inverse_sigma_heading) {
  return {(s.x_m - logged.x_m) * inverse_sigma_position,
          (s.y_m - logged.y_m) * inverse_sigma_position,
          WrapAngle(s.heading_rad - logged.heading_rad) * inverse_sigma_heading};
}

// What a stage's residuals are measured against: shared by every window's cost function and
// changed between stages.
struct StageLoss {
  double cauchy_scale = 0.0;  // 0: plain least squares
};

// The residuals of one window: three per sample (x, y, heading), each sample's triple scaled so
// that its squared norm is the Cauchy loss ρ(e²) = a²·log(1 + e²/a²) of its squared norm e².
// The loss is applied here rather than by a ceres::LossFunction because a LossFunction acts on a
// whole residual block, and a window is one block (one simulation) holding many samples.
//
// Parameter blocks: log(k/k0), log(μ/μ0), stick ratio, window initial state (6). Log scaling
// keeps k and μ positive and makes their steps and covariance relative.
class WindowResidual {
 public:
  WindowResidual(const Machine& machine, double yaw_inertia, const MortarFit<double>& start,
                 const std::vector<LogSample>& samples, const Window& window,
                 const CalibrationOptions& options, const StageLoss& loss)
      : machine_(machine),
        yaw_inertia_(yaw_inertia),
        start_(start),
        samples_(samples),
        window_(window),
        max_step_s_(options.max_step_s),
        inverse_sigma_position_(1.0 / options.position_sigma_m),
        inverse_sigma_heading_(1.0 / options.heading_sigma_rad),
        loss_(loss) {}

  template <typename T>
  bool operator()(const T* log_stiffness, const T* log_friction, const T* stick_ratio,
                  const T* state, T* residuals) const {
    using std::exp;
    using std::log1p;
    using std::sqrt;
    const MortarFit<T> p{start_.stiffness_n_per_m3 * exp(log_stiffness[0]),
                         start_.friction * exp(log_friction[0]), stick_ratio[0]};
    // Beyond this the back of a ring lifts off in this window and the model has no answer:
    // report the point as invalid so the solver steps back.
    if (!(ScalarOf(p.stiffness_n_per_m3) < window_.stiffness_limit)) return false;
    const BodyState<T> start{state[0], state[1], state[2], state[3], state[4], state[5]};
    const double a2 = loss_.cauchy_scale * loss_.cauchy_scale;
    ReplayWindow(
        machine_, yaw_inertia_, p, samples_, window_.first, window_.count, max_step_s_, start,
        [&](int i, const BodyState<T>& s) {
          std::array<T, 3> e = PoseResidual(s, samples_[static_cast<size_t>(window_.first + i)],
                                            inverse_sigma_position_, inverse_sigma_heading_);
          if (a2 > 0.0) {
            // Scale by √(ρ(e²)/e²) = √(log(1 + x)/x), x = e²/a², which is 1 − x/4 + …
            // near 0 (the series avoids 0/0 and keeps the derivative finite).
            const T x = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) / a2;
            const T factor = ScalarOf(x) > 1e-8 ? T(sqrt(log1p(x) / x)) : T(1.0 - x * 0.25);
            for (T& v : e) v = v * factor;
          }
          for (int c = 0; c < 3; ++c) residuals[3 * i + c] = e[static_cast<size_t>(c)];
        });
    return true;
  }

 private:
  const Machine& machine_;
  double yaw_inertia_;
  MortarFit<double> start_;
  const std::vector<LogSample>& samples_;
  Window window_;
  double max_step_s_;
  double inverse_sigma_position_;
  double inverse_sigma_heading_;
  const StageLoss& loss_;
};

// A first guess of a window's state from its first samples: the logged pose, and velocities from
// a straight-line fit over up to five samples, turned into the body frame.
std::array<double, kStateSize> GuessState(const std::vector<LogSample>& samples, int first,
                                          int count) {
  const int n = std::min(count, 5);
  const LogSample& s0 = samples[static_cast<size_t>(first)];
  double st = 0, sx = 0, sy = 0, sh = 0, stt = 0, stx = 0, sty = 0, sth = 0;
  double heading = s0.heading_rad;  // unwrapped along the window
  for (int i = 0; i < n; ++i) {
    const LogSample& s = samples[static_cast<size_t>(first + i)];
    if (i > 0) {
      heading += WrapAngle(s.heading_rad - samples[static_cast<size_t>(first + i - 1)].heading_rad);
    }
    const double t = s.t_s - s0.t_s;
    st += t;
    sx += s.x_m;
    sy += s.y_m;
    sh += heading;
    stt += t * t;
    stx += t * s.x_m;
    sty += t * s.y_m;
    sth += t * heading;
  }
  const double denominator = n * stt - st * st;
  auto slope = [&](double sv, double stv) {
    return denominator > 0.0 ? (n * stv - st * sv) / denominator : 0.0;
  };
  const double vx = slope(sx, stx), vy = slope(sy, sty);
  const double c = std::cos(s0.heading_rad), sn = std::sin(s0.heading_rad);
  return {s0.x_m, s0.y_m, s0.heading_rad, vx * c + vy * sn, -vx * sn + vy * c, slope(sh, sth)};
}

// Cuts each run into round(duration / window_s) windows of equal duration; a window with fewer
// than kMinWindowSamples samples (sparse or gappy logs) joins the one before it.
std::vector<Window> CutWindows(const Machine& m, const std::vector<CalibrationRun>& runs,
                               double window_s) {
  std::vector<Window> windows;
  for (size_t r = 0; r < runs.size(); ++r) {
    const std::vector<LogSample>& samples = runs[r].samples;
    const double t0 = samples.front().t_s;
    const double duration = samples.back().t_s - t0;
    const long n = std::max(1L, std::lround(duration / window_s));
    std::vector<Window> cut;
    int first = 0;
    for (long j = 0; j < n; ++j) {
      const double end = t0 + duration * static_cast<double>(j + 1) / static_cast<double>(n);
      int last = first;
      while (last < static_cast<int>(samples.size()) &&
             (j + 1 == n || samples[static_cast<size_t>(last)].t_s < end))
        ++last;
      if (last > first) cut.push_back({static_cast<int>(r), first, last - first, 0.0});
      first = last;
    }
    // Merge short windows into their predecessor (or, for the first, into its successor).
    std::vector<Window> merged;
    for (const Window& w : cut) {
      if (!merged.empty() &&
          (w.count < kMinWindowSamples || merged.back().count < kMinWindowSamples))
        merged.back().count += w.count;
      else
        merged.push_back(w);
    }
    for (Window& w : merged) {
      w.stiffness_limit = std::numeric_limits<double>::infinity();
      for (int i = 0; i < w.count; ++i) {
        const DiscCommand& c = samples[static_cast<size_t>(w.first + i)].command;
        w.stiffness_limit = std::min(
            {w.stiffness_limit, StiffnessLimit(m, c.theta1_rad), StiffnessLimit(m, c.theta2_rad)});
      }
      windows.push_back(w);
    }
  }
  return windows;
}

// Checks what the log reader cannot: enough samples, and every sample usable by the model at
// the starting profile's stiffness.
bool CheckRuns(const Machine& m, const std::vector<CalibrationRun>& runs, std::string* error) {
  if (runs.empty()) {
    *error = "no runs to calibrate from";
    return false;
  }
  const double start_limit = MaxModelTilt(m, m.mortar.stiffness_n_per_m3);
  for (const CalibrationRun& run : runs) {
    if (run.samples.size() < static_cast<size_t>(kMinWindowSamples)) {
      *error = run.source + ": needs at least " + std::to_string(kMinWindowSamples) +
               " samples, has " + std::to_string(run.samples.size());
      return false;
    }
    for (size_t i = 0; i < run.samples.size(); ++i) {
      const LogSample& s = run.samples[i];
      const std::string where = run.source + " line " + std::to_string(s.line) + ": ";
      const double values[] = {s.t_s,
                               s.x_m,
                               s.y_m,
                               s.heading_rad,
                               s.command.theta1_rad,
                               s.command.theta2_rad,
                               s.command.omega1_radps,
                               s.command.omega2_radps};
      for (double v : values) {
        if (!std::isfinite(v)) {
          *error = where + "not a finite number";
          return false;
        }
      }
      if (i > 0 && !(s.t_s > run.samples[i - 1].t_s)) {
        *error = where + "t_s must increase";
        return false;
      }
      if (!(s.command.omega1_radps * s.command.omega2_radps < 0.0)) {
        *error = where + "omega1_radps and omega2_radps must be non-zero and of opposite sign";
        return false;
      }
      for (const auto& [name, tilt] :
           {std::pair<const char*, double>{"theta1_rad", s.command.theta1_rad},
            {"theta2_rad", s.command.theta2_rad}}) {
        if (!(std::fabs(tilt) < start_limit)) {
          *error = where + name + " = " + Number(tilt) +
                   " is at or beyond the model's theta_max = " + Number(start_limit) +
                   " rad for the starting stiffness " + Number(m.mortar.stiffness_n_per_m3) +
                   " N/m^3 (the back of the ring would lift off); start from a softer mortar";
          return false;
        }
      }
    }
  }
  return true;
}

std::string TerminationName(ceres::TerminationType t) {
  std::string name = ceres::TerminationTypeToString(t);
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return name;
}

// Why a parameter cannot be told from the runs, in words a crew can act on.
std::string Hint(FitParameter p) {
  switch (p) {
    case FitParameter::kStiffness:
      return "k is fixed by the saturation speed: the runs need tilts held long enough to "
             "reach a steady speed";
    case FitParameter::kFriction:
      return "mu is fixed by the rise time: the runs need a change of speed (a start from rest "
             "or a change of tilt)";
    case FitParameter::kStickRatio:
      return "the stick ratio is told apart from k only by runs at two or more tilt magnitudes";
  }
  return "";
}

// The whole fit: the problem, its parameters and the stages run on it.
class Fit {
 public:
  // Starts from the given mortar values (k, μ, c/a); the profile's are what Hold returns to.
  Fit(const Machine& machine, const std::vector<CalibrationRun>& runs,
      const CalibrationOptions& options, double window_s, const MortarFit<double>& initial)
      : machine_(machine),
        runs_(runs),
        options_(options),
        yaw_inertia_(machine.YawInertia()),
        start_(MortarFitOf(machine)),
        windows_(CutWindows(machine, runs, window_s)) {
    log_stiffness_ = std::log(initial.stiffness_n_per_m3 / start_.stiffness_n_per_m3);
    log_friction_ = std::log(initial.friction / start_.friction);
    stick_ratio_ = initial.stick_ratio;
    states_.resize(windows_.size());
    ceres::Problem::Options problem_options;
    problem_options.enable_fast_removal = false;
    problem_ = std::make_unique<ceres::Problem>(problem_options);
    problem_->AddParameterBlock(&log_stiffness_, 1);
    problem_->AddParameterBlock(&log_friction_, 1);
    problem_->AddParameterBlock(&stick_ratio_, 1);
    // k and μ are searched within a factor kSearchFactor of the starting profile: enough for any
    // plausible start, and it keeps a parameter the logs do not determine from wandering off to
    // where the model means nothing.
    for (double* log_value : {&log_stiffness_, &log_friction_}) {
      problem_->SetParameterLowerBound(log_value, 0, -std::log(kSearchFactor));
      problem_->SetParameterUpperBound(log_value, 0, std::log(kSearchFactor));
    }
    problem_->SetParameterLowerBound(&stick_ratio_, 0, 0.0);
    problem_->SetParameterUpperBound(&stick_ratio_, 0, 1.0);
    for (size_t w = 0; w < windows_.size(); ++w) {
      const Window& window = windows_[w];
      const std::vector<LogSample>& samples = runs[static_cast<size_t>(window.run)].samples;
      states_[w] = GuessState(samples, window.first, window.count);
      auto* cost =
          new ceres::AutoDiffCostFunction<WindowResidual, ceres::DYNAMIC, 1, 1, 1, kStateSize>(
              new WindowResidual(machine_, yaw_inertia_, start_, samples, window, options_, loss_),
              3 * window.count);
      problem_->AddResidualBlock(cost, nullptr, &log_stiffness_, &log_friction_, &stick_ratio_,
                                 states_[w].data());
      residual_count_ += 3 * window.count;
    }
    for (double* p : {&log_stiffness_, &log_friction_, &stick_ratio_})
      problem_->SetParameterBlockConstant(p);
    for (FitParameter p : options.fit) Free(p);
  }

  double* Block(FitParameter p) {
    switch (p) {
      case FitParameter::kStiffness:
        return &log_stiffness_;
      case FitParameter::kFriction:
        return &log_friction_;
      case FitParameter::kStickRatio:
        return &stick_ratio_;
    }
    return nullptr;
  }

  // Lets a held parameter vary again; free() stays in the order of options.fit.
  void Free(FitParameter p) {
    if (std::find(free_.begin(), free_.end(), p) != free_.end()) return;
    problem_->SetParameterBlockVariable(Block(p));
    free_.push_back(p);
    std::vector<FitParameter> ordered;
    for (FitParameter q : options_.fit)
      if (std::find(free_.begin(), free_.end(), q) != free_.end()) ordered.push_back(q);
    free_ = ordered;
  }

  // Puts a parameter back to the starting profile's value and holds it there. The window states
  // go back to their guesses from the log: they were fitted together with the parameter's old
  // value, which may have wandered far along the direction the runs do not determine.
  void Hold(FitParameter p) {
    double* block = Block(p);
    *block = (p == FitParameter::kStickRatio) ? start_.stick_ratio : 0.0;
    problem_->SetParameterBlockConstant(block);
    free_.erase(std::remove(free_.begin(), free_.end(), p), free_.end());
    for (size_t w = 0; w < windows_.size(); ++w) {
      const Window& window = windows_[w];
      states_[w] =
          GuessState(runs_[static_cast<size_t>(window.run)].samples, window.first, window.count);
    }
  }

  // Whether the covariance of the other free parameters can be computed with p held where it
  // is: then p takes part in what makes the Jacobian singular.
  bool HoldingMakesRegular(FitParameter p) {
    double* block = Block(p);
    problem_->SetParameterBlockConstant(block);
    std::vector<FitParameter> saved = free_;
    free_.erase(std::remove(free_.begin(), free_.end(), p), free_.end());
    const bool regular = free_.empty() || CovarianceDiagonal().has_value();
    free_ = saved;
    problem_->SetParameterBlockVariable(block);
    return regular;
  }

  const std::vector<FitParameter>& free() const { return free_; }

  double Value(FitParameter p) const {
    switch (p) {
      case FitParameter::kStiffness:
        return start_.stiffness_n_per_m3 * std::exp(log_stiffness_);
      case FitParameter::kFriction:
        return start_.friction * std::exp(log_friction_);
      case FitParameter::kStickRatio:
        return stick_ratio_;
    }
    return kNaN;
  }

  MortarFit<double> Mortar() const {
    return {Value(FitParameter::kStiffness), Value(FitParameter::kFriction),
            Value(FitParameter::kStickRatio)};
  }

  // Runs one solver stage with the given Cauchy scale (0: least squares). A rough stage only
  // provides a start for the next, and stops at Ceres' default tolerances.
  CalibrationStage Solve(double cauchy_scale, bool rough = false) {
    loss_.cauchy_scale = cauchy_scale;
    ceres::Solver::Options o;
    o.minimizer_type = ceres::TRUST_REGION;
    o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    o.linear_solver_type = ceres::DENSE_SCHUR;
    // Window states are eliminated first (Schur complement): each touches one residual block.
    // A fresh ordering each time: Ceres drops the blocks held constant from the one it is given.
    o.linear_solver_ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (auto& x : states_) o.linear_solver_ordering->AddElementToGroup(x.data(), 0);
    for (FitParameter p : free_) o.linear_solver_ordering->AddElementToGroup(Block(p), 1);
    o.max_num_iterations = options_.max_iterations;
    if (!rough) {
      o.function_tolerance = 1e-12;
      o.gradient_tolerance = 1e-14;
      o.parameter_tolerance = 1e-12;
    }
    o.num_threads = 1;  // deterministic, and the machine is shared
    o.logging_type = ceres::SILENT;
    o.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary summary;
    {
      // Failed trial steps near an optimum are expected (and in the summary): keep Ceres from
      // logging them to stderr.
      QuietCeresLog quiet;
      ceres::Solve(o, problem_.get(), &summary);
    }
    CalibrationStage stage;
    stage.loss = cauchy_scale > 0.0 ? "cauchy" : "least squares";
    stage.loss_scale = cauchy_scale;
    stage.iterations = static_cast<int>(summary.iterations.size()) - 1;
    if (stage.iterations < 0) stage.iterations = 0;
    stage.initial_cost = summary.initial_cost;
    stage.final_cost = summary.final_cost;
    stage.termination = TerminationName(summary.termination_type);
    last_termination_ = summary.termination_type;
    last_message_ = summary.message;
    final_cost_ = summary.final_cost;
    return stage;
  }

  ceres::TerminationType last_termination() const { return last_termination_; }
  bool failed() const {
    return last_termination_ == ceres::FAILURE || last_termination_ == ceres::USER_FAILURE;
  }
  const std::string& last_message() const { return last_message_; }
  double loss_scale() const { return loss_.cauchy_scale; }

  // Calls f(window, i, sample, simulated state) for every sample, replayed in doubles at the
  // current parameters.
  template <typename F>
  void ForEachSample(F f) const {
    const MortarFit<double> p = Mortar();
    for (size_t w = 0; w < windows_.size(); ++w) {
      const Window& window = windows_[w];
      const std::vector<LogSample>& samples = runs_[static_cast<size_t>(window.run)].samples;
      const auto& x = states_[w];
      ReplayWindow(machine_, yaw_inertia_, p, samples, window.first, window.count,
                   options_.max_step_s, BodyState<double>{x[0], x[1], x[2], x[3], x[4], x[5]},
                   [&](int i, const BodyState<double>& s) {
                     f(window, window.first + i, samples[static_cast<size_t>(window.first + i)], s);
                   });
    }
  }

  // The noise level in units of the expected noise: the median residual norm over all samples,
  // scaled to a standard deviation. The median ignores glitches.
  double MeasureNoise() const {
    std::vector<double> norms;
    norms.reserve(static_cast<size_t>(residual_count_ / 3));
    ForEachSample([&](const Window&, int, const LogSample& logged, const BodyState<double>& s) {
      const auto e = PoseResidual(s, logged, 1.0 / options_.position_sigma_m,
                                  1.0 / options_.heading_sigma_rad);
      norms.push_back(std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]));
    });
    auto middle = norms.begin() + static_cast<std::ptrdiff_t>(norms.size() / 2);
    std::nth_element(norms.begin(), middle, norms.end());
    return std::max(*middle / kChiMedian3, kMinNoiseLevel);
  }

  int residual_count() const { return residual_count_; }
  int parameter_count() const {
    return static_cast<int>(free_.size()) + kStateSize * static_cast<int>(windows_.size());
  }
  // s² = 2·cost/(N − p): the residual variance that scales Ceres' (JᵀJ)⁻¹.
  double ResidualVariance() const {
    const int dof = residual_count_ - parameter_count();
    return dof > 0 ? 2.0 * final_cost_ / dof : kNaN;
  }

  // Column norms of the Jacobian for the free fitted parameters (in block units): zero means the
  // residuals do not depend on the parameter at all.
  std::vector<double> ColumnNorms() {
    std::vector<double*> blocks;
    for (FitParameter p : free_) blocks.push_back(Block(p));
    ceres::Problem::EvaluateOptions eval;
    // The free fitted blocks first, so that they are the first Jacobian columns.
    eval.parameter_blocks = blocks;
    for (auto& x : states_) eval.parameter_blocks.push_back(x.data());
    ceres::CRSMatrix jacobian;
    std::vector<double> norms(free_.size(), 0.0);
    if (!problem_->Evaluate(eval, nullptr, nullptr, nullptr, &jacobian)) return norms;
    for (int r = 0; r < jacobian.num_rows; ++r) {
      for (int k = jacobian.rows[static_cast<size_t>(r)];
           k < jacobian.rows[static_cast<size_t>(r) + 1]; ++k) {
        const int c = jacobian.cols[static_cast<size_t>(k)];
        if (c < static_cast<int>(free_.size()))
          norms[static_cast<size_t>(c)] +=
              jacobian.values[static_cast<size_t>(k)] * jacobian.values[static_cast<size_t>(k)];
      }
    }
    for (double& n : norms) n = std::sqrt(n);
    return norms;
  }

  // Unscaled (JᵀJ)⁻¹ diagonal for the free fitted parameters (in their block units: log k, log μ,
  // stick ratio), or nullopt when the Jacobian is singular. SPARSE_QR is fast on this block-
  // sparse Jacobian but gives up on a numerically rank-deficient one; DENSE_SVD then reports the
  // directions the logs do not determine as huge variances (its threshold here only rejects an
  // exactly singular Jacobian), which the caller judges.
  std::optional<std::vector<double>> CovarianceDiagonal() {
    std::vector<const double*> blocks;
    for (FitParameter p : free_) blocks.push_back(Block(p));
    for (const ceres::CovarianceAlgorithmType algorithm : {ceres::SPARSE_QR, ceres::DENSE_SVD}) {
      ceres::Covariance::Options o;
      o.algorithm_type = algorithm;
      o.min_reciprocal_condition_number = 1e-300;
      o.null_space_rank = 0;
      o.num_threads = 1;
      ceres::Covariance covariance(o);
      bool ok = false;
      {
        // A rank-deficient Jacobian is an expected outcome here, handled by the caller.
        QuietCeresLog quiet;
        ok = covariance.Compute(blocks, problem_.get());
      }
      if (!ok) continue;
      std::vector<double> diagonal;
      for (const double* b : blocks) {
        double v = kNaN;
        covariance.GetCovarianceBlock(b, b, &v);
        diagonal.push_back(v);
      }
      return diagonal;
    }
    return std::nullopt;
  }

  const std::vector<Window>& windows() const { return windows_; }

 private:
  const Machine& machine_;
  const std::vector<CalibrationRun>& runs_;
  const CalibrationOptions& options_;
  double yaw_inertia_;
  MortarFit<double> start_;
  std::vector<Window> windows_;
  std::vector<std::array<double, kStateSize>> states_;
  double log_stiffness_ = 0.0;
  double log_friction_ = 0.0;
  double stick_ratio_ = 1.0;
  StageLoss loss_;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<FitParameter> free_;
  int residual_count_ = 0;
  double final_cost_ = 0.0;
  ceres::TerminationType last_termination_ = ceres::FAILURE;
  std::string last_message_;
};

// Relative standard error of a parameter from its (JᵀJ)⁻¹ diagonal entry and a noise level (in
// units of the expected noise). The blocks of k and μ are logarithms, so their standard error is
// already relative; the stick ratio lives on [0, 1] and its standard error is judged against that
// range. Both are therefore noise·√diagonal.
double RelativeError(double diagonal, double noise_std) { return noise_std * std::sqrt(diagonal); }

// Identifiability: a parameter the runs do not determine is held at the starting profile's value
// (on_hold(parameter, reason)) and the rest refitted (on_stage(stage, label)), worst first: a
// near-null direction of JᵀJ inflates the variance of every parameter it touches, and once its
// main parameter is held the others are judged again. Returns the (JᵀJ)⁻¹ diagonal of the
// parameters left free, or nullopt when none is.
template <typename OnHold, typename OnStage>
std::optional<std::vector<double>> Identify(Fit* fit, const CalibrationOptions& options,
                                            OnHold on_hold, OnStage on_stage) {
  while (!fit->failed() && !fit->free().empty()) {
    std::optional<std::vector<double>> diagonal = fit->CovarianceDiagonal();
    FitParameter held = fit->free().front();
    std::string reason;
    if (!diagonal) {
      // Singular (to rounding): a parameter the residuals do not depend on at all shows as a zero
      // Jacobian column (the stick ratio of runs without tilt); otherwise the parameters whose
      // holding makes the rest regular are those the runs cannot tell apart, and the last of
      // them in options.fit is held (the order of `fit` is the order of priority).
      const std::vector<double> norms = fit->ColumnNorms();
      const size_t zero =
          static_cast<size_t>(std::find(norms.begin(), norms.end(), 0.0) - norms.begin());
      if (zero < norms.size()) {
        held = fit->free()[zero];
        reason = std::string("the runs do not depend on ") + FitParameterName(held) + " at all";
      } else {
        std::vector<FitParameter> involved;
        for (FitParameter p : fit->free())
          if (fit->HoldingMakesRegular(p)) involved.push_back(p);
        held = involved.empty() ? fit->free().back() : involved.back();
        std::string others;
        for (FitParameter p : involved) {
          if (p == held) continue;
          others += std::string(others.empty() ? "" : " and ") + FitParameterName(p);
        }
        reason = others.empty()
                     ? std::string("the runs do not determine ") + FitParameterName(held) +
                           " (the Jacobian is singular)"
                     : std::string("the runs cannot tell ") + FitParameterName(held) +
                           " apart from " + others + " (together they leave the Jacobian singular)";
      }
    } else {
      // Judged at the larger of the measured noise (robustly: glitches do not count) and the
      // expected noise, so that a noise-free log cannot make an undetermined parameter look
      // determined.
      const double noise = std::max(1.0, fit->MeasureNoise());
      size_t worst = 0;
      double worst_error = -1.0;
      for (size_t j = 0; j < diagonal->size(); ++j) {
        double rel = RelativeError((*diagonal)[j], noise);
        if (!std::isfinite(rel)) rel = std::numeric_limits<double>::infinity();
        if (rel > worst_error) worst_error = rel, worst = j;
      }
      if (worst_error <= options.max_relative_std_error) return diagonal;
      held = fit->free()[worst];
      reason = std::string("the runs determine ") + FitParameterName(held) +
               " only to a relative standard error of " +
               (std::isfinite(worst_error) ? Number(100.0 * worst_error, 3) + " %"
                                           : std::string("infinity")) +
               " (limit " + Number(100.0 * options.max_relative_std_error, 3) + " %)";
    }
    on_hold(held, reason);
    fit->Hold(held);
    // The window states restart from the log, so least squares first, as at the start.
    const double scale = fit->loss_scale();
    const std::string label = ", refit without " + std::string(FitParameterName(held));
    on_stage(fit->Solve(0.0), label.c_str());
    if (scale > 0.0 && !fit->failed()) on_stage(fit->Solve(scale), label.c_str());
  }
  return std::nullopt;
}

}  // namespace

const char* FitParameterName(FitParameter p) {
  switch (p) {
    case FitParameter::kStiffness:
      return "stiffness_n_per_m3";
    case FitParameter::kFriction:
      return "friction";
    case FitParameter::kStickRatio:
      return "stick_ratio";
  }
  return "?";
}

const char* CalibrationStatusName(CalibrationStatus s) {
  switch (s) {
    case CalibrationStatus::kConverged:
      return "converged";
    case CalibrationStatus::kNoConvergence:
      return "no_convergence";
    case CalibrationStatus::kFailed:
      return "failed";
    case CalibrationStatus::kInvalidInput:
      return "invalid_input";
  }
  return "?";
}

bool CalibrationOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (fit.empty()) return fail("fit: name at least one parameter");
  for (size_t i = 0; i < fit.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (fit[i] == fit[j])
        return fail(std::string("fit: ") + FitParameterName(fit[i]) + " appears twice");
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(window_s)) return fail("window_s must be a positive number");
  if (!positive(first_pass_window_s)) return fail("first_pass_window_s must be a positive number");
  if (!positive(max_step_s)) return fail("max_step_s must be a positive number");
  if (!positive(position_sigma_m)) return fail("position_sigma_m must be a positive number");
  if (!positive(heading_sigma_rad)) return fail("heading_sigma_rad must be a positive number");
  if (!positive(robust_loss_scale)) return fail("robust_loss_scale must be a positive number");
  if (robust_stages < 0) return fail("robust_stages must be zero or more");
  if (!positive(max_relative_std_error))
    return fail("max_relative_std_error must be a positive number");
  if (max_iterations < 1) return fail("max_iterations must be at least 1");
  return true;
}

CalibrationResult Calibrate(const Machine& machine, const std::vector<CalibrationRun>& runs,
                            const CalibrationOptions& options) {
  CalibrationResult result;
  result.machine = machine;
  std::string error;
  if (!options.IsValid(&error)) {
    result.status = CalibrationStatus::kInvalidInput;
    result.message = "calibration options: " + error;
    return result;
  }
  if (!ValidateMachine(machine, &error)) {
    result.status = CalibrationStatus::kInvalidInput;
    result.message = "starting profile: " + error;
    return result;
  }
  if (!CheckRuns(machine, runs, &error)) {
    result.status = CalibrationStatus::kInvalidInput;
    result.message = error;
    return result;
  }

  auto record = [&](CalibrationStage stage, const char* label) {
    if (label) stage.loss += label;
    result.stages.push_back(stage);
    result.iterations += stage.iterations;
  };

  // First pass: least squares on short windows. Each short window re-anchors on the log, so a
  // starting profile far from the truth cannot carry a replay into a wrong basin (a 5 s window
  // started with a stick ratio of 1 against a log made with 0.8 does).
  MortarFit<double> initial = MortarFitOf(machine);
  std::vector<FitParameter> held_first;
  const bool first_pass = options.window_s > options.first_pass_window_s;
  if (first_pass) {
    Fit first(machine, runs, options, options.first_pass_window_s, initial);
    const std::string label = " (" + Number(options.first_pass_window_s) + " s windows)";
    auto record_first = [&](CalibrationStage stage, const char* more) {
      record(stage, (label + (more ? more : "")).c_str());
    };
    record_first(first.Solve(0.0, /*rough=*/true), nullptr);
    // A parameter these runs cannot determine wanders along its flat direction and can take the
    // others with it (with μ → 0 nothing reaches its saturation speed, so k goes flat too). It
    // goes back to the profile's value and stays there until the main fit has converged.
    Identify(
        &first, options, [&](FitParameter p, const std::string&) { held_first.push_back(p); },
        record_first);
    if (!first.failed()) initial = first.Mortar();
  }

  Fit fit(machine, runs, options, options.window_s, initial);
  std::vector<ParameterEstimate> estimates;
  for (FitParameter p : options.fit) {
    ParameterEstimate e;
    e.parameter = p;
    e.initial = (p == FitParameter::kStiffness)  ? machine.mortar.stiffness_n_per_m3
                : (p == FitParameter::kFriction) ? machine.mortar.friction
                                                 : machine.mortar.stick_ratio;
    estimates.push_back(e);
  }
  auto estimate_of = [&](FitParameter p) -> ParameterEstimate& {
    for (ParameterEstimate& e : estimates)
      if (e.parameter == p) return e;
    return estimates.front();
  };

  auto hold = [&](FitParameter p, const std::string& reason) {
    ParameterEstimate& e = estimate_of(p);
    e.identifiable = false;
    e.std_error = kNaN;
    e.relative_std_error = kNaN;
    e.reason = "not identifiable: " + reason + "; " + Hint(p);
  };

  // Least squares, then robust stages at the measured noise level: from a start far from the
  // truth every residual is large, and a robust loss would call them all glitches.
  for (FitParameter p : held_first) fit.Hold(p);
  record(fit.Solve(0.0), nullptr);
  if (!first_pass) {
    // Without a first pass nothing has been judged yet: hold what the runs do not determine
    // before the robust stages, rather than let it wander through them.
    Identify(&fit, options, hold, record);
  } else if (!held_first.empty()) {
    // Judge the first pass's held parameters at this fit's optimum, where the long windows may
    // determine them after all; those that pass are fitted.
    for (FitParameter p : held_first) fit.Free(p);
    if (Identify(&fit, options, hold, record) && !fit.failed()) {
      const bool any_freed = std::any_of(held_first.begin(), held_first.end(), [&](FitParameter p) {
        return std::find(fit.free().begin(), fit.free().end(), p) != fit.free().end();
      });
      if (any_freed) record(fit.Solve(0.0), nullptr);
    }
  }
  for (int stage = 0; stage < options.robust_stages && !fit.failed(); ++stage)
    record(fit.Solve(options.robust_loss_scale * fit.MeasureNoise()), nullptr);
  std::optional<std::vector<double>> diagonal = Identify(&fit, options, hold, record);

  // Standard errors of what is left: Ceres' (JᵀJ)⁻¹ scaled by s².
  const double variance = fit.ResidualVariance();
  if (!fit.failed() && !fit.free().empty() && !diagonal) diagonal = fit.CovarianceDiagonal();
  for (ParameterEstimate& e : estimates) {
    e.value = fit.Value(e.parameter);
    if (!e.identifiable) {
      e.value = e.initial;
      continue;
    }
    const auto& free = fit.free();
    const size_t j =
        static_cast<size_t>(std::find(free.begin(), free.end(), e.parameter) - free.begin());
    if (!diagonal || j >= diagonal->size()) {
      e.std_error = e.relative_std_error = kNaN;
      continue;
    }
    const double block_se = std::sqrt(variance * (*diagonal)[j]);
    // k and μ are fitted as logarithms: SE(p) = p·SE(log p) to first order.
    e.std_error = (e.parameter == FitParameter::kStickRatio) ? block_se : e.value * block_se;
    e.relative_std_error = e.value != 0.0 ? e.std_error / std::fabs(e.value) : kNaN;
  }

  // The fitted replay and residual statistics per run.
  result.runs.resize(runs.size());
  for (size_t r = 0; r < runs.size(); ++r) {
    result.runs[r].source = runs[r].source;
    result.runs[r].samples = static_cast<int>(runs[r].samples.size());
    result.runs[r].fitted.resize(runs[r].samples.size());
  }
  for (const Window& w : fit.windows()) {
    result.runs[static_cast<size_t>(w.run)].windows += 1;
    result.runs[static_cast<size_t>(w.run)].window_starts.push_back(w.first);
  }
  std::vector<double> position_sum(runs.size(), 0.0), heading_sum(runs.size(), 0.0);
  std::vector<double> inlier_sum(runs.size(), 0.0);
  const double outlier_norm = 3.0 * fit.loss_scale();
  fit.ForEachSample([&](const Window& w, int i, const LogSample& logged,
                        const BodyState<double>& s) {
    RunFit& run = result.runs[static_cast<size_t>(w.run)];
    run.fitted[static_cast<size_t>(i)] = {logged.t_s, s};
    const double dx = s.x_m - logged.x_m, dy = s.y_m - logged.y_m;
    const double dh = WrapAngle(s.heading_rad - logged.heading_rad);
    position_sum[static_cast<size_t>(w.run)] += dx * dx + dy * dy;
    heading_sum[static_cast<size_t>(w.run)] += dh * dh;
    const auto e =
        PoseResidual(s, logged, 1.0 / options.position_sigma_m, 1.0 / options.heading_sigma_rad);
    if (outlier_norm > 0.0 && std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) > outlier_norm)
      ++run.outlier_samples;
    else
      inlier_sum[static_cast<size_t>(w.run)] += dx * dx + dy * dy;
  });
  for (size_t r = 0; r < runs.size(); ++r) {
    const double n = static_cast<double>(runs[r].samples.size());
    result.runs[r].position_rms_m = std::sqrt(position_sum[r] / n);
    result.runs[r].heading_rms_rad = std::sqrt(heading_sum[r] / n);
    result.runs[r].inlier_position_rms_m =
        std::sqrt(inlier_sum[r] / (n - result.runs[r].outlier_samples));
  }

  result.estimates = estimates;
  const MortarFit<double> fitted = fit.Mortar();
  result.machine.mortar.stiffness_n_per_m3 = fitted.stiffness_n_per_m3;
  result.machine.mortar.friction = fitted.friction;
  result.machine.mortar.stick_ratio = fitted.stick_ratio;
  result.residual_count = fit.residual_count();
  result.parameter_count = fit.parameter_count();
  result.residual_std = std::sqrt(variance);
  result.termination = result.stages.empty() ? "" : result.stages.back().termination;
  if (fit.failed()) {
    result.status = CalibrationStatus::kFailed;
    result.message = "the solver failed: " + fit.last_message();
  } else if (fit.last_termination() == ceres::NO_CONVERGENCE) {
    result.status = CalibrationStatus::kNoConvergence;
    result.message = "no convergence in " + std::to_string(options.max_iterations) +
                     " iterations: " + fit.last_message();
  } else {
    result.status = CalibrationStatus::kConverged;
    result.message = fit.last_message();
  }
  return result;
}

}  // namespace trowel::dynamics
