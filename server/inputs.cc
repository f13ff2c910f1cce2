#include "server/inputs.h"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <regex>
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

coverage::Site LoadSite(const std::string& path) { return LoadSiteSource(path, {}).site; }

LoadedSite LoadSiteSource(const std::string& path, const ImportOptions& options) {
  // A site file is JSON (whatever its name); anything else, a folder of Shapefiles included, is
  // for GDAL. An empty file is a site file cut short, and says so.
  struct stat st {};
  const bool folder = ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
  // GDAL's virtual file systems (/vsizip/, /vsicurl/...) are GDAL's to open.
  const bool virtual_path = path.rfind("/vsi", 0) == 0;
  if (!folder && !virtual_path) {
    // One reader of files for every input (ReadTextFile: a missing file named as such).
    const std::string text = ReadTextFile(path);
    const size_t first = text.find_first_not_of(" \t\r\n");
    const bool json = first == std::string::npos || text[first] == '{' || text[first] == '[' ||
                      !NeedsImport(path);
    if (json && !GeoJsonNeedsImport(text)) {
      if (!options.layer_roles.empty() || !options.units.empty() || options.origin ||
          options.origin_lonlat)
        throw CommandError(path +
                           ": is a site file in metres already; --layer-role, --units, --origin "
                           "and --origin-lonlat apply to CAD and GIS sources");
      return LoadedSite{ParseSite(text, path), FrameOf(text, path)};
    }
  }
  ImportedSite imported = ImportSite(path, options);
  return LoadedSite{ParseImportedSite(imported, path), imported.frame};
}

coverage::Site ParseImportedSite(const ImportedSite& imported, const std::string& source) {
  try {
    return ParseSite(imported.geojson, source);
  } catch (const CommandError& e) {
    // "ring 2 (hole 2) crosses ...", "holes 1 and 2 overlap": each hole named by its entity.
    std::string message = e.what();
    static const std::regex kHoles(R"(holes? (\d+)(?: and (\d+))?)");
    std::smatch m;
    if (std::regex_search(message, m, kHoles))
      for (size_t g = 1; g < m.size(); ++g) {
        if (!m[g].matched) continue;
        const size_t k = std::stoul(m[g].str());
        if (k >= 1 && k <= imported.hole_sources.size())
          message += "; hole " + m[g].str() + " is " + imported.hole_sources[k - 1];
      }
    throw CommandError(message);
  }
}

coverage::Site ParseSite(const std::string& geojson, const std::string& source) {
  std::string error;
  auto site = coverage::ReadSite(geojson, &error);
  if (!site) throw CommandError(source + ": " + error);
  return *site;
}

namespace {

// An option as each caller names it; `key` is its name in the library's messages, which begin
// with it ("window_s must be a positive number").
struct OptionName {
  const char* key;
  const char* flag;   // the CLI's; nullptr: the CLI does not set it
  const char* field;  // the request's
};

// A library check's message with the options' names replaced by the caller's, wherever they
// stand as words ("sample_period_s must be a whole multiple of step_s").
std::string Named(const std::string& message, const std::vector<OptionName>& names, Naming naming) {
  auto in_word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  std::string out;
  for (size_t i = 0; i < message.size();) {
    bool replaced = false;
    if (i == 0 || !in_word(message[i - 1]))
      for (const OptionName& n : names) {
        const std::string key = n.key;
        const size_t end = i + key.size();
        if (message.compare(i, key.size(), key) != 0 ||
            (end < message.size() && in_word(message[end])))
          continue;
        const char* name = naming == Naming::kFlag ? n.flag : n.field;
        out += name ? name : n.key;
        i = end;
        replaced = true;
        break;
      }
    if (!replaced) out += message[i++];
  }
  return out;
}

}  // namespace

std::string PlanOptionName(planner::PlanOptions::Option option, Naming naming) {
  using Option = planner::PlanOptions::Option;
  const bool flag = naming == Naming::kFlag;
  switch (option) {
    case Option::kPasses:
      return flag ? "--passes" : "options.passes";
    case Option::kOverlap:
      return flag ? "--overlap" : "options.overlap";
    case Option::kSweepAngle:
      return flag ? "--angle-deg" : "options.sweep_angle_rad";
    case Option::kLaneSpeed:
      return flag ? "--lane-speed-mps" : "options.lane_speed_mps";
    case Option::kMinCoverage:
      return flag ? "--min-coverage" : "options.min_coverage";
    case Option::kClearance:
      return flag ? "--clearance-m" : "options.clearance_m";
    // `trowel plan` has no flags for these: its defaults are valid.
    case Option::kStep:
      return flag ? "step_s" : "options.step_s";
    case Option::kSamplePeriod:
      return flag ? "sample_period_s" : "options.sample_period_s";
  }
  return "options";
}

void CheckPlanOptions(const planner::PlanOptions& options, Naming naming) {
  planner::PlanOptions::Fault fault;
  if (!options.IsValid(nullptr, &fault))
    throw CommandError(PlanOptionName(fault.option, naming) + " " + fault.what);
}

void CheckAngleDeg(const std::optional<double>& degrees, const char* flag) {
  if (!degrees || std::fabs(*degrees) <= 360.0) return;
  char message[160];
  std::snprintf(message, sizeof message,
                " must be within a full turn, [-360, 360] degrees, got %.6g", *degrees);
  throw CommandError(flag + std::string(message));
}

void CheckLaneSpeed(const planner::PlanOptions& options, const dynamics::Machine& machine,
                    Naming naming) {
  const double v_max = dynamics::MaxSpeed(machine);
  if (options.lane_speed_mps && *options.lane_speed_mps > v_max * (1 + 1e-12)) {
    char message[160];
    std::snprintf(message, sizeof message,
                  " must be at most the machine's v_max of %.4g m/s, got %.6g", v_max,
                  *options.lane_speed_mps);
    throw CommandError(PlanOptionName(planner::PlanOptions::Option::kLaneSpeed, naming) + message);
  }
}

void CheckHeldCommand(const dynamics::Machine& machine, const dynamics::HeldCommand& held,
                      const std::string& where) {
  if (!(held.duration_s > 0.0)) throw CommandError(where + "duration_s must be positive");
  std::string error;
  if (!dynamics::ValidateCommand(machine, held.command, &error)) throw CommandError(where + error);
}

void CheckSimulationOptions(const dynamics::SimulationOptions& options, Naming naming) {
  std::string error;
  if (!options.IsValid(&error))
    throw CommandError(Named(error,
                             {{"step_s", "--step-s", "step_s"},
                              {"sample_period_s", "--sample-period-s", "sample_period_s"}},
                             naming));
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

std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> names;
  std::stringstream in(list);
  std::string name;
  while (std::getline(in, name, ',')) names.push_back(name);
  return names;
}

std::vector<dynamics::FitParameter> ParseFitList(const std::vector<std::string>& names,
                                                 Naming naming) {
  using dynamics::FitParameter;
  const std::string list = naming == Naming::kFlag ? "--fit" : "options.fit";
  std::vector<FitParameter> fit;
  for (const std::string& name : names) {
    FitParameter p;
    if (name == "k" || name == "stiffness_n_per_m3") {
      p = FitParameter::kStiffness;
    } else if (name == "mu" || name == "friction") {
      p = FitParameter::kFriction;
    } else if (name == "stick_ratio") {
      p = FitParameter::kStickRatio;
    } else {
      throw CommandError(list + ": unknown parameter '" + name +
                         "' (choose from k, mu, stick_ratio)");
    }
    for (FitParameter q : fit)
      if (q == p) throw CommandError(list + ": " + name + " is named twice");
    fit.push_back(p);
  }
  if (fit.empty()) throw CommandError(list + ": name at least one of k, mu, stick_ratio");
  return fit;
}

dynamics::CalibrationRun ParseLog(const std::string& csv, const std::string& source) {
  std::string error;
  auto run = dynamics::ParseCalibrationLog(csv, source, &error);
  if (!run) throw CommandError(error);
  return std::move(*run);
}

void CheckCalibrationOptions(const dynamics::CalibrationOptions& options, Naming naming) {
  std::string error;
  if (!options.IsValid(&error))
    throw CommandError(
        Named(error,
              {{"fit", "--fit", "options.fit"},
               {"window_s", "--window-s", "options.window_s"},
               {"position_sigma_m", "--position-sigma-m", "options.position_sigma_m"},
               {"heading_sigma_rad", "--heading-sigma-deg", "options.heading_sigma_rad"},
               {"max_iterations", "--max-iterations", "options.max_iterations"}},
              naming));
}

void CheckCoverageOptions(const coverage::CoverageOptions& options) {
  std::string error;
  if (!options.IsValid(&error))
    throw CommandError(Named(error,
                             {{"passes", "--passes", nullptr},
                              {"overlap", "--overlap", nullptr},
                              {"sweep angle", "--angle-deg", nullptr}},
                             Naming::kFlag));
}

dynamics::Machine FittedProfile(const dynamics::Machine& start,
                                const dynamics::CalibrationResult& result, Naming naming) {
  switch (result.status) {
    case dynamics::CalibrationStatus::kConverged:
      break;
    case dynamics::CalibrationStatus::kInvalidInput:
      throw CommandError(result.message);
    case dynamics::CalibrationStatus::kFailed:
      throw CommandError("calibration failed: " + result.message + " (nothing written)");
    case dynamics::CalibrationStatus::kNoConvergence:
      throw CommandError(
          "calibration did not converge: " + result.message + " (nothing written; raise " +
          (naming == Naming::kFlag ? "--max-iterations" : "options.max_iterations") + ")");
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
