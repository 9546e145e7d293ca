// artiqn serve: the REST API, WebSocket streaming, the SQLite store and the job runner in one
// process; stops cleanly on SIGINT/SIGTERM (running jobs are cancelled and checkpoint).
#include <cstdlib>
#include <iostream>
#include <memory>
#include <sstream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/stop_signal.h"
#include "engine/blob.h"
#include "server/app/server_app.h"

namespace cli {
namespace {

struct ServeOptions {
  server::ServerOptions server;
  std::string origins;
  std::string
      port_file;  // written once listening: {"http_port", "ws_port", "pid"} (tests, scripts)
};

int RunServe(ServeOptions o) {
  if (o.server.token.empty()) {
    if (const char* env = std::getenv("ARTIQN_TOKEN")) o.server.token = env;
  }
  std::stringstream ss(o.origins);
  std::string origin;
  while (std::getline(ss, origin, ','))
    if (!origin.empty()) o.server.allowed_origins.push_back(origin);
  InstallStopSignals();
  server::ServerApp app(o.server);
  const engine::Status s = app.Start();
  if (!s.ok()) {
    std::cerr << "artiqn serve: " << s.ToString() << "\n";
    return s.code() == engine::StatusCode::kInvalidArgument ? kExitBadInput : kExitFailure;
  }
  std::cerr << "artiqn serve: dashboard and API on http://" << app.options().host << ":"
            << app.http_port() << "/ (API under /api/v1), WebSocket on ws://" << app.options().host
            << ":" << app.ws_port() << "/ws, database " << app.options().db_path << "\n";
  if (!o.port_file.empty()) {
    const std::string text = nlohmann::json{
        {"http_port", app.http_port()},
        {"ws_port", app.ws_port()},
        {"pid", static_cast<int64_t>(
                    getpid())}}.dump();
    (void)engine::WriteFileAtomic(o.port_file, std::vector<uint8_t>(text.begin(), text.end()));
  }
  while (!StopRequested()) usleep(100 * 1000);
  std::cerr << "artiqn serve: stopping\n";
  app.Stop();
  return kExitOk;
}

}  // namespace

void AddServeCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<ServeOptions>();
  CLI::App* cmd =
      app->add_subcommand("serve", "Run the server: REST API, WebSocket, dashboard, jobs");
  cmd->add_option("--host", o->server.host, "listen address (beyond loopback needs --token)");
  cmd->add_option("--port", o->server.port, "HTTP port (0 = any free port)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--ws-port", o->server.ws_port, "WebSocket port")->check(CLI::Range(0, 65535));
  cmd->add_option("--db", o->server.db_path, "SQLite database (default DATA/artiqn.db)");
  cmd->add_option("--data", o->server.data_dir, "data directory (database, job folders)");
  cmd->add_option("--token", o->server.token, "bearer token for mutating calls (or ARTIQN_TOKEN)");
  cmd->add_option("--max-jobs", o->server.max_jobs, "jobs running at once")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--max-sweep-points", o->server.max_sweep_points,
                  "jobs one sweep may launch (a larger grid is refused)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--executor-config", o->server.executor_config,
                  "JSON file {\"slurm\": {...}}: jobs with \"executor\": \"slurm\" go to Slurm")
      ->check(CLI::ExistingFile);
  cmd->add_option("--web", o->server.web_dir, "dashboard folder (default: the source tree's web/)");
  cmd->add_option("--migrations", o->server.migrations_dir, "migrations folder");
  cmd->add_option("--models", o->server.models_dir, "folder of models/NAME.model references");
  cmd->add_option("--origins", o->origins, "allowed WebSocket origins, comma-separated");
  cmd->add_option("--port-file", o->port_file, "write the bound ports as JSON to FILE");
  cmd->add_option("--heartbeat-timeout", o->server.heartbeat_timeout_s,
                  "seconds without a job line")
      ->check(CLI::Range(1.0, 3600.0));
  cmd->add_option("--request-head-timeout-s", o->server.request_head_timeout_s,
                  "seconds from a connection's accept or last response to a complete request "
                  "head, else it is closed (0 = none)")
      ->check(CLI::Range(0.0, 3600.0));
  cmd->add_option("--keep-alive-timeout-s", o->server.keep_alive_timeout_s,
                  "seconds an idle kept-alive connection waits for its next request")
      ->check(CLI::Range(1, 3600));
  cmd->callback([o, exit_code] { *exit_code = RunServe(*o); });
}

}  // namespace cli
