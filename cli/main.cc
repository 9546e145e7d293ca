// artiqn: one binary for the ART-IQN flight lab. Each subcommand registers itself below through
// its Add*Command (cli/commands.h says what each one does).
#include <malloc.h>

#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "cli/scenario_library.h"
#include "engine/version.h"

int main(int argc, char** argv) {
  // Eigen allocates GEMM packing buffers per product; without these glibc trims and re-faults
  // them every time and a 512x512 product loses most of its speed.
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_MMAP_THRESHOLD, 64 << 20);

  CLI::App app{"artiqn: risk-aware drone navigation with ART-IQN (train, evaluate, fly)"};
  app.set_version_flag("--version",
                       std::string(engine::Version()) + " (" + engine::BuildRevision() + ")");
  app.require_subcommand(1);
  int exit_code = 0;
  cli::AddTrainCommand(&app, &exit_code);
  cli::AddEvalCommand(&app, &exit_code);
  cli::AddDecideCommand(&app, &exit_code);
  cli::AddBenchCommand(&app, &exit_code);
  cli::AddRemoteJobCommand(&app, &exit_code);
  cli::AddRunJobCommand(&app, &exit_code);
  cli::AddServeCommand(&app, &exit_code);
  cli::AddSweepCommand(&app, &exit_code);
  cli::AddFlyCommand(&app, &exit_code);
  cli::AddFakeCrazyflieCommand(&app, &exit_code);
  cli::AddFigureCommand(&app, &exit_code);
  cli::AddTuneEwafCommand(&app, &exit_code);
  cli::AddTable2ReportCommand(&app, &exit_code);
  cli::AddModelInfoCommand(&app, &exit_code);
  cli::AddScenariosCommand(&app, &exit_code);
  cli::AddOpenApiCommand(&app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : cli::kExitBadInput;
  }
  return exit_code;
}
