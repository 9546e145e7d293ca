// artiqn sweep --server URL --file sweep.json [--wait]: submits a sweep (POST /api/v1/sweeps)
// to a running server and, with --wait, follows it to its end. Exit codes: 0 every run
// succeeded (or submitted, without --wait), 1 a run failed or was cancelled, or the server could
// not be reached, 2 the sweep was refused (the server's error names the field).
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include <httplib.h>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/progress.h"
#include "cli/stop_signal.h"

namespace cli {
namespace {

using nlohmann::json;

struct SweepOptions {
  std::string server = "http://127.0.0.1:8080";
  std::string file;
  std::string token;  // default: ARTIQN_TOKEN
  bool wait = false;
  double poll_s = 2.0;
};

// "http://host:port" -> a client of it; the path prefix is always /api/v1.
std::unique_ptr<httplib::Client> ClientOf(const SweepOptions& o) {
  auto client = std::make_unique<httplib::Client>(o.server);
  client->set_connection_timeout(5, 0);
  client->set_read_timeout(30, 0);
  if (!o.token.empty()) client->set_bearer_token_auth(o.token);
  return client;
}

std::string CountsText(const json& sweep) {
  std::string text;
  for (const auto& [status, n] : sweep["status_counts"].items()) {
    text += (text.empty() ? "" : ", ") + std::to_string(n.get<int>()) + " " + status;
  }
  return text;
}

// Polls the sweep until it is no longer running; the sweep as it ended, or null when the
// server stopped answering.
json WaitForSweep(httplib::Client* client, int64_t id, const SweepOptions& o) {
  ProgressLine progress(StderrIsTerminal());
  const std::string path = "/api/v1/sweeps/" + std::to_string(id);
  for (;;) {
    httplib::Result got = client->Get(path);
    if (!got || got->status != 200) {
      progress.Finish();
      std::cerr << "artiqn sweep: GET " << path << " failed"
                << (got ? ": HTTP " + std::to_string(got->status) : "") << "\n";
      return nullptr;
    }
    const json sweep = json::parse(got->body, nullptr, false);
    if (!sweep.is_object()) return nullptr;
    progress.Show("sweep " + std::to_string(id) + ": " + CountsText(sweep));
    if (sweep["status"] != "running") {
      progress.Finish();
      return sweep;
    }
    if (StopRequested()) {
      progress.Finish();
      std::cerr << "artiqn sweep: stopped waiting; the sweep goes on (POST " << path
                << "/cancel stops it)\n";
      return nullptr;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(o.poll_s));
  }
}

int RunSweep(SweepOptions o) {
  if (o.token.empty()) {
    if (const char* env = std::getenv("ARTIQN_TOKEN")) o.token = env;
  }
  std::ifstream in(o.file);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) {
    std::cerr << "artiqn sweep: --file: cannot read " << o.file << "\n";
    return kExitBadInput;
  }
  const std::unique_ptr<httplib::Client> client = ClientOf(o);
  httplib::Result posted = client->Post("/api/v1/sweeps", text.str(), "application/json");
  if (!posted) {
    std::cerr << "artiqn sweep: --server: cannot reach " << o.server << "\n";
    return kExitFailure;
  }
  const json answer = json::parse(posted->body, nullptr, false);
  if (posted->status != 201) {
    const json error = answer.is_object() ? answer.value("error", json::object()) : json::object();
    std::cerr << "artiqn sweep: refused (HTTP " << posted->status << ")";
    if (error.value("field", json()).is_string())
      std::cerr << ": " << error["field"].get<std::string>();
    if (error.value("message", json()).is_string())
      std::cerr << ": " << error["message"].get<std::string>();
    std::cerr << "\n";
    return posted->status == 400 ? kExitBadInput : kExitFailure;
  }
  const int64_t id = answer["id"].get<int64_t>();
  std::cerr << "artiqn sweep: sweep " << id << " launched " << answer["points"].size() << " runs\n";
  if (!o.wait) {
    std::cout << answer.dump(2) << "\n";
    return kExitOk;
  }
  InstallStopSignals();
  const json ended = WaitForSweep(client.get(), id, o);
  if (ended.is_null()) return kExitFailure;
  std::cout << ended.dump(2) << "\n";
  std::cerr << "artiqn sweep: sweep " << id << " " << ended["status"].get<std::string>() << ": "
            << CountsText(ended) << "\n";
  return ended["status"] == "succeeded" ? kExitOk : kExitFailure;
}

}  // namespace

void AddSweepCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* cmd = app->add_subcommand(
      "sweep", "submit a sweep (one job per grid point) to a running server; --wait follows it");
  cmd->add_option("--server", o->server, "the server's base URL (http://HOST:PORT)");
  cmd->add_option("--file", o->file, "the sweep: {kind, name, base, grid, executor}")->required();
  cmd->add_option("--token", o->token, "bearer token (default: ARTIQN_TOKEN)");
  cmd->add_flag("--wait", o->wait, "wait for every run; exit 1 when any did not succeed");
  cmd->add_option("--poll-s", o->poll_s, "seconds between progress polls with --wait")
      ->check(CLI::Range(0.05, 60.0));
  cmd->callback([o, exit_code] { *exit_code = RunSweep(*o); });
}

}  // namespace cli
