// Reading and checking what the CLI and the service are given, in one place for both.
//
// Failures are CommandError (output.h) with one line naming the file or request field and the
// item. The CLI passes a file's path as `source`; the service passes the name of the request
// field that carried the file's text ("site", "machine", a log's source), so a request gets the
// message the CLI prints for the same input with the path replaced by the field's name.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "coverage/plan.h"
#include "coverage/site.h"
#include "dynamics/calibration.h"
#include "dynamics/calibration_log.h"
#include "dynamics/machine.h"
#include "dynamics/simulator.h"
#include "planner/plan.h"
#include "server/site_import.h"

namespace trowel::cli {

// The profile at `path`, or the paper-reference profile when `path` is empty.
dynamics::Machine LoadMachine(const std::string& path);

// A validated site.
coverage::Site LoadSite(const std::string& path);

// A validated site from a site file or any source ImportSite reads (server/site_import.h), with
// the frame that takes its coordinates back to the source's (none for a site file drawn in
// metres). The import options apply to imported sources only; given for a site file they are
// refused.
// A validated site from an import; a fault of a hole of the pour also names the entity the hole
// came from (a blockout's layer and handle).
coverage::Site ParseImportedSite(const ImportedSite& imported, const std::string& source);

struct LoadedSite {
  coverage::Site site;
  std::optional<SiteFrame> frame;
};
LoadedSite LoadSiteSource(const std::string& path, const ImportOptions& options);

// A validated site from GeoJSON text; messages are "<source>: <what ReadSite says>".
coverage::Site ParseSite(const std::string& geojson, const std::string& source);

// Whom a message about an option is for. Each option set has one check (its IsValid); the CLI
// names the option by the flag it was given with (`--overlap`), the service by the request field
// (`options.overlap`). A message is "<name> <what>": "--overlap must be in [0, 1), got 1.2".
enum class Naming { kFlag, kField };

// The name of a plan option: a flag of `trowel plan`, a field of PlanCoverageRequest.
std::string PlanOptionName(planner::PlanOptions::Option option, Naming naming);

// An angle flag in degrees (`--angle-deg`) within a full turn either way: beyond it, a slip of
// the unit or the keyboard, refused and named.
// @throws CommandError naming the flag.
void CheckAngleDeg(const std::optional<double>& degrees, const char* flag);

// PlanOptions::IsValid, the fault named for the caller.
void CheckPlanOptions(const planner::PlanOptions& options, Naming naming);
// A lane speed no faster than the machine's v_max.
void CheckLaneSpeed(const planner::PlanOptions& options, const dynamics::Machine& machine,
                    Naming naming);

// One held command of a schedule: positive duration, a command the machine can hold.
// `where` names it, e.g. "s.csv line 4: " or "commands[3]: ".
void CheckHeldCommand(const dynamics::Machine& machine, const dynamics::HeldCommand& held,
                      const std::string& where);

// The simulator's step and sample period (SimulationOptions::IsValid), named for the caller.
void CheckSimulationOptions(const dynamics::SimulationOptions& options, Naming naming);

// The largest simulation `trowel simulate` runs, and the service's default limits: 5 M RK4 steps
// is 14 hours of machine time at the default 0.01 s step, 1 M samples a ~100 MB log. Beyond
// them a run takes minutes and gigabytes, which is a slip in the flags, not a job.
inline constexpr double kMaxSimulationSteps = 5e6;
inline constexpr double kMaxSimulationSamples = 1e6;

// How many RK4 steps and recorded samples a schedule takes at these options.
struct SimulationSize {
  double steps = 0.0;
  double samples = 1.0;  // the start
};
SimulationSize SizeOf(const std::vector<dynamics::HeldCommand>& schedule,
                      const dynamics::SimulationOptions& options);

// Parameter names (k, mu, stick_ratio, or the profile keys) → parameters; messages name the list
// `--fit` or `options.fit`. `SplitList` cuts the flag's "k,mu,stick_ratio" at the commas.
std::vector<dynamics::FitParameter> ParseFitList(const std::vector<std::string>& names,
                                                 Naming naming);
std::vector<std::string> SplitList(const std::string& list);

// One calibration log; messages name the source and line (dynamics/calibration_log.h).
dynamics::CalibrationRun ParseLog(const std::string& csv, const std::string& source);

// CalibrationOptions::IsValid, named for the caller.
void CheckCalibrationOptions(const dynamics::CalibrationOptions& options, Naming naming);

// CoverageOptions::IsValid, named by `trowel coverage`'s flags.
void CheckCoverageOptions(const coverage::CoverageOptions& options);

// The profile a calibration result gives (named "<start> (calibrated)"), or CommandError with
// the CLI's message: invalid input, a failed or unconverged fit, a fitted profile that would not
// load again.
dynamics::Machine FittedProfile(const dynamics::Machine& start,
                                const dynamics::CalibrationResult& result, Naming naming);

}  // namespace trowel::cli
