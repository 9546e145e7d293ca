// artiqn train: one training run, headless. Progress on the terminal, JSON-lines events on
// request, checkpoints beside the model, SIGINT/SIGTERM stop at the next episode end.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/progress.h"
#include "cli/stop_signal.h"
#include "engine/blob.h"
#include "engine/rl/config_json.h"
#include "engine/rl/model.h"
#include "engine/rl/trainer.h"
#include "lab/json/json_out.h"

namespace cli {
namespace {

using server::job_protocol::EventType;
using server::job_protocol::EventTypeName;

struct TrainOptions {
  std::string preset = "paper";
  std::string algo;
  std::string config_file;
  int64_t frames = 0;  // 0 = the config's
  int64_t seed = -1;   // -1 = the config's
  int threads = 0;     // 0 = the config's
  std::string out;
  std::string resume;
  std::string events;
  std::string checkpoint;  // default: OUT.ckpt
  std::string curve;       // CSV training curve, one row per episode
  std::string info;        // the model's header (config, seed, frames, wall time) as JSON
  std::string heldout;     // CSV of the held-out checks, one row per check and n_obs
  std::string best_out;    // the network of the best held-out check so far, as a model file
  bool quiet = false;
};

engine::StatusOr<engine::TrainConfig> BuildConfig(const TrainOptions& o) {
  engine::StatusOr<engine::TrainConfig> config = engine::TrainPreset(o.preset);
  if (!config.ok()) return config.status();
  if (!o.config_file.empty()) {
    engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(o.config_file, 1 << 20);
    if (!bytes.ok()) return engine::Status::InvalidArgument("--config", bytes.status().message());
    std::string text(bytes->begin(), bytes->end());
    // A config file may name its own preset; flags given on the command line still win.
    engine::StatusOr<engine::TrainConfig> from_file = engine::TrainConfigFromJson(text);
    if (!from_file.ok()) return from_file.status();
    config = from_file;
  }
  if (!o.algo.empty()) {
    if (o.algo == "iqn") {
      config->algo = engine::Algo::kIqn;
    } else if (o.algo == "dqn") {
      config->algo = engine::Algo::kDqn;
    } else {
      return engine::Status::InvalidArgument("--algo", "must be iqn or dqn");
    }
  }
  if (o.frames > 0) config->frames = o.frames;
  if (o.seed >= 0) config->seed = static_cast<uint64_t>(o.seed);
  if (o.threads > 0) config->threads = o.threads;
  ENGINE_RETURN_IF_ERROR(config->Validate());
  return config;
}

constexpr const char* kCurveHeader =
    "episode,frames,return,outcome,steps,alpha,epsilon,loss,stage,success_rate,collision_rate,"
    "timeout_rate,frames_per_s,elapsed_s,start_level";

std::string CurveRow(const engine::TrainEvent& e) {
  char row[320];
  std::snprintf(row, sizeof(row),
                "%lld,%lld,%.4f,%s,%d,%.4f,%.4f,%.6g,%d,%.4f,%.4f,%.4f,%.1f,%.2f,%.2f",
                static_cast<long long>(e.episode), static_cast<long long>(e.frames),
                static_cast<double>(e.episode_return), engine::OutcomeName(e.outcome), e.steps,
                static_cast<double>(e.alpha), static_cast<double>(e.epsilon),
                static_cast<double>(e.loss), e.stage, e.success_rate, e.collision_rate,
                e.timeout_rate, e.frames_per_s, e.elapsed_s, static_cast<double>(e.start_level));
  return row;
}

constexpr const char* kHeldoutHeader =
    "frames,episode,agent,n_obs,episodes,success_rate,success_lo,success_hi,collision_rate,"
    "timeout_rate,nav_time_s";

std::string HeldoutRow(const engine::HeldoutEvent& e, const engine::EvalRow& r) {
  char row[256];
  std::snprintf(row, sizeof(row), "%lld,%lld,%s,%d,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.2f",
                static_cast<long long>(e.frames), static_cast<long long>(e.episode),
                e.agent.c_str(), r.n_obs, r.episodes, r.success_rate, r.success_ci.lo,
                r.success_ci.hi, r.collision_rate, r.timeout_rate, r.nav_time_s);
  return row;
}

// Opens FILE for appending (a resumed run continues it) and writes `header` when it is new.
bool OpenAppendCsv(const std::string& path, const char* header, const char* flag,
                   std::ofstream* file) {
  const bool fresh = !std::ifstream(path).good();
  file->open(path, std::ios::app);
  if (!*file) {
    std::cerr << "artiqn train: " << flag << ": cannot open " << path << "\n";
    return false;
  }
  if (fresh) *file << header << "\n";
  return true;
}

// The steps of RunTrain print their own refusal ("artiqn train: ...").
std::unique_ptr<engine::Trainer> MakeTrainer(const TrainOptions& o) {
  if (!o.resume.empty()) {
    engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(o.resume);
    if (!bytes.ok()) {
      std::cerr << "artiqn train: --resume: " << bytes.status().message() << "\n";
      return nullptr;
    }
    engine::StatusOr<std::unique_ptr<engine::Trainer>> resumed = engine::Trainer::Resume(*bytes);
    if (!resumed.ok()) {
      std::cerr << "artiqn train: --resume: " << resumed.status().ToString() << "\n";
      return nullptr;
    }
    return std::move(resumed.value());
  }
  engine::StatusOr<engine::TrainConfig> config = BuildConfig(o);
  if (!config.ok()) {
    std::cerr << "artiqn train: " << config.status().ToString() << "\n";
    return nullptr;
  }
  return std::move(engine::Trainer::Create(*config).value());
}

// The files a training writes besides its model. Appended, so a resumed run continues them.
struct TrainOutputs {
  std::ofstream events_file, curve_file, heldout_file;
  std::ostream* events = nullptr;  // stdout, events_file or none
  std::string checkpoint_path;
};

bool OpenOutputs(const TrainOptions& o, TrainOutputs* out) {
  if (o.events == "-") {
    out->events = &std::cout;
  } else if (!o.events.empty()) {
    out->events_file.open(o.events, std::ios::app);
    if (!out->events_file) {
      std::cerr << "artiqn train: --events: cannot open " << o.events << "\n";
      return false;
    }
    out->events = &out->events_file;
  }
  out->checkpoint_path = o.checkpoint.empty() ? o.out + ".ckpt" : o.checkpoint;
  if (!o.curve.empty() && !OpenAppendCsv(o.curve, kCurveHeader, "--curve", &out->curve_file)) {
    return false;
  }
  return o.heldout.empty() ||
         OpenAppendCsv(o.heldout, kHeldoutHeader, "--heldout", &out->heldout_file);
}

// The best held-out score so far: a resumed run starts from the one its best model holds.
double BestHeldoutSoFar(const TrainOptions& o) {
  if (o.best_out.empty() || o.resume.empty()) return -1.0;
  engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(o.best_out, 1 << 30);
  if (!bytes.ok()) return -1.0;
  engine::StatusOr<engine::ModelInfo> info = engine::ReadModelInfo(*bytes);
  return info.ok() && info->selection ? info->selection->heldout_success : -1.0;
}

// A training's callbacks: events, CSV rows, the progress line, and the best model by held-out
// check.
class TrainReport {
 public:
  TrainReport(const TrainOptions& o, TrainOutputs* out, engine::Trainer* trainer)
      : o_(o),
        out_(out),
        trainer_(trainer),
        progress_(!o.quiet && StderrIsTerminal()),
        best_heldout_(BestHeldoutSoFar(o)) {}

  engine::TrainCallbacks Callbacks() {
    engine::TrainCallbacks callbacks;
    callbacks.on_episode = [this](const engine::TrainEvent& e) { OnEpisode(e); };
    callbacks.on_heldout = [this](const engine::HeldoutEvent& e) { OnHeldout(e); };
    callbacks.on_checkpoint = [this](int64_t frames, const std::vector<uint8_t>& bytes) {
      OnCheckpoint(frames, bytes);
    };
    callbacks.should_stop = [] { return StopRequested(); };
    return callbacks;
  }
  void Finish() { progress_.Finish(); }

 private:
  void Write(const nlohmann::json& event) {
    if (out_->events) *out_->events << event.dump() << "\n" << std::flush;
  }

  void OnEpisode(const engine::TrainEvent& e) {
    Write(json_out::TrainEventJson(e));
    if (out_->curve_file.is_open()) out_->curve_file << CurveRow(e) << "\n" << std::flush;
    char line[256];
    std::snprintf(line, sizeof(line),
                  "episode %lld | %lld/%lld frames | %.0f frames/s | return %7.2f | success %.2f | "
                  "eps %.2f | stage %d | ETA %s",
                  static_cast<long long>(e.episode), static_cast<long long>(e.frames),
                  static_cast<long long>(trainer_->config().frames), e.frames_per_s,
                  static_cast<double>(e.episode_return), e.success_rate,
                  static_cast<double>(e.epsilon), e.stage, FormatDuration(e.eta_s).c_str());
    progress_.Show(line);
  }

  void OnHeldout(const engine::HeldoutEvent& e) {
    Write(json_out::HeldoutEventJson(e));
    const engine::TrainConfig& config = trainer_->config();
    std::string line = "held-out check at " + std::to_string(e.frames) + " frames (" + e.agent +
                       ", suite " + std::to_string(config.heldout_seed) + "):";
    for (const engine::EvalRow& r : e.rows) {
      if (out_->heldout_file.is_open())
        out_->heldout_file << HeldoutRow(e, r) << "\n" << std::flush;
      char part[96];
      std::snprintf(part, sizeof(part), " n_obs %d success %.2f collision %.2f", r.n_obs,
                    r.success_rate, r.collision_rate);
      line += part;
    }
    line += SaveIfBest(engine::HeldoutScore(e));
    // A line of its own, on a terminal or in a log: the check is the run's quality so far.
    if (!o_.quiet) {
      progress_.Finish();
      std::cerr << line << "\n";
    }
  }

  // Ties go to the later network: it has trained longer for the same held-out quality. Returns
  // the note for the check's line.
  std::string SaveIfBest(double score) {
    if (o_.best_out.empty() || score < best_heldout_) return "";
    const engine::TrainConfig& config = trainer_->config();
    engine::Model best = trainer_->ExportModel();
    best.info.selection =
        engine::ModelSelection{score, config.heldout_seed, config.heldout_episodes, config.frames};
    const engine::Status saved = engine::SaveModel(&best, o_.best_out);
    if (!saved.ok()) {
      std::cerr << "\nartiqn train: --best-out: " << saved.ToString() << "\n";
      return "";
    }
    best_heldout_ = score;
    return " (best so far, saved to " + o_.best_out + ")";
  }

  void OnCheckpoint(int64_t frames, const std::vector<uint8_t>& bytes) {
    engine::Status s = engine::WriteFileAtomic(out_->checkpoint_path, bytes);
    if (!s.ok()) std::cerr << "\nartiqn train: checkpoint: " << s.ToString() << "\n";
    Write({{"type", EventTypeName(EventType::kCheckpoint)},
           {"frames", frames},
           {"path", out_->checkpoint_path}});
  }

  const TrainOptions& o_;
  TrainOutputs* out_;
  engine::Trainer* trainer_;
  ProgressLine progress_;
  double best_heldout_;
};

// The model, its header (--info) and the closing summary. Returns the exit code.
int SaveTraining(const TrainOptions& o, const engine::Status& status, engine::Trainer* trainer,
                 const TrainOutputs& out) {
  engine::Model model = trainer->ExportModel();
  const engine::Status saved = engine::SaveModel(&model, o.out);
  if (!saved.ok()) {
    std::cerr << "artiqn train: " << saved.ToString() << "\n";
    return kExitFailure;
  }
  if (!o.info.empty()) {
    const std::string header = engine::ModelHeaderJson(model.info, 2) + "\n";
    const engine::Status written =
        engine::WriteFileAtomic(o.info, std::vector<uint8_t>(header.begin(), header.end()));
    if (!written.ok()) {
      std::cerr << "artiqn train: --info: " << written.ToString() << "\n";
      return kExitFailure;
    }
  }
  const nlohmann::json summary = {{"type", EventTypeName(EventType::kDone)},
                                  {"status", status.ok() ? "succeeded" : "cancelled"},
                                  {"model", o.out},
                                  {"checkpoint", out.checkpoint_path},
                                  {"frames", trainer->frames()},
                                  {"episodes", trainer->episodes()},
                                  {"stage", trainer->stage()},
                                  {"wall_time_s", trainer->wall_time_s()}};
  if (out.events) *out.events << summary.dump() << "\n" << std::flush;
  if (!o.quiet && out.events != &std::cout) std::cerr << summary.dump() << "\n";
  return status.ok() ? kExitOk : kExitCancelled;
}

int RunTrain(const TrainOptions& o) {
  const std::unique_ptr<engine::Trainer> trainer = MakeTrainer(o);
  if (!trainer) return kExitBadInput;
  TrainOutputs out;
  if (!OpenOutputs(o, &out)) return kExitBadInput;
  InstallStopSignals();
  TrainReport report(o, &out, trainer.get());
  const engine::Status status = trainer->Run(report.Callbacks());
  report.Finish();
  if (status.code() == engine::StatusCode::kInternal) {
    std::cerr << "artiqn train: failed: " << status.ToString() << "\n";
    return kExitFailure;
  }
  return SaveTraining(o, status, trainer.get(), out);
}

}  // namespace

void AddTrainCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* cmd = app->add_subcommand("train", "Train an IQN (or DQN) policy headless");
  // The engine's TrainPreset() knows the presets and refuses any other, naming the field: no
  // second list here to drift from it (the list grew by "lab" once and this copy was missed).
  cmd->add_option("--preset", o->preset, "paper (default), reference or lab");
  cmd->add_option("--algo", o->algo, "iqn (default) or dqn")->check(CLI::IsMember({"iqn", "dqn"}));
  cmd->add_option("--config", o->config_file, "JSON file with TrainConfig keys")
      ->check(CLI::ExistingFile);
  cmd->add_option("--frames", o->frames, "environment steps (default: the config's)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o->seed, "random seed")->check(CLI::NonNegativeNumber);
  cmd->add_option("--threads", o->threads, "GEMM threads for learning")->check(CLI::Range(1, 64));
  cmd->add_option("--out", o->out, "model file to write")->required();
  cmd->add_option("--resume", o->resume, "checkpoint to continue from")->check(CLI::ExistingFile);
  cmd->add_option("--events", o->events, "JSON-lines events to FILE (or - for stdout)");
  cmd->add_option("--checkpoint", o->checkpoint, "checkpoint file (default OUT.ckpt)");
  cmd->add_option("--curve", o->curve, "training curve as CSV (one row per episode) to FILE");
  cmd->add_option("--heldout", o->heldout,
                  "held-out checks as CSV (one row per check and n_obs) to FILE");
  cmd->add_option("--best-out", o->best_out,
                  "also keep the network of the best held-out check (mean success) as a model");
  cmd->add_option("--info", o->info,
                  "the model's header (config, seed, frames, wall time) as JSON");
  cmd->add_flag("--quiet", o->quiet, "no progress line");
  cmd->callback([o, exit_code] { *exit_code = RunTrain(*o); });
}

}  // namespace cli
