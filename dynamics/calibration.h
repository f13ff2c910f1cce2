// Calibration: fits the mortar parameters of a machine profile to logged runs.
//
// The model's defaults for mortar stiffness k and friction μ are effective values, not material
// constants (docs/dynamics-model.md), so they are fitted to runs of the real machine. Each run is
// replayed with its logged commands through the one templated model (model.h: ContactsOf and
// Rk4Step, instantiated with Ceres' Jet type for automatic derivatives), and k, μ and optionally
// the stick ratio c/a are chosen so that the simulated pose matches the logged pose in the least-
// squares sense. Every other profile value is held.
//
// Why this tells k and μ apart (docs/dynamics-model.md, (P18)): k sets the saturation speed (μ
// cancels out of it) and μ sets the rise time (k cancels out of it). A run must hold tilts long
// enough to show a speed, and change speed (start from rest, change tilt) to show a rise time.
//
// How (see calibration.cc for the details):
// - Windowed shooting. Each run is cut into windows of about `window_s`; each window is simulated
//   from its own initial state (pose and body velocities), which is fitted alongside the mortar
//   parameters (no continuity is imposed between windows). Errors of the model or of the logged
//   commands then cannot accumulate over a long run: a small yaw-rate error turns into a
//   position error that grows with the time since the replay started, and a window bounds it.
// - Residuals are the simulated minus the logged pose at each sample, in units of the expected
//   tracking noise (`position_sigma_m`, `heading_sigma_rad`); headings are compared modulo 2π.
// - Stages: least squares on short windows (`first_pass_window_s`), which only provides a start;
//   least squares on the full windows; then `robust_stages` stages with a Cauchy loss on each
//   sample's residual, scaled to the noise level measured robustly (median) after the stage
//   before, so that tracking glitches (a lost prism, a reflection) do not move the estimate.
// - Standard errors from ceres::Covariance. It returns (JᵀJ)⁻¹, which assumes residuals of
//   identity covariance (Ceres Solver documentation, "Covariance Estimation"); ours are in units
//   of the expected noise, so it is scaled by the residual variance s² = 2·cost/(N − p), cost
//   being the final (robust) cost, N the residuals and p the free parameters (docs/development.md).
//   k and μ are fitted as logarithms, so SE(k) = k·SE(log k).
// - A parameter the runs cannot determine is reported as not identifiable, with a reason, held at
//   the starting profile's value, and the rest refitted: see `max_relative_std_error`.
//
// Ceres stays inside calibration.cc: this header uses only the project's types.
#pragma once

#include <string>
#include <vector>

#include "dynamics/calibration_log.h"
#include "dynamics/machine.h"

namespace trowel::dynamics {

// The mortar parameters calibration can fit.
enum class FitParameter { kStiffness, kFriction, kStickRatio };

// The profile key of a parameter: "stiffness_n_per_m3", "friction", "stick_ratio".
const char* FitParameterName(FitParameter p);

struct CalibrationOptions {
  // What to fit; the rest of the profile is held. Non-empty, no repeats.
  std::vector<FitParameter> fit = {FitParameter::kStiffness, FitParameter::kFriction};

  // Length of a shooting window. Each run is cut into round(duration / window_s) windows (at
  // least one) of equal duration, each with its own fitted initial state. Long enough to contain a
  // rise (several time constants, ~0.7 s at the reference values), short enough that drift from
  // model error stays small.
  double window_s = 5.0;
  // Window length of a first least-squares pass, whose k, μ and c/a start the main fit (skipped
  // when window_s is not longer). Each short window re-anchors on the log, so a starting profile
  // far from the truth cannot carry a replay into a wrong basin.
  double first_pass_window_s = 1.0;

  // Largest RK4 step when replaying a run; each interval between samples is cut into equal steps
  // no longer than this, nor than a quarter of the fastest time constant under the command. It
  // need not match the step that made a synthetic log: against the simulator's 0.01 s steps, 0.1 s
  // moves the fitted k and μ by ~2e-7 relative at the reference parameters (time constants
  // ~0.7 s), at a tenth of the cost.
  double max_step_s = 0.1;

  // Expected tracking noise. These weight position against heading residuals and are the noise
  // level at which identifiability is judged when the logs fit better than that; the standard
  // errors themselves use the measured residual variance.
  double position_sigma_m = 0.01;
  double heading_sigma_rad = 1.0 * kPi / 180.0;

  // Scale of the Cauchy loss in units of the measured noise level (the median residual of the
  // previous stage, scaled to one standard deviation). A sample's residual norm e (in units of
  // the noise level) counts fully up to about this, and a glitch of 50 counts like ~7.
  double robust_loss_scale = 3.0;
  // Robust stages after the least-squares stage; each re-measures the noise level first. 0 fits
  // by plain least squares. A second stage moves the estimates by a small fraction of their
  // standard errors on the tests' logs.
  int robust_stages = 1;

  // A fitted parameter whose relative standard error (for the stick ratio, whose range is
  // [0, 1]: its standard error), at the larger of the measured and the expected noise, exceeds
  // this is reported as not identifiable, held at the starting profile's value, and the rest is
  // refitted without it. Why not larger: with free window states, noise alone lends a parameter
  // some apparent information; for μ on a run logged at steady state with 1 cm noise that came
  // to a relative error of 9.0 % at the least over 200 seeds, against ~2 % for one start from
  // rest.
  double max_relative_std_error = 0.05;

  // Ceres iterations per stage.
  int max_iterations = 200;

  // Checks the options; on failure writes a message naming the field to *error.
  bool IsValid(std::string* error) const;
};

// One fitted parameter.
struct ParameterEstimate {
  FitParameter parameter = FitParameter::kStiffness;
  double initial = 0.0;  // the starting profile's value
  // The fitted value; for a parameter that is not identifiable, the starting value (held).
  double value = 0.0;
  bool identifiable = true;
  double std_error = 0.0;           // standard error of value; NaN when not identifiable
  double relative_std_error = 0.0;  // std_error / |value|; NaN when not identifiable
  std::string reason;               // why it is not identifiable; empty otherwise
};

// A sample of the fitted replay: the model's state at a logged time.
struct FittedSample {
  double t_s = 0.0;
  BodyState<double> state;
};

// How well one run is fitted.
struct RunFit {
  std::string source;
  int samples = 0;
  int windows = 0;
  double position_rms_m = 0.0;   // over all samples, glitches included
  double heading_rms_rad = 0.0;  // over all samples, differences wrapped to (−π, π]
  // Samples the robust loss treats as glitches: residual norm above 3× the loss scale (their
  // weight is below 1/10), and the position RMS over the other samples.
  int outlier_samples = 0;
  double inlier_position_rms_m = 0.0;
  // The fitted replay at the logged times, window by window (each window from its own fitted
  // initial state, so the path may jump slightly at window starts).
  std::vector<FittedSample> fitted;
  std::vector<int> window_starts;  // index of each window's first sample
};

// One solver stage: the first pass on short windows, least squares, the robust stages, and a
// refit after each parameter found not identifiable.
struct CalibrationStage {
  // "least squares (1 s windows)", "least squares", "cauchy", "cauchy, refit without friction"
  std::string loss;
  double loss_scale = 0.0;  // Cauchy scale, in units of the expected noise; 0 for least squares
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  std::string termination;  // "convergence", "no_convergence", "failure", ...
};

enum class CalibrationStatus {
  kConverged,      // the last stage converged
  kNoConvergence,  // the last stage hit max_iterations; the values are its last iterate
  kFailed,         // the solver failed (message says why)
  kInvalidInput,   // bad runs or options (message names the file and line, or the field)
};
const char* CalibrationStatusName(CalibrationStatus s);  // "converged", ...

struct CalibrationResult {
  CalibrationStatus status = CalibrationStatus::kFailed;
  std::string message;  // what went wrong, or the last stage's solver report

  Machine machine;                           // the starting profile with the fitted values put in
  std::vector<ParameterEstimate> estimates;  // in the order of options.fit
  std::vector<RunFit> runs;                  // in the order of the input
  std::vector<CalibrationStage> stages;

  int iterations = 0;       // Ceres iterations, all stages
  std::string termination;  // the last stage's
  int residual_count = 0;   // N: three per sample (x, y, heading)
  int parameter_count = 0;  // p: the free fitted parameters plus six per window
  // √(2·cost/(N − p)) at the end, in units of the expected noise: ~1 when the options' sigmas
  // are right, ~0 for a noise-free log.
  double residual_std = 0.0;
};

// Fits the parameters in options.fit to the runs, starting from (and otherwise holding) the
// given profile, which must pass ValidateMachine. Bad input is a result with kInvalidInput:
// invalid options; no runs; a run with fewer than 4 samples; a logged tilt at or beyond the
// model's θ_max for the starting stiffness (message "<source> line N: ..."). Tilts beyond the
// profile's push-rod limit are accepted: the log is what the machine did. The result's
// `machine` is the profile to write; it may fail ValidateMachine when the fitted stiffness leaves
// the profile's tilt limit outside the model's range, which callers must check.
CalibrationResult Calibrate(const Machine& machine, const std::vector<CalibrationRun>& runs,
                            const CalibrationOptions& options = {});

}  // namespace trowel::dynamics
