// ServerOptions: everything `artiqn serve` is started with, with working defaults (loopback,
// an embedded SQLite database in the data directory, the dashboard from web/).
#pragma once

#include <string>
#include <vector>

#include "engine/status.h"

namespace server {

struct ServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;     // 0 = any free port (tests)
  int ws_port = 8081;  // 0 = any free port
  std::string data_dir = "data";
  std::string db_path;          // default: <data_dir>/artiqn.db
  std::string token;            // bearer token for mutating calls (required off loopback)
  int max_jobs = 1;             // jobs running at once; the rest queue
  int max_sweep_points = 64;    // jobs one sweep may launch, in [1, kMaxSweepPoints]
  std::string web_dir;          // default: <source>/web
  std::string migrations_dir;   // default: <source>/migrations
  std::string models_dir;       // default: <source>/models ("models/FILE" references)
  std::string binary;           // the artiqn executable for run-job children (default: self)
  std::string executor_config;  // JSON file with {"slurm": {...}}; "" = local jobs only
  std::vector<std::string> allowed_origins;  // default: the server's own http origin
  double heartbeat_timeout_s = 30.0;
  double cancel_grace_s = 10.0;
  double request_head_timeout_s = 10.0;  // HttpServerOptions'; 0 = no deadline
  int keep_alive_timeout_s = 5;

  // Fills the defaults that depend on other fields; checks ranges and the loopback rule.
  engine::Status Finalize();
};

bool IsLoopbackHost(const std::string& host);

}  // namespace server
