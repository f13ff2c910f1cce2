// The `trowel` subcommands. Each lives in its own `<name>_command.cc` and registers itself on the
// application; `main.cc` only lists them. A subcommand's callback throws `CommandError`
// (output.h) for bad input.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "server/site_import.h"

namespace trowel::cli {

void AddSimulateCommand(CLI::App& app);
void AddCalibrateCommand(CLI::App& app);
void AddCoverageCommand(CLI::App& app);
void AddPlanCommand(CLI::App& app);
void AddCheckCommand(CLI::App& app);
void AddServeCommand(CLI::App& app);
void AddImportCommand(CLI::App& app);
void AddResumeCommand(CLI::App& app);
void AddJobCommand(CLI::App& app);

// The flags that say how a CAD or GIS source is read (`trowel import`'s), which `plan`,
// `coverage` and `check` take too, so they read such a source directly.
struct ImportFlags {
  std::vector<std::string> layer_roles;
  std::string units, origin, origin_lonlat;
  // @throws CommandError naming a malformed flag.
  ImportOptions Options() const;
};
void AddImportFlags(CLI::App* cmd, ImportFlags* flags);

}  // namespace trowel::cli
