// The artiqn subcommands. Each Add*Command registers its flags on `app` and, when chosen, runs
// and stores its process exit code in *exit_code (0 ok, 1 failure, 2 bad input, 3 cancelled).
#pragma once

#include <CLI/CLI.hpp>

#include "server/jobs/job_protocol.h"

namespace cli {

// Every subcommand exits with the codes the job runner reads from `run-job`.
using server::job_protocol::kExitBadInput;
using server::job_protocol::kExitCancelled;
using server::job_protocol::kExitFailure;
using server::job_protocol::kExitOk;

void AddTrainCommand(CLI::App* app, int* exit_code);
void AddEvalCommand(CLI::App* app, int* exit_code);
void AddDecideCommand(CLI::App* app, int* exit_code);
void AddBenchCommand(CLI::App* app, int* exit_code);
// run-job --spec FILE: one server job as a child process (run_job_command.cc).
void AddRunJobCommand(CLI::App* app, int* exit_code);
// remote-job --server URL --job ID --spec F: a server job on a Slurm node, relayed back over
// HTTP (remote_job_command.cc).
void AddRemoteJobCommand(CLI::App* app, int* exit_code);
void AddServeCommand(CLI::App* app, int* exit_code);
// sweep --server URL --file F [--wait]: a sweep submitted to a running server (sweep_command.cc).
void AddSweepCommand(CLI::App* app, int* exit_code);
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
// openapi: the REST API's document with its limits, as `GET /api/v1/openapi.json` serves it.
void AddOpenApiCommand(CLI::App* app, int* exit_code);
// scenarios list|show: the saved scenario library; AddScenariosCommand is declared in
// scenario_library.h beside the library readers eval and fly share.

}  // namespace cli
