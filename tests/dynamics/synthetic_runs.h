// Synthetic calibration logs for tests and benchmarks: runs of the real simulator, sampled like
// a tracking system and optionally given its errors (the noise model of `trowel simulate`:
// Gaussian position and heading noise, and a fraction of position glitches of fixed size in a
// random direction).
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dynamics/calibration_log.h"
#include "dynamics/machine.h"
#include "dynamics/simulator.h"

namespace trowel::testing {

inline constexpr double kDeg = dynamics::kPi / 180.0;

struct Noise {
  double position_m = 0.0;
  double heading_rad = 0.0;
  double outlier_fraction = 0.0;
  double outlier_m = 0.5;
};

// A held tilt pair in degrees, with the disc speeds as a multiple of the profile's.
inline dynamics::HeldCommand Held(const dynamics::Machine& m, double theta1_deg, double theta2_deg,
                                  double duration_s, double disc_speed_factor = 1.0) {
  return {{theta1_deg * kDeg, theta2_deg * kDeg, m.disc_speed_radps[0] * disc_speed_factor,
           m.disc_speed_radps[1] * disc_speed_factor},
          duration_s};
}

// Simulates a schedule from `start` (RK4 at 0.01 s) and logs it every sample_period_s.
inline dynamics::CalibrationRun LogOf(const dynamics::Machine& truth, const std::string& name,
                                      const std::vector<dynamics::HeldCommand>& schedule,
                                      const dynamics::State& start = {},
                                      double sample_period_s = 0.1) {
  dynamics::SimulationOptions options;
  options.sample_period_s = sample_period_s;
  const auto samples = dynamics::Simulate(truth, start, schedule, options);
  dynamics::CalibrationRun run;
  run.source = name;
  int line = 2;
  for (const auto& s : samples) {
    run.samples.push_back(
        {line++, s.t_s, s.state.x_m, s.state.y_m, s.state.heading_rad, s.command});
  }
  return run;
}

// Five 20 s runs at 10 Hz with varied commands: lines, arcs, rotations, stops, changes of tilt
// and of disc speed; three start from rest at the origin, one from rest elsewhere, one moving.
inline std::vector<dynamics::CalibrationRun> FiveRuns(const dynamics::Machine& truth) {
  const auto& m = truth;
  dynamics::State elsewhere;
  elsewhere.x_m = 3.0;
  elsewhere.y_m = -2.0;
  elsewhere.heading_rad = 90.0 * kDeg;
  dynamics::State moving;
  moving.x_m = -1.0;
  moving.heading_rad = -30.0 * kDeg;
  moving.u_mps = 0.3;
  moving.omega_radps = 0.2;
  return {
      LogOf(m, "line-then-slower-then-stop",
            {Held(m, 3, -3, 8), Held(m, 1.5, -1.5, 6), Held(m, 0, 0, 6)}),
      LogOf(m, "arc-then-line", {Held(m, -1.5, -3, 10), Held(m, 2, -2, 10)}),
      LogOf(m, "rotate-line-rotate", {Held(m, 2, 2, 6), Held(m, 3, -3, 8), Held(m, -2, -2, 6)},
            elsewhere),
      LogOf(m, "disc-speed-changes", {Held(m, 3, -3, 10, 0.5), Held(m, -1.5, -3, 10, 1.2)}),
      LogOf(m, "zigzag-reverse",
            {Held(m, 2, -3, 5), Held(m, 3, -2, 5), Held(m, -2, 2, 5), Held(m, 0, 0, 5)}, moving),
  };
}

// Adds tracking errors to the logged pose, deterministically for a seed. Glitches come from a
// generator of their own, so the same seed gives the same Gaussian noise with or without them.
inline void AddNoise(const Noise& noise, unsigned long long seed,
                     std::vector<dynamics::CalibrationRun>* runs) {
  std::mt19937_64 gaussian(seed);
  std::mt19937_64 glitches(seed ^ 0x9e3779b97f4a7c15ULL);
  std::normal_distribution<double> unit_normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (auto& run : *runs) {
    for (auto& s : run.samples) {
      s.x_m += noise.position_m * unit_normal(gaussian);
      s.y_m += noise.position_m * unit_normal(gaussian);
      s.heading_rad += noise.heading_rad * unit_normal(gaussian);
      const double draw = unit(glitches);
      const double direction = 2.0 * dynamics::kPi * unit(glitches);
      if (draw < noise.outlier_fraction) {
        s.x_m += noise.outlier_m * std::cos(direction);
        s.y_m += noise.outlier_m * std::sin(direction);
      }
    }
  }
}

}  // namespace trowel::testing
