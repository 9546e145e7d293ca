// Whole loops: training frames per second (paper and reference presets, after the replay holds a
// batch) and evaluation
// episodes per second on two workers against one worker in the same run.
#include <sys/resource.h>

#include <Eigen/Core>

#include "bench/bench.h"
#include "bench/timing.h"
#include "engine/rl/evaluator.h"
#include "engine/rl/oracle_agent.h"
#include "engine/rl/trainer.h"

namespace bench {

namespace {

// Frames per second of `config` on two threads over `measured` frames after a 200-frame warm-up
// (the replay then holds many batches). The epsilon schedule spans the short run, so most of the
// measured frames act greedily, as in the long tail of a real training.
double TrainFramesPerS(engine::TrainConfig config, int64_t measured, int64_t* frames_timed) {
  const int64_t warmup = 200;
  config.frames = warmup + measured;
  config.seed = 17;
  config.threads = 2;
  std::unique_ptr<engine::Trainer> trainer = std::move(engine::Trainer::Create(config).value());
  double t_warm = 0;
  int64_t f_warm = 0;
  engine::TrainCallbacks cb;
  cb.on_episode = [&](const engine::TrainEvent& e) {
    if (f_warm == 0 && e.frames >= warmup) {
      f_warm = e.frames;
      t_warm = NowS();
    }
  };
  const double t0 = NowS();
  (void)trainer->Run(cb);
  const double t1 = NowS();
  if (f_warm == 0) t_warm = t0;  // no episode ended inside the warm-up: time the whole run
  *frames_timed = trainer->frames() - f_warm;
  return static_cast<double>(*frames_timed) / (t1 - t_warm);
}

}  // namespace

nlohmann::json BenchTrain(const BenchOptions& options) {
  const int64_t measured = options.quick ? 500 : options.train_frames;
  int64_t paper_frames = 0, reference_frames = 0;
  const double paper = TrainFramesPerS(engine::TrainPresetPaper(), measured, &paper_frames);
  const double reference =
      TrainFramesPerS(engine::TrainPresetReference(), measured, &reference_frames);
  return {{"train_frames_per_s", paper},
          {"train_frames_measured", paper_frames},
          {"train_100k_minutes_projected", 100000.0 / paper / 60.0},
          {"train_frames_per_s_reference", reference},
          {"train_frames_measured_reference", reference_frames},
          {"train_100k_minutes_projected_reference", 100000.0 / reference / 60.0}};
}

nlohmann::json BenchEval(const BenchOptions& options) {
  engine::NetSpec spec;
  engine::Model model;
  model.info.algo = engine::Algo::kIqn;
  model.iqn = engine::IqnNet(spec);
  engine::Rng rng(4);
  model.iqn.Init(&rng);
  engine::PilotConfig pc;
  std::vector<engine::AgentSpec> agents = {{"ART-IQN", engine::AgentKind::kArt, &model, pc}};
  engine::EvalConfig config;
  config.n_obs = {6};
  config.episodes = options.quick ? 8 : 40;
  auto run = [&](int threads) {
    config.threads = threads;
    const double t0 = NowS();
    engine::StatusOr<engine::EvalResult> r = engine::RunEvaluation(config, agents);
    const double s = NowS() - t0;
    int64_t steps = 0;
    for (const auto& e : r->episodes) steps += e.steps;
    return std::pair<double, int64_t>{config.episodes / s, steps};
  };
  const auto [one, steps_one] = run(1);
  const auto [two, steps_two] = run(2);

  // The Oracle plans every map once (a grid over the arena); timed against the ART-IQN episode
  // of the same run, which is what it adds to in every evaluation.
  std::vector<double> plan_ms;
  engine::OracleAgent oracle(config.env);
  for (int i = 0; i < (options.quick ? 10 : 40); ++i) {
    engine::Rng world_rng(engine::DeriveSeed(77, static_cast<uint64_t>(i)));
    const engine::World world =
        engine::MakeRandomWorld(config.env, 12, /*training_start=*/false, &world_rng);
    const double t0 = NowS();
    oracle.Plan(world);
    plan_ms.push_back(1e3 * (NowS() - t0));
  }
  const double plan_p50 = Quantile(&plan_ms, 0.5);
  config.threads = 1;
  const double t_scripted = NowS();
  engine::StatusOr<engine::EvalResult> scripted =
      engine::RunEvaluation(config, {{"Oracle", engine::AgentKind::kOracle, nullptr, pc},
                                     {"Reactive", engine::AgentKind::kReactive, nullptr, pc}});
  const double scripted_per_s = 2.0 * config.episodes / (NowS() - t_scripted);
  return {{"eval_oracle_plan_ms_p50_n12", plan_p50},
          {"eval_oracle_plan_vs_art_episode", plan_p50 / (1e3 / one)},
          {"eval_scripted_episodes_per_s_1thread", scripted.ok() ? scripted_per_s : 0.0},
          {"eval_episodes_per_s", two},
          {"eval_episodes_per_s_1thread", one},
          {"eval_speedup_2_vs_1_threads", two / one},
          {"eval_steps_identical_across_threads", steps_one == steps_two},
          {"eval_note", "untrained net: episodes end by collision/timeout; steps/episode vary"}};
}

double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

nlohmann::json RunBenchmarks(const BenchOptions& options) {
  nlohmann::json out = nlohmann::json::object();
  auto want = [&](const char* name) { return options.only.empty() || options.only == name; };
  auto merge = [&](const nlohmann::json& part, const char* name) {
    out.update(part);
    if (options.progress) options.progress(std::string(name) + ": " + part.dump());
  };
  double sgemm1 = 0, sgemm2 = 0;
  if (want("sgemm") || want("decide") || want("learn")) {
    const nlohmann::json s = BenchSgemm(options);
    sgemm1 = s["sgemm_gflops_1t"];
    sgemm2 = s["sgemm_gflops_2t"];
    merge(s, "sgemm");
  }
  if (want("env")) merge(BenchEnv(options), "env");
  if (want("decide")) merge(BenchDecide(options, sgemm1), "decide");
  if (want("learn")) merge(BenchLearn(options, sgemm2), "learn");
  if (want("eval")) merge(BenchEval(options), "eval");
  if (want("train")) {
    merge(BenchTrain(options), "train");
    out["peak_rss_mb"] = PeakRssMb();  // training is the largest resident user
  }
  if (!out.contains("peak_rss_mb")) out["peak_rss_mb"] = PeakRssMb();
  out["quick"] = options.quick;
  return out;
}

}  // namespace bench
