// The `trowel` subcommands. Each lives in its own `<name>_command.cc` and registers itself on the
// application; `main.cc` only lists them. A subcommand's callback throws `CommandError`
// (output.h) for bad input.
#pragma once

#include <CLI/CLI.hpp>

namespace trowel::cli {

void AddSimulateCommand(CLI::App& app);
void AddCalibrateCommand(CLI::App& app);
void AddCoverageCommand(CLI::App& app);
void AddPlanCommand(CLI::App& app);
void AddCheckCommand(CLI::App& app);
void AddServeCommand(CLI::App& app);

}  // namespace trowel::cli
