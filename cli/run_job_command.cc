// artiqn run-job --spec FILE: one server job as a child process (server/jobs/job_runner.h).
//
// Spec (a JSON object; strict: unknown keys, wrong types and bad values exit 2 naming the field):
//   {"job_id": N, "run_id": N,       integers (default 0), for the server's bookkeeping
//    "kind": "train" | "eval",
//    "config": {...},                train: TrainConfig JSON (engine/rl/config_json.h, the keys of
//                                    `artiqn train --config`, preset/frames/seed/algo included);
//                                    eval: see below
//    "resume_checkpoint": "path",    train only, optional: continue from this checkpoint (its own
//                                    config is used, "config" is then ignored)
//    "out_dir": "path",              checkpoints and the model go here (default: the spec's folder)
//    "heartbeat_s": 1.0}             seconds between heartbeats, in (0, 3600]
// Eval config: {"iqn_model": path, "dqn_model": path (at least one of the two), and the keys of
//   engine::EvalSpec (engine/rl/eval_spec.h: n_obs, episodes, seed, preset, eta, threads, trace,
//   trace_quantiles, map), read by its one reader with its limits}
//
// stdout: JSON lines, one object per line, written whole by one writer under a mutex (there is
// no buffering to flush). Any other output of the process goes to stderr: fd 1 is pointed at
// fd 2 and events leave by a private duplicate, so a stray print cannot corrupt the stream.
//   {"type":"started","kind","pid"}                  always first ("kind" null if unreadable)
//   {"type":"heartbeat","t":unix_seconds}            every heartbeat_s, from its own thread
//   train: {"type":"episode", ...TrainEventJson, "unix_s"} per episode;
//          {"type":"heldout", ...HeldoutEventJson} per held-out check;
//          {"type":"checkpoint","frames","path"} per checkpoint, the bytes in
//          out_dir/checkpoint-<frames>.ckpt (written atomically; the last one at the end or stop);
//          {"type":"model","path","header":{...ModelHeaderJson}} for out_dir/model.model;
//          {"type":"done","status":"succeeded"|"cancelled","frames","episodes","wall_time_s"}
//   eval:  {"type":"eval_episode", ...EpisodeJson} per finished episode (completion order),
//          with trace followed at once by its {"type":"trajectory","agent","n_obs",
//          "episode","world":{map
//          JSON},"steps":[{"t","x","y","lasers","action","alpha","rtv"}...]};
//          {"type":"eval_row", ...EvalRowJson} per row; {"type":"done","status":"succeeded"}
//   {"type":"warning","message"}                     e.g. an unknown command
//   {"type":"error","message","field"}               just before exiting 1 or 2
// stdin: JSON-line commands. {"op":"cancel"} requests a stop, exactly like SIGTERM/SIGINT;
// other ops get a warning. EOF is not a cancel (the server keeps stdin open; a job run by hand
// with stdin at /dev/null must still finish).
// Exit codes: 0 succeeded, 1 failure, 2 bad spec, 3 cancelled.
// Cancel during eval: RunEvaluation has no stop hook, so the per-episode callback, once a stop is
// requested, writes {"type":"done","status":"cancelled"} and ends the process with _exit(3) on
// the spot. An evaluation writes no files, so nothing is left half-written.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/flight_job.h"
#include "cli/job_io.h"
#include "cli/stop_signal.h"
#include "engine/blob.h"
#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "engine/rl/config_json.h"
#include "engine/rl/eval_spec.h"
#include "engine/rl/evaluator.h"
#include "engine/rl/model.h"
#include "engine/rl/trainer.h"
#include "lab/json/json_out.h"
#include "server/jobs/job_protocol.h"

namespace cli {
namespace {

using nlohmann::json;
using server::job_protocol::EventType;
using server::job_protocol::EventTypeName;

constexpr size_t kMaxSpecBytes = size_t{16} << 20;

// ---- the spec ----

struct JobSpec {
  int64_t job_id = 0;
  int64_t run_id = 0;
  std::string kind;
  json config = json::object();
  std::string resume_checkpoint;
  std::string out_dir;
  double heartbeat_s = 1.0;
};

engine::StatusOr<JobSpec> ParseSpec(const json& doc, const std::string& spec_path) {
  if (!doc.is_object()) return engine::Status::InvalidArgument("spec", "must be a JSON object");
  ENGINE_RETURN_IF_ERROR(CheckKeys(
      doc, {"job_id", "run_id", "kind", "config", "resume_checkpoint", "out_dir", "heartbeat_s"},
      ""));
  JobSpec spec;
  const int64_t kMax = int64_t{1} << 62;
  ENGINE_RETURN_IF_ERROR(ReadInt(doc, "job_id", "", 0, kMax, &spec.job_id));
  ENGINE_RETURN_IF_ERROR(ReadInt(doc, "run_id", "", 0, kMax, &spec.run_id));
  if (!doc.contains("kind")) return engine::Status::InvalidArgument("kind", "is required");
  ENGINE_RETURN_IF_ERROR(ReadString(doc, "kind", "", &spec.kind));
  if (spec.kind != "train" && spec.kind != "eval" && spec.kind != "flight") {
    return engine::Status::InvalidArgument(
        "kind", "unknown kind \"" + spec.kind + "\" (train, eval or flight)");
  }
  if (doc.contains("config")) {
    if (!doc["config"].is_object())
      return engine::Status::InvalidArgument("config", "must be an object");
    spec.config = doc["config"];
  }
  ENGINE_RETURN_IF_ERROR(ReadString(doc, "resume_checkpoint", "", &spec.resume_checkpoint));
  if (!spec.resume_checkpoint.empty() && spec.kind != "train")
    return engine::Status::InvalidArgument("resume_checkpoint", "only train jobs resume");
  ENGINE_RETURN_IF_ERROR(ReadString(doc, "out_dir", "", &spec.out_dir));
  if (spec.out_dir.empty()) {
    spec.out_dir = std::filesystem::path(spec_path).parent_path().string();
    if (spec.out_dir.empty()) spec.out_dir = ".";
  }
  if (doc.contains("heartbeat_s")) {
    const json& h = doc["heartbeat_s"];
    if (!h.is_number()) return engine::Status::InvalidArgument("heartbeat_s", "must be a number");
    spec.heartbeat_s = h.get<double>();
    if (!(spec.heartbeat_s > 0.0 && spec.heartbeat_s <= 3600.0))
      return engine::Status::InvalidArgument("heartbeat_s", "must be in (0, 3600]");
  }
  return spec;
}

// ---- train ----

int RunTrainJob(const JobSpec& spec, EventWriter* out, const StopFlag& stop) {
  std::unique_ptr<engine::Trainer> trainer;
  if (!spec.resume_checkpoint.empty()) {
    engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(spec.resume_checkpoint);
    engine::StatusOr<std::unique_ptr<engine::Trainer>> resumed =
        bytes.ok() ? engine::Trainer::Resume(*bytes)
                   : engine::StatusOr<std::unique_ptr<engine::Trainer>>(bytes.status());
    if (!resumed.ok()) {
      ReportError(
          out, engine::Status::InvalidArgument("resume_checkpoint", resumed.status().ToString()));
      return kExitBadInput;
    }
    trainer = std::move(resumed.value());
  } else {
    engine::StatusOr<engine::TrainConfig> config = engine::TrainConfigFromJson(spec.config.dump());
    engine::Status valid = config.ok() ? config->Validate() : config.status();
    if (!valid.ok()) {
      // Name the field as it appears in the spec.
      ReportError(
          out, engine::Status::InvalidArgument(
                   valid.field().empty() ? "config" : "config." + valid.field(), valid.message()));
      return kExitBadInput;
    }
    engine::StatusOr<std::unique_ptr<engine::Trainer>> created = engine::Trainer::Create(*config);
    if (!created.ok()) {
      ReportError(out, created.status());
      return kExitBadInput;
    }
    trainer = std::move(created.value());
  }
  std::error_code ec;
  std::filesystem::create_directories(spec.out_dir, ec);
  if (ec) {
    ReportError(out,
                engine::Status::IoError("cannot create " + spec.out_dir + ": " + ec.message()));
    return kExitFailure;
  }

  engine::TrainCallbacks callbacks;
  callbacks.on_episode = [out](const engine::TrainEvent& e) {
    // When the job wrote it: how late the store and the dashboard see it is then measurable.
    nlohmann::json event = json_out::TrainEventJson(e);
    event["unix_s"] = UnixSeconds();
    out->Write(event);
  };
  callbacks.on_heldout = [out](const engine::HeldoutEvent& e) {
    out->Write(json_out::HeldoutEventJson(e));
  };
  callbacks.on_checkpoint = [&](int64_t frames, const std::vector<uint8_t>& bytes) {
    const std::string path = spec.out_dir + "/checkpoint-" + std::to_string(frames) + ".ckpt";
    const engine::Status s = engine::WriteFileAtomic(path, bytes);
    if (!s.ok()) {
      out->Write({{"type", EventTypeName(EventType::kWarning)},
                  {"message", "checkpoint: " + s.ToString()}});
      return;
    }
    out->Write(
        {{"type", EventTypeName(EventType::kCheckpoint)}, {"frames", frames}, {"path", path}});
  };
  callbacks.should_stop = [&stop] { return stop.requested(); };

  const engine::Status status = trainer->Run(callbacks);
  if (!status.ok() && status.code() != engine::StatusCode::kCancelled) {
    ReportError(out, status);
    return kExitFailure;
  }
  engine::Model model = trainer->ExportModel();
  const std::string model_path = spec.out_dir + "/model.model";
  const engine::Status saved = engine::SaveModel(&model, model_path);
  if (!saved.ok()) {
    ReportError(out, saved);
    return kExitFailure;
  }
  out->Write({{"type", EventTypeName(EventType::kModel)},
              {"path", model_path},
              {"header", json::parse(engine::ModelHeaderJson(model.info), nullptr, false)}});
  out->Write({{"type", EventTypeName(EventType::kDone)},
              {"status", status.ok() ? "succeeded" : "cancelled"},
              {"frames", trainer->frames()},
              {"episodes", trainer->episodes()},
              {"wall_time_s", json_out::Num(trainer->wall_time_s())}});
  return status.ok() ? kExitOk : kExitCancelled;
}

// ---- eval ----

// The eval job: the models to load, and the suite in the engine's one reader (EvalSpec).
struct EvalJob {
  std::string iqn_model, dqn_model;
  engine::EvalSpec suite;
};

engine::StatusOr<EvalJob> ParseEvalJob(const json& c) {
  const std::string p = "config.";
  EvalJob job;
  ENGINE_RETURN_IF_ERROR(ReadString(c, "iqn_model", p, &job.iqn_model));
  ENGINE_RETURN_IF_ERROR(ReadString(c, "dqn_model", p, &job.dqn_model));
  if (job.iqn_model.empty() && job.dqn_model.empty())
    return engine::Status::InvalidArgument(p + "iqn_model", "give iqn_model and/or dqn_model");
  json suite = c;
  suite.erase("iqn_model");
  suite.erase("dqn_model");
  engine::StatusOr<engine::EvalSpec> parsed = engine::EvalSpecFromJson(suite.dump(), p);
  if (!parsed.ok()) return parsed.status();
  job.suite = *parsed;
  return job;
}

json TrajectoryJson(const engine::EpisodeRecord& e, const std::string& agent) {
  json steps = json::array();
  for (const engine::TraceStep& s : e.trace) {
    json lasers = json::array();
    for (float r : s.lasers) lasers.push_back(json_out::Num(static_cast<double>(r)));
    steps.push_back({{"t", s.t},
                     {"x", json_out::Num(static_cast<double>(s.x))},
                     {"y", json_out::Num(static_cast<double>(s.y))},
                     {"lasers", lasers},
                     {"action", s.action},
                     {"alpha", json_out::Num(static_cast<double>(s.alpha))},
                     {"rtv", json_out::Num(static_cast<double>(s.rtv))}});
    if (!s.quantiles.empty()) {
      json& step = steps.back();
      step["q"] = json::array();
      step["taus"] = json::array();
      step["quantiles"] = json::array();
      for (float v : s.q) step["q"].push_back(json_out::Num(static_cast<double>(v)));
      for (float v : s.taus) step["taus"].push_back(json_out::Num(static_cast<double>(v)));
      for (float v : s.quantiles)
        step["quantiles"].push_back(json_out::Num(static_cast<double>(v)));
    }
  }
  return {{"type", EventTypeName(EventType::kTrajectory)},
          {"agent", agent},
          {"n_obs", e.n_obs},
          {"episode", e.episode},
          {"world", json::parse(engine::WorldToJson(e.world))},
          {"steps", steps}};
}

int RunEvalJob(const JobSpec& spec, EventWriter* out, const StopFlag& stop) {
  engine::StatusOr<EvalJob> parsed = ParseEvalJob(spec.config);
  if (!parsed.ok()) {
    ReportError(out, parsed.status());
    return kExitBadInput;
  }
  const EvalJob& job = *parsed;
  const engine::EvalSpec& e = job.suite;
  std::unique_ptr<engine::Model> iqn, dqn;
  for (auto [path, slot, field, want] :
       {std::tuple{&job.iqn_model, &iqn, "config.iqn_model", engine::Algo::kIqn},
        std::tuple{&job.dqn_model, &dqn, "config.dqn_model", engine::Algo::kDqn}}) {
    if (path->empty()) continue;
    engine::StatusOr<engine::Model> m = engine::LoadModel(*path);
    if (!m.ok()) {
      ReportError(out, engine::Status::InvalidArgument(field, m.status().message()));
      return kExitBadInput;
    }
    if (m->info.algo != want) {
      ReportError(out, engine::Status::InvalidArgument(
                           field, *path + " is a " + engine::AlgoName(m->info.algo) + " model"));
      return kExitBadInput;
    }
    *slot = std::make_unique<engine::Model>(std::move(m.value()));
  }
  const engine::Model& reference_model = iqn ? *iqn : *dqn;
  engine::EvalConfig config;
  if (e.preset.empty()) {
    config.env = engine::TrainingEnvConfig(reference_model.info);
  } else {
    engine::StatusOr<engine::EnvConfig> env = engine::EnvPreset(e.preset);
    if (!env.ok()) {
      ReportError(out, engine::Status::InvalidArgument("config.preset", env.status().message()));
      return kExitBadInput;
    }
    config.env = *env;
  }
  config.n_obs = e.n_obs;
  config.episodes = e.episodes;
  config.seed = e.seed;
  config.threads = e.threads;
  config.trace = e.trace;
  config.trace_quantiles = e.trace_quantiles;
  config.map_json = e.map_json;

  engine::PilotConfig base = engine::DefaultPilotConfig(reference_model.info);
  base.v_max_mps = config.env.v_max_mps;
  if (e.eta >= 0) base.ewaf.eta = e.eta;
  const std::vector<engine::AgentSpec> agents = engine::Table2Agents(iqn.get(), dqn.get(), base);

  if (stop.requested()) {
    out->Write({{"type", EventTypeName(EventType::kDone)}, {"status", "cancelled"}});
    return kExitCancelled;
  }
  engine::StatusOr<engine::EvalResult> result =
      engine::RunEvaluation(config, agents, [&](const engine::EpisodeRecord& episode) {
        json event = json_out::EpisodeJson(episode, agents[episode.agent].name);
        event["type"] = EventTypeName(EventType::kEvalEpisode);
        out->Write(event);
        // Its trajectory follows at once, so a dashboard can show episodes as they finish.
        if (config.trace) out->Write(TrajectoryJson(episode, agents[episode.agent].name));
        // No stop hook in RunEvaluation: end the process here (see the top of the file).
        if (stop.requested())
          out->WriteAndExit({{"type", EventTypeName(EventType::kDone)}, {"status", "cancelled"}},
                            kExitCancelled);
      });
  if (!result.ok()) {
    ReportError(out, result.status());
    return result.status().code() == engine::StatusCode::kInvalidArgument ? kExitBadInput
                                                                          : kExitFailure;
  }
  for (const engine::EvalRow& row : result->rows) {
    json event = json_out::EvalRowJson(row);
    event["type"] = EventTypeName(EventType::kEvalRow);
    out->Write(event);
  }
  out->Write({{"type", EventTypeName(EventType::kDone)}, {"status", "succeeded"}});
  return kExitOk;
}

// ---- the command ----

int RunJob(const std::string& spec_path) {
  InstallStopSignals();
  EventWriter out;
  if (!out.Open()) {
    std::cerr << "artiqn run-job: cannot set up the event stream\n";
    return kExitFailure;
  }
  json doc;
  engine::Status read_status;
  engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(spec_path, kMaxSpecBytes);
  if (!bytes.ok()) {
    read_status = engine::Status::InvalidArgument("--spec", bytes.status().message());
  } else {
    doc = json::parse(bytes->begin(), bytes->end(), nullptr, /*allow_exceptions=*/false);
    if (doc.is_discarded())
      read_status = engine::Status::InvalidArgument("--spec", spec_path + " is not valid JSON");
  }
  const json kind = doc.is_object() && doc.contains("kind") && doc["kind"].is_string()
                        ? doc["kind"]
                        : json(nullptr);
  out.Write({{"type", EventTypeName(EventType::kStarted)},
             {"kind", kind},
             {"pid", static_cast<int64_t>(getpid())}});
  engine::StatusOr<JobSpec> spec =
      read_status.ok() ? ParseSpec(doc, spec_path) : engine::StatusOr<JobSpec>(read_status);
  if (!spec.ok()) {
    ReportError(&out, spec.status());
    return kExitBadInput;
  }

  StopFlag stop;
  Heartbeat heartbeat(&out, spec->heartbeat_s);
  CommandReader commands(&out, &stop.command);
  if (spec->kind == "flight") return RunFlightJob(spec->config, &out, &stop, &commands);
  return spec->kind == "train" ? RunTrainJob(*spec, &out, stop) : RunEvalJob(*spec, &out, stop);
}

}  // namespace

void AddRunJobCommand(CLI::App* app, int* exit_code) {
  auto spec = std::make_shared<std::string>();
  CLI::App* cmd = app->add_subcommand(
      "run-job", "Run one server job (JSON-lines events on stdout, commands on stdin)");
  cmd->add_option("--spec", *spec, "job spec JSON file")->required();
  cmd->callback([spec, exit_code] { *exit_code = RunJob(*spec); });
}

}  // namespace cli
