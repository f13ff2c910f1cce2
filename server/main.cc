// `trowel`: plans how an autonomous double-disc power trowel finishes a concrete pour.
#include <cstdio>
#include <exception>

#include "server/commands.h"
#include "server/output.h"

int main(int argc, char** argv) {
  CLI::App app{"trowel: coverage plans for an autonomous double-disc power trowel"};
  app.require_subcommand(1);
  trowel::cli::AddSimulateCommand(app);
  trowel::cli::AddCoverageCommand(app);
  trowel::cli::AddPlanCommand(app);
  trowel::cli::AddCheckCommand(app);
  trowel::cli::AddImportCommand(app);
  trowel::cli::AddResumeCommand(app);
  trowel::cli::AddJobCommand(app);
  trowel::cli::AddCalibrateCommand(app);
  trowel::cli::AddServeCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const trowel::cli::CheckFailed& e) {
    return e.status();
  } catch (const trowel::cli::CommandError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
