// artiqn remote-job --server URL --job ID --spec FILE [--work-dir DIR] [--remove-work-dir]
// [--server-wait-s S]: one server job on a machine away from the server (the one step of a
// Slurm batch job). It downloads the job's inputs, runs `artiqn run-job` as a child (the same
// job a local server runs), and relays its lines and files back to the server (job_relay.h)
// with the token in ARTIQN_JOB_TOKEN. SIGTERM (scancel) cancels the child, which checkpoints;
// the relay sends what is left and exits with the child's code, so Slurm's state follows the
// job's. A server that cannot be reached for --server-wait-s ends the job.
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/job_relay.h"
#include "cli/stop_signal.h"
#include "server/jobs/job_runner.h"

namespace cli {
namespace {

using nlohmann::json;
using server::RelayExit;

struct RemoteJobOptions {
  std::string server;
  int64_t job_id = 0;
  std::string spec_file;
  std::string work_dir;  // default: the spec's folder
  bool remove_work_dir = false;
  double server_wait_s = 600.0;
};

std::string SelfBinary() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  return n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string();
}

// "input:NAME" in the spec's file fields becomes the downloaded file's path.
engine::Status FetchInputs(JobRelay* relay, const std::string& dir, json* spec) {
  if (!spec->contains("inputs")) return engine::Status::Ok();
  const json inputs = (*spec)["inputs"];
  spec->erase("inputs");
  if (!inputs.is_array()) return engine::Status::InvalidArgument("inputs", "must be an array");
  for (const json& name : inputs) {
    if (!name.is_string()) return engine::Status::InvalidArgument("inputs", "must hold names");
    const std::string n = name.get<std::string>();
    const std::string path = (std::filesystem::path(dir) / n).string();
    ENGINE_RETURN_IF_ERROR(relay->Download(n, path));
    for (json* holder : {spec->contains("config") ? &(*spec)["config"] : nullptr, spec}) {
      if (!holder || !holder->is_object()) continue;
      for (auto& [key, value] : holder->items())
        if (value.is_string() && value.get<std::string>() == "input:" + n) value = path;
    }
  }
  return engine::Status::Ok();
}

// The child's end as the relay reports it.
struct ChildEnd {
  std::mutex mu;
  std::optional<RelayExit> exit;
};

int RunRemoteJob(const RemoteJobOptions& o) {
  const char* token = std::getenv("ARTIQN_JOB_TOKEN");
  if (!token || !*token) {
    std::fprintf(stderr, "artiqn remote-job: ARTIQN_JOB_TOKEN is not set\n");
    return kExitBadInput;
  }
  std::ifstream in(o.spec_file);
  std::stringstream text;
  text << in.rdbuf();
  json spec = json::parse(text.str(), nullptr, false);
  if (!spec.is_object() || !spec.value("run_id", json()).is_number_integer()) {
    std::fprintf(stderr, "artiqn remote-job: %s is not a job spec\n", o.spec_file.c_str());
    return kExitBadInput;
  }
  const std::string dir =
      o.work_dir.empty() ? std::filesystem::path(o.spec_file).parent_path().string() : o.work_dir;
  for (const char* sub : {"/stage", "/inputs", "/out", "/runner"})
    std::filesystem::create_directories(dir + sub);

  RelayOptions ro;
  ro.server_url = o.server;
  ro.job_id = o.job_id;
  ro.token = token;
  ro.stage_dir = dir + "/stage";
  JobRelay relay(ro);
  ChildEnd end;
  server::JobRunnerOptions jo;
  jo.binary = SelfBinary();
  jo.work_dir = dir + "/runner";
  jo.max_jobs = 1;
  jo.heartbeat_timeout_s = 60.0;
  jo.cancel_grace_s = 20.0;
  server::JobCallbacks cb;
  cb.on_line = [&relay](int64_t, const std::string& line) { relay.Add(line); };
  cb.on_finished = [&end](int64_t, server::job_protocol::JobStatus, int code,
                          const std::string& error) {
    std::lock_guard<std::mutex> lock(end.mu);
    end.exit = RelayExit{code, error};
  };
  server::JobRunner runner(jo, cb);
  InstallStopSignals();

  const engine::Status fetched = FetchInputs(&relay, dir + "/inputs", &spec);
  if (fetched.ok()) {
    spec["out_dir"] = dir + "/out";
    runner.Submit({o.job_id, spec["run_id"].get<int64_t>(), spec.dump()});
  } else {
    // Said in the run's events and as the job's end; nothing ran.
    const std::string why = "the job's inputs could not be fetched: " + fetched.ToString();
    relay.Add(json{{"type", "error"}, {"message", why}}.dump());
    std::lock_guard<std::mutex> lock(end.mu);
    end.exit = RelayExit{kExitBadInput, why};
  }

  bool cancel_sent = false;
  double backoff_s = 0.25;
  for (;;) {
    if (StopRequested() && !cancel_sent) {
      runner.Cancel(o.job_id);
      cancel_sent = true;
    }
    std::optional<RelayExit> exit;
    {
      std::lock_guard<std::mutex> lock(end.mu);
      exit = end.exit;
    }
    std::string why;
    const JobRelay::Sent sent = relay.SendOnce(exit, &why);
    if (sent == JobRelay::Sent::kRefused) {
      std::fprintf(stderr, "artiqn remote-job: the server refused job %lld: %s\n",
                   static_cast<long long>(o.job_id), why.c_str());
      runner.Shutdown();
      return kExitFailure;
    }
    if (exit && relay.exit_delivered()) break;
    if (sent == JobRelay::Sent::kRetry) {
      if (relay.seconds_since_contact() > o.server_wait_s) {
        std::fprintf(stderr, "artiqn remote-job: no server for %.0f s (%s); giving up\n",
                     o.server_wait_s, why.c_str());
        runner.Shutdown();
        return kExitFailure;
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(backoff_s));
      backoff_s = std::min(2.0, backoff_s * 2);
      continue;
    }
    backoff_s = 0.25;
    // Nothing pending: wait for the job's next line (the loop looks at its end and at stop
    // requests at least every 100 ms).
    if (sent == JobRelay::Sent::kNothing) relay.WaitForLines(0.1);
  }
  runner.Shutdown();
  if (o.remove_work_dir) {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
  std::lock_guard<std::mutex> lock(end.mu);
  return end.exit->exit_code;
}

}  // namespace

void AddRemoteJobCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<RemoteJobOptions>();
  CLI::App* cmd = app->add_subcommand(
      "remote-job", "Run one server job away from the server (a Slurm batch job's step)");
  cmd->add_option("--server", o->server, "the server's URL, http://HOST:PORT")->required();
  cmd->add_option("--job", o->job_id, "the job's id")->required()->check(CLI::PositiveNumber);
  cmd->add_option("--spec", o->spec_file, "the job's spec (JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--work-dir", o->work_dir, "scratch folder (default: the spec's)");
  cmd->add_flag("--remove-work-dir", o->remove_work_dir, "delete the scratch folder at the end");
  cmd->add_option("--server-wait-s", o->server_wait_s,
                  "how long the server may be unreachable before the job gives up")
      ->check(CLI::Range(1.0, 86400.0));
  cmd->callback([o, exit_code] { *exit_code = RunRemoteJob(*o); });
}

}  // namespace cli
