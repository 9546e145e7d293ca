// The artiqn subcommands. Each Add*Command registers its flags on `app` and, when chosen, runs
// and stores its process exit code in *exit_code (0 ok, 1 failure, 2 bad input, 3 cancelled).
#pragma once

#include <CLI/CLI.hpp>

namespace cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitCancelled = 3;

void AddTrainCommand(CLI::App* app, int* exit_code);
void AddEvalCommand(CLI::App* app, int* exit_code);
void AddDecideCommand(CLI::App* app, int* exit_code);
void AddBenchCommand(CLI::App* app, int* exit_code);
// run-job --spec FILE: one server job as a child process (run_job_command.cc).
void AddRunJobCommand(CLI::App* app, int* exit_code);
void AddServeCommand(CLI::App* app, int* exit_code);
// fly --model M: one live flight without the server (fly_command.cc).
void AddFlyCommand(CLI::App* app, int* exit_code);
void AddFakeCrazyflieCommand(CLI::App* app, int* exit_code);  // fake_crazyflie_command.cc
// figure --iqn M --out-trajectories F: SVG figures of one evaluation episode (figure_command.cc).
void AddFigureCommand(CLI::App* app, int* exit_code);
// tune-ewaf --iqn M...: EWAF eta/b chosen on held-out environments (tune_command.cc).
void AddTuneEwafCommand(CLI::App* app, int* exit_code);
// table2-report --eval R...: reproduction tables from per-seed eval reports (report_command.cc).
void AddTable2ReportCommand(CLI::App* app, int* exit_code);
// model-info MODEL: the header of a model file as JSON (model_info_command.cc).
void AddModelInfoCommand(CLI::App* app, int* exit_code);

}  // namespace cli
