// Calibration (dynamics/calibration.h) on synthetic logs from the real simulator: recovery of k
// and μ without noise, accuracy and honest standard errors with tracking noise and glitches,
// convergence from far away, and "not identifiable" where the runs cannot tell.
#include "dynamics/calibration.h"

#include <gtest/gtest.h>

#include <cmath>

#include "dynamics/steady_state.h"
#include "tests/dynamics/synthetic_runs.h"

namespace trowel::dynamics {
namespace {

using testing::AddNoise;
using testing::FiveRuns;
using testing::Held;
using testing::kDeg;
using testing::LogOf;
using testing::Noise;

// The profile calibration starts from (paper reference) and the "real" mortar the logs come from.
Machine Start() { return Machine{}; }
Machine Truth() {
  Machine m;
  m.mortar.stiffness_n_per_m3 = 1.6e5;
  m.mortar.friction = 0.27;
  return m;
}

const ParameterEstimate& EstimateOf(const CalibrationResult& r, FitParameter p) {
  for (const ParameterEstimate& e : r.estimates)
    if (e.parameter == p) return e;
  ADD_FAILURE() << "no estimate for " << FitParameterName(p);
  return r.estimates.front();
}

double RelativeError(double value, double truth) { return std::fabs(value / truth - 1.0); }

const Noise kTrackingNoise{0.01, 1.0 * kDeg, 0.02, 0.5};  // 1 cm, 1°, 2 % glitches of 0.5 m

TEST(CalibrationOptions, DefaultsAreValidAndBadFieldsAreNamed) {
  std::string error;
  EXPECT_TRUE(CalibrationOptions{}.IsValid(&error)) << error;
  CalibrationOptions o;
  o.window_s = 0.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "window_s must be a positive number");
  o = {};
  o.fit = {FitParameter::kFriction, FitParameter::kFriction};
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "fit: friction appears twice");
  o = {};
  o.fit.clear();
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "fit: name at least one parameter");
  o = {};
  o.heading_sigma_rad = std::nan("");
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "heading_sigma_rad must be a positive number");
}

TEST(Calibrate, NoiseFreeLogsRecoverStiffnessAndFriction) {
  const Machine truth = Truth();
  const auto runs = FiveRuns(truth);
  ASSERT_EQ(runs.size(), 5u);
  for (const auto& run : runs) ASSERT_EQ(run.samples.size(), 201u);  // 20 s at 10 Hz

  const CalibrationResult r = Calibrate(Start(), runs);
  ASSERT_EQ(r.status, CalibrationStatus::kConverged) << r.message;
  const ParameterEstimate& k = EstimateOf(r, FitParameter::kStiffness);
  const ParameterEstimate& mu = EstimateOf(r, FitParameter::kFriction);
  ASSERT_TRUE(k.identifiable) << k.reason;
  ASSERT_TRUE(mu.identifiable) << mu.reason;
  EXPECT_LT(RelativeError(k.value, truth.mortar.stiffness_n_per_m3), 1e-4) << k.value;
  EXPECT_LT(RelativeError(mu.value, truth.mortar.friction), 1e-4) << mu.value;
  EXPECT_DOUBLE_EQ(k.initial, Start().mortar.stiffness_n_per_m3);
  EXPECT_DOUBLE_EQ(mu.initial, Start().mortar.friction);

  // The fitted profile carries the fitted values and nothing else changed.
  EXPECT_DOUBLE_EQ(r.machine.mortar.stiffness_n_per_m3, k.value);
  EXPECT_DOUBLE_EQ(r.machine.mortar.friction, mu.value);
  EXPECT_DOUBLE_EQ(r.machine.mortar.stick_ratio, Start().mortar.stick_ratio);
  EXPECT_DOUBLE_EQ(r.machine.mass_kg, Start().mass_kg);
  std::string error;
  EXPECT_TRUE(ValidateMachine(r.machine, &error)) << error;

  // The replay matches the logs to far below a millimetre, and the bookkeeping adds up.
  ASSERT_EQ(r.runs.size(), 5u);
  int windows = 0;
  for (const RunFit& run : r.runs) {
    EXPECT_LT(run.position_rms_m, 1e-5) << run.source;
    EXPECT_LT(run.heading_rms_rad, 1e-5) << run.source;
    EXPECT_EQ(run.outlier_samples, 0) << run.source;
    EXPECT_EQ(run.windows, 4) << run.source;  // 20 s in 5 s windows
    EXPECT_EQ(run.fitted.size(), 201u);
    windows += run.windows;
  }
  EXPECT_EQ(r.residual_count, 3 * 5 * 201);
  EXPECT_EQ(r.parameter_count, 2 + 6 * windows);
  EXPECT_GT(r.iterations, 0);
  EXPECT_EQ(r.termination, "convergence");
}

// 20 seeds of 1 cm / 1° tracking noise with 2 % glitches of 0.5 m: both parameters within 2 %,
// and the truth within 3 standard errors every time.
TEST(Calibrate, TrackingNoiseAndGlitchesOverTwentySeeds) {
  const Machine truth = Truth();
  double worst_error = 0.0, worst_z = 0.0;
  for (unsigned long long seed = 1; seed <= 20; ++seed) {
    auto runs = FiveRuns(truth);
    AddNoise(kTrackingNoise, seed, &runs);
    const CalibrationResult r = Calibrate(Start(), runs);
    ASSERT_EQ(r.status, CalibrationStatus::kConverged) << "seed " << seed << ": " << r.message;
    for (FitParameter p : {FitParameter::kStiffness, FitParameter::kFriction}) {
      const ParameterEstimate& e = EstimateOf(r, p);
      const double t =
          p == FitParameter::kStiffness ? truth.mortar.stiffness_n_per_m3 : truth.mortar.friction;
      ASSERT_TRUE(e.identifiable) << "seed " << seed << ": " << e.reason;
      ASSERT_GT(e.std_error, 0.0);
      const double error = RelativeError(e.value, t);
      const double z = std::fabs(e.value - t) / e.std_error;
      EXPECT_LT(error, 0.02) << "seed " << seed << " " << FitParameterName(p) << " = " << e.value;
      EXPECT_LT(z, 3.0) << "seed " << seed << " " << FitParameterName(p) << " = " << e.value
                        << " ± " << e.std_error;
      worst_error = std::max(worst_error, error);
      worst_z = std::max(worst_z, z);
    }
    // The residual variance matches the noise put in (in units of the expected noise), and the
    // glitches were seen as such.
    EXPECT_GT(r.residual_std, 0.8) << "seed " << seed;
    EXPECT_LT(r.residual_std, 1.5) << "seed " << seed;
    int outliers = 0;
    for (const RunFit& run : r.runs) outliers += run.outlier_samples;
    EXPECT_GT(outliers, 0) << "seed " << seed;
  }
  RecordProperty("worst_relative_error", std::to_string(worst_error));
  RecordProperty("worst_z", std::to_string(worst_z));
}

// The glitches do not move the estimate: with the same Gaussian noise, the fit with 2 % glitches
// of 0.5 m lands within a third of a standard error of the fit without them.
TEST(Calibrate, GlitchesDoNotMoveTheEstimate) {
  const Machine truth = Truth();
  for (unsigned long long seed : {3ULL, 11ULL}) {
    auto clean = FiveRuns(truth);
    auto glitched = clean;
    AddNoise({0.01, kDeg, 0.0, 0.5}, seed, &clean);
    AddNoise(kTrackingNoise, seed, &glitched);
    const CalibrationResult a = Calibrate(Start(), clean);
    const CalibrationResult b = Calibrate(Start(), glitched);
    ASSERT_EQ(a.status, CalibrationStatus::kConverged);
    ASSERT_EQ(b.status, CalibrationStatus::kConverged);
    for (FitParameter p : {FitParameter::kStiffness, FitParameter::kFriction}) {
      const ParameterEstimate& ea = EstimateOf(a, p);
      const ParameterEstimate& eb = EstimateOf(b, p);
      EXPECT_LT(std::fabs(ea.value - eb.value), ea.std_error / 3.0)
          << "seed " << seed << " " << FitParameterName(p) << ": " << ea.value << " vs " << eb.value
          << " ± " << ea.std_error;
    }
  }
}

// Truth at k × 4 and μ × 0.5 of the starting profile. Stiffer mortar sinks less, so the model's
// θ_max falls to 1.26°: the logs use tilts up to 1°, and both profiles a 1.2° tilt limit.
TEST(Calibrate, ConvergesFromFarAway) {
  Machine start = Start();
  start.tilt_limit_rad = 1.2 * kDeg;
  Machine truth = start;
  truth.mortar.stiffness_n_per_m3 = 4.0 * start.mortar.stiffness_n_per_m3;
  truth.mortar.friction = 0.5 * start.mortar.friction;
  const Machine& m = truth;
  const std::vector<CalibrationRun> runs = {
      LogOf(m, "line", {Held(m, 1, -1, 8), Held(m, 0.5, -0.5, 6), Held(m, 0, 0, 6)}),
      LogOf(m, "arc", {Held(m, -0.5, -1, 10), Held(m, 0.8, -0.8, 10)}),
      LogOf(m, "rotate", {Held(m, 0.8, 0.8, 6), Held(m, 1, -1, 8), Held(m, -0.8, -0.8, 6)}),
  };
  for (unsigned long long seed : {0ULL, 1ULL, 2ULL}) {
    auto logged = runs;
    if (seed > 0) AddNoise(kTrackingNoise, seed, &logged);
    const CalibrationResult r = Calibrate(start, logged);
    ASSERT_EQ(r.status, CalibrationStatus::kConverged) << "seed " << seed << ": " << r.message;
    const ParameterEstimate& k = EstimateOf(r, FitParameter::kStiffness);
    const ParameterEstimate& mu = EstimateOf(r, FitParameter::kFriction);
    ASSERT_TRUE(k.identifiable && mu.identifiable) << k.reason << mu.reason;
    const double tolerance = seed == 0 ? 1e-4 : 0.02;
    EXPECT_LT(RelativeError(k.value, truth.mortar.stiffness_n_per_m3), tolerance)
        << "seed " << seed;
    EXPECT_LT(RelativeError(mu.value, truth.mortar.friction), tolerance) << "seed " << seed;
    if (seed > 0) {
      EXPECT_LT(std::fabs(k.value - truth.mortar.stiffness_n_per_m3), 3.0 * k.std_error);
      EXPECT_LT(std::fabs(mu.value - truth.mortar.friction), 3.0 * mu.std_error);
    }
  }
}

// A run logged after the machine had settled shows no rise time, so nothing fixes μ: it is
// reported as not identifiable (by name, with the reason) and held at the profile's value, while
// the steady speed still fixes k.
TEST(Calibrate, RunAtSteadyStateLeavesFrictionNotIdentifiable) {
  const Machine truth = Truth();
  const HeldCommand line = Held(truth, 3, -3, 20);
  State settled;
  settled.u_mps = SteadyStateOf(truth, line.command).u_mps;  // a straight line has no slip
  for (unsigned long long seed : {0ULL, 1ULL, 2ULL, 3ULL}) {
    std::vector<CalibrationRun> runs = {LogOf(truth, "settled", {line}, settled)};
    if (seed > 0) AddNoise(kTrackingNoise, seed, &runs);
    const CalibrationResult r = Calibrate(Start(), runs);
    ASSERT_EQ(r.status, CalibrationStatus::kConverged) << "seed " << seed << ": " << r.message;
    const ParameterEstimate& mu = EstimateOf(r, FitParameter::kFriction);
    EXPECT_FALSE(mu.identifiable) << "seed " << seed << ": mu = " << mu.value << " ± "
                                  << mu.std_error;
    EXPECT_NE(mu.reason.find("not identifiable: the runs determine friction only to"),
              std::string::npos)
        << mu.reason;
    EXPECT_NE(mu.reason.find("mu is fixed by the rise time"), std::string::npos) << mu.reason;
    EXPECT_TRUE(std::isnan(mu.std_error));
    EXPECT_DOUBLE_EQ(mu.value, Start().mortar.friction);
    EXPECT_DOUBLE_EQ(r.machine.mortar.friction, Start().mortar.friction);

    const ParameterEstimate& k = EstimateOf(r, FitParameter::kStiffness);
    ASSERT_TRUE(k.identifiable) << k.reason;
    EXPECT_LT(RelativeError(k.value, truth.mortar.stiffness_n_per_m3), seed == 0 ? 1e-4 : 0.02);
  }
}

TEST(Calibrate, StickRatioWhenTheRunsCanTellIt) {
  Machine truth = Truth();
  truth.mortar.stick_ratio = 0.8;
  CalibrationOptions options;
  options.fit = {FitParameter::kStiffness, FitParameter::kFriction, FitParameter::kStickRatio};
  const CalibrationResult r = Calibrate(Start(), FiveRuns(truth), options);
  ASSERT_EQ(r.status, CalibrationStatus::kConverged) << r.message;
  ASSERT_EQ(r.estimates.size(), 3u);
  EXPECT_LT(RelativeError(EstimateOf(r, FitParameter::kStiffness).value, 1.6e5), 1e-4);
  EXPECT_LT(RelativeError(EstimateOf(r, FitParameter::kFriction).value, 0.27), 1e-4);
  EXPECT_LT(RelativeError(EstimateOf(r, FitParameter::kStickRatio).value, 0.8), 1e-4);
  EXPECT_DOUBLE_EQ(r.machine.mortar.stick_ratio, EstimateOf(r, FitParameter::kStickRatio).value);
}

// One tilt magnitude cannot tell the stick ratio's speed offset from k's slope: one of the three
// is held (the last named), and the reason names the others.
TEST(Calibrate, StickRatioAtOneTiltMagnitudeIsNotIdentifiable) {
  Machine truth = Truth();
  truth.mortar.stick_ratio = 0.8;
  CalibrationOptions options;
  options.fit = {FitParameter::kStiffness, FitParameter::kFriction, FitParameter::kStickRatio};
  const auto& m = truth;
  const CalibrationResult r =
      Calibrate(Start(), {LogOf(m, "one tilt", {Held(m, 3, -3, 10), Held(m, 3, 3, 10)})}, options);
  ASSERT_EQ(r.status, CalibrationStatus::kConverged) << r.message;
  const ParameterEstimate& c = EstimateOf(r, FitParameter::kStickRatio);
  EXPECT_FALSE(c.identifiable);
  EXPECT_NE(c.reason.find("cannot tell stick_ratio apart from stiffness_n_per_m3 and friction"),
            std::string::npos)
      << c.reason;
  EXPECT_DOUBLE_EQ(c.value, Start().mortar.stick_ratio);
  EXPECT_TRUE(EstimateOf(r, FitParameter::kStiffness).identifiable);
  EXPECT_TRUE(EstimateOf(r, FitParameter::kFriction).identifiable);
}

// With no tilt the discs drive nothing: the run depends on μ (through the damping of the initial
// motion) but not on k or the stick ratio at all.
TEST(Calibrate, CoastingRunDependsOnFrictionOnly) {
  const Machine truth = Truth();
  State moving;
  moving.u_mps = 0.5;
  moving.omega_radps = 0.3;
  CalibrationOptions options;
  options.fit = {FitParameter::kStiffness, FitParameter::kFriction, FitParameter::kStickRatio};
  const CalibrationResult r =
      Calibrate(Start(), {LogOf(truth, "coasting", {Held(truth, 0, 0, 10)}, moving)}, options);
  ASSERT_EQ(r.status, CalibrationStatus::kConverged) << r.message;
  for (FitParameter p : {FitParameter::kStiffness, FitParameter::kStickRatio}) {
    const ParameterEstimate& e = EstimateOf(r, p);
    EXPECT_FALSE(e.identifiable) << FitParameterName(p);
    EXPECT_NE(
        e.reason.find(std::string("the runs do not depend on ") + FitParameterName(p) + " at all"),
        std::string::npos)
        << e.reason;
  }
  const ParameterEstimate& mu = EstimateOf(r, FitParameter::kFriction);
  ASSERT_TRUE(mu.identifiable) << mu.reason;
  EXPECT_LT(RelativeError(mu.value, truth.mortar.friction), 1e-4);
}

// Trackers report headings wrapped to (−π, π]; the fit compares headings modulo 2π.
TEST(Calibrate, WrappedHeadingsFitLikeUnwrappedOnes) {
  const Machine truth = Truth();
  const auto& m = truth;
  std::vector<CalibrationRun> runs = {
      LogOf(m, "spin", {Held(m, 3, 3, 10), Held(m, 2, -2, 5)}),
      LogOf(m, "arc", {Held(m, -1.5, -3, 15)}),
  };
  const CalibrationResult unwrapped = Calibrate(Start(), runs);
  bool wrapped_any = false;
  for (auto& run : runs) {
    for (auto& s : run.samples) {
      const double wrapped = std::remainder(s.heading_rad, 2.0 * kPi);
      wrapped_any = wrapped_any || wrapped != s.heading_rad;
      s.heading_rad = wrapped;
    }
  }
  ASSERT_TRUE(wrapped_any);  // the spin turns more than half a revolution
  const CalibrationResult wrapped = Calibrate(Start(), runs);
  ASSERT_EQ(unwrapped.status, CalibrationStatus::kConverged);
  ASSERT_EQ(wrapped.status, CalibrationStatus::kConverged);
  for (FitParameter p : {FitParameter::kStiffness, FitParameter::kFriction}) {
    EXPECT_NEAR(EstimateOf(wrapped, p).value / EstimateOf(unwrapped, p).value, 1.0, 1e-9);
  }
  EXPECT_LT(RelativeError(EstimateOf(wrapped, FitParameter::kStiffness).value, 1.6e5), 1e-4);
}

// Irregular sampling with a gap: the replay steps through whatever the intervals are. The row at
// the change of command stays (from it on the new command is in force).
TEST(Calibrate, IrregularSamplingAndGaps) {
  const Machine truth = Truth();
  const auto& m = truth;
  CalibrationRun run = LogOf(m, "gappy", {Held(m, 3, -3, 8), Held(m, 1.5, -1.5, 6)});
  std::vector<LogSample> kept;
  for (size_t i = 0; i < run.samples.size(); ++i) {
    const double t = run.samples[i].t_s;
    const bool at_change = std::fabs(t - 8.0) < 1e-9;
    if (!at_change && (i % 3 == 1 || (t > 9.0 && t < 11.0))) continue;  // a third, and 2 s
    kept.push_back(run.samples[i]);
  }
  run.samples = kept;
  const CalibrationResult r = Calibrate(Start(), {run});
  ASSERT_EQ(r.status, CalibrationStatus::kConverged) << r.message;
  EXPECT_LT(RelativeError(EstimateOf(r, FitParameter::kStiffness).value, 1.6e5), 1e-4);
  EXPECT_LT(RelativeError(EstimateOf(r, FitParameter::kFriction).value, 0.27), 1e-4);
}

TEST(Calibrate, BadInputIsAResultNamingFileAndLine) {
  const Machine truth = Truth();
  CalibrationResult r = Calibrate(Start(), {});
  EXPECT_EQ(r.status, CalibrationStatus::kInvalidInput);
  EXPECT_EQ(r.message, "no runs to calibrate from");

  CalibrationRun short_run = LogOf(truth, "short.csv", {Held(truth, 3, -3, 0.2)});
  ASSERT_EQ(short_run.samples.size(), 3u);
  r = Calibrate(Start(), {short_run});
  EXPECT_EQ(r.status, CalibrationStatus::kInvalidInput);
  EXPECT_EQ(r.message, "short.csv: needs at least 4 samples, has 3");

  // A tilt the starting profile's mortar cannot carry: stiffer than this, θ_max < 3°.
  Machine stiff = Start();
  stiff.mortar.stiffness_n_per_m3 = 3e5;
  stiff.tilt_limit_rad = 1.0 * kDeg;
  r = Calibrate(stiff, {LogOf(truth, "steep.csv", {Held(truth, 3, -3, 2)})});
  EXPECT_EQ(r.status, CalibrationStatus::kInvalidInput);
  EXPECT_EQ(r.message.rfind("steep.csv line 2: theta1_rad = 0.0523599 is at or beyond the model's "
                            "theta_max = ",
                            0),
            0u)
      << r.message;

  CalibrationOptions bad;
  bad.max_step_s = -1.0;
  r = Calibrate(Start(), FiveRuns(truth), bad);
  EXPECT_EQ(r.status, CalibrationStatus::kInvalidInput);
  EXPECT_EQ(r.message, "calibration options: max_step_s must be a positive number");
}

}  // namespace
}  // namespace trowel::dynamics
