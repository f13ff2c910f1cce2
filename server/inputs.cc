#include "server/inputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "dynamics/steady_state.h"
#include "server/output.h"

namespace trowel::cli {

dynamics::Machine LoadMachine(const std::string& path) {
  if (path.empty()) return dynamics::Machine{};
  std::string error;
  auto machine = dynamics::ReadMachineFile(path, &error);
  if (!machine) throw CommandError(error);
  return *machine;
}

coverage::Site LoadSite(const std::string& path) {
  std::string error;
  auto site = coverage::ReadSiteFile(path, &error);
  if (!site) throw CommandError(error);
  return *site;
}

coverage::Site ParseSite(const std::string& geojson, const std::string& source) {
  std::string error;
  auto site = coverage::ReadSite(geojson, &error);
  if (!site) throw CommandError(source + ": " + error);
  return *site;
}

dynamics::Machine ParseMachine(const std::string& json, const std::string& source) {
  std::string error;
  auto machine = dynamics::ParseMachineJson(json, &error);
  if (!machine) throw CommandError(source + ": " + error);
  return *machine;
}

void CheckPlanOptions(const planner::PlanOptions& options, const dynamics::Machine& machine) {
  std::string error;
  if (!options.IsValid(&error)) throw CommandError(error);
  const double v_max = dynamics::MaxSpeed(machine);
  if (options.lane_speed_mps && *options.lane_speed_mps > v_max * (1 + 1e-12)) {
    char message[160];
    std::snprintf(message, sizeof message,
                  "--lane-speed-mps %.4g exceeds the machine's v_max of %.4g m/s",
                  *options.lane_speed_mps, v_max);
    throw CommandError(message);
  }
}

void CheckHeldCommand(const dynamics::Machine& machine, const dynamics::HeldCommand& held,
                      const std::string& where) {
  if (!(held.duration_s > 0.0)) throw CommandError(where + "duration_s must be positive");
  std::string error;
  if (!dynamics::ValidateCommand(machine, held.command, &error)) throw CommandError(where + error);
}

void CheckSimulationOptions(const dynamics::SimulationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw CommandError("--step-s/--sample-period-s: " + error);
}

SimulationSize SizeOf(const std::vector<dynamics::HeldCommand>& schedule,
                      const dynamics::SimulationOptions& options) {
  SimulationSize size;
  const double sample_every_s = std::max(options.step_s, options.sample_period_s);
  for (const dynamics::HeldCommand& held : schedule) {
    size.steps += std::ceil(held.duration_s / options.step_s);
    size.samples += std::ceil(held.duration_s / sample_every_s) + 1.0;
  }
  return size;
}

std::vector<dynamics::FitParameter> ParseFitList(const std::string& list) {
  using dynamics::FitParameter;
  std::vector<FitParameter> fit;
  std::stringstream in(list);
  std::string name;
  while (std::getline(in, name, ',')) {
    FitParameter p;
    if (name == "k" || name == "stiffness_n_per_m3") {
      p = FitParameter::kStiffness;
    } else if (name == "mu" || name == "friction") {
      p = FitParameter::kFriction;
    } else if (name == "stick_ratio") {
      p = FitParameter::kStickRatio;
    } else {
      throw CommandError("--fit: unknown parameter '" + name +
                         "' (choose from k, mu, stick_ratio)");
    }
    for (FitParameter q : fit)
      if (q == p) throw CommandError("--fit: " + name + " is named twice");
    fit.push_back(p);
  }
  if (fit.empty()) throw CommandError("--fit: name at least one of k, mu, stick_ratio");
  return fit;
}

dynamics::CalibrationRun ParseLog(const std::string& csv, const std::string& source) {
  std::string error;
  auto run = dynamics::ParseCalibrationLog(csv, source, &error);
  if (!run) throw CommandError(error);
  return std::move(*run);
}

void CheckCalibrationOptions(const dynamics::CalibrationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw CommandError(error);
}

dynamics::Machine FittedProfile(const dynamics::Machine& start,
                                const dynamics::CalibrationResult& result) {
  switch (result.status) {
    case dynamics::CalibrationStatus::kConverged:
      break;
    case dynamics::CalibrationStatus::kInvalidInput:
      throw CommandError(result.message);
    case dynamics::CalibrationStatus::kFailed:
      throw CommandError("calibration failed: " + result.message + " (nothing written)");
    case dynamics::CalibrationStatus::kNoConvergence:
      throw CommandError("calibration did not converge: " + result.message +
                         " (nothing written; raise --max-iterations)");
  }
  dynamics::Machine fitted = result.machine;
  fitted.name = start.name + " (calibrated)";
  std::string error;
  if (!dynamics::ValidateMachine(fitted, &error))
    throw CommandError("the fitted profile would not load: " + error +
                       " (nothing written; lower tilt_limit_rad in the starting profile)");
  return fitted;
}

}  // namespace trowel::cli
