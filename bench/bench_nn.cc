// Network hot paths against Eigen's own sgemm rate on the learning step's largest product
// (512 x 512 times 512 x 512), measured in the same run on 1 and 2 threads.
#include <Eigen/Core>

#include "bench/bench.h"
#include "bench/timing.h"
#include "engine/nn/iqn_net.h"
#include "engine/rl/learner.h"
#include "engine/rl/pilot.h"
#include "engine/rl/replay.h"

namespace bench {
namespace {

double SgemmGflops(int threads, int reps) {
  Eigen::setNbThreads(threads);
  const int n = 512;
  engine::Matrix a = engine::Matrix::Random(n, n), b = engine::Matrix::Random(n, n), c(n, n);
  for (int i = 0; i < 3; ++i) c.noalias() = a * b;
  std::vector<double> times;
  for (int i = 0; i < reps; ++i) {
    const double t0 = NowS();
    c.noalias() = a * b;
    times.push_back(NowS() - t0);
  }
  const double flops = 2.0 * n * n * n;
  return flops / Quantile(&times, 0.5) / 1e9;
}

}  // namespace

nlohmann::json BenchSgemm(const BenchOptions& options) {
  const int reps = options.quick ? 50 : 300;
  const double one = SgemmGflops(1, reps);
  const double two = SgemmGflops(2, reps);
  Eigen::setNbThreads(1);
  return {{"sgemm_gflops_1t", one}, {"sgemm_gflops_2t", two}, {"sgemm_shape", "512x512x512"}};
}

nlohmann::json BenchDecide(const BenchOptions& options, double sgemm_gflops_1t) {
  Eigen::setNbThreads(1);
  engine::NetSpec spec;
  engine::IqnNet net(spec);
  engine::Rng rng(3);
  net.Init(&rng);
  engine::PilotConfig pc;  // K = 64, RTV at 8 taus: 72 rows per decision
  pc.adaptive = true;
  engine::Pilot pilot(&net, pc);
  engine::Observation obs = {0.1f, -2.5f, 5.2f, 1.3f, 2.0f, 0.7f, 0.45f};
  const int reps = options.quick ? 500 : 5000;
  for (int i = 0; i < 50; ++i) pilot.Decide(obs, &rng);
  std::vector<double> us;
  us.reserve(reps);
  for (int i = 0; i < reps; ++i) {
    obs[0] = 0.001f * static_cast<float>(i % 100);
    const double t0 = NowS();
    pilot.Decide(obs, &rng);
    us.push_back((NowS() - t0) * 1e6);
  }
  const double p50 = Quantile(&us, 0.5);
  const double p99 = Quantile(&us, 0.99);
  const int rows = pc.k_policy + pc.rtv_levels / 2;
  const double gflops = engine::IqnForwardFlops(spec, 1, rows) / (p50 * 1e-6) / 1e9;
  return {{"decide_p50_us", p50},
          {"decide_p99_us", p99},
          {"decide_rows", rows},
          {"decide_gflops", gflops},
          {"decide_fraction_of_sgemm_1t", gflops / sgemm_gflops_1t}};
}

nlohmann::json BenchLearn(const BenchOptions& options, double sgemm_gflops_2t) {
  Eigen::setNbThreads(2);
  engine::TrainConfig config = engine::TrainPresetPaper();
  engine::Rng rng(9);
  std::unique_ptr<engine::Learner> learner = engine::MakeLearner(config, &rng);
  engine::ReplayBuffer replay(1024);
  for (int i = 0; i < 1024; ++i) {
    float obs[7], next[7];
    for (int d = 0; d < 7; ++d) {
      obs[d] = static_cast<float>(rng.Uniform(-3, 3));
      next[d] = obs[d] + 0.05f;
    }
    replay.Add(obs, static_cast<int>(rng.UniformInt(0, 11)), -0.1f, next, i % 50 == 0);
  }
  engine::ReplayBatch batch;
  for (int i = 0; i < 10; ++i) {
    replay.Sample(config.batch_size, &rng, &batch);
    learner->Learn(batch, &rng);
  }
  const int reps = options.quick ? 30 : 200;
  std::vector<double> ms;
  for (int i = 0; i < reps; ++i) {
    replay.Sample(config.batch_size, &rng, &batch);
    const double t0 = NowS();
    learner->Learn(batch, &rng);
    ms.push_back((NowS() - t0) * 1e3);
  }
  Eigen::setNbThreads(1);
  const double median_ms = Quantile(&ms, 0.5);
  const double gflops = engine::IqnLearnStepFlops(config) / (median_ms * 1e-3) / 1e9;
  return {{"learn_step_ms", median_ms},
          {"learn_step_p90_ms", Quantile(&ms, 0.9)},
          {"learn_step_gflop", engine::IqnLearnStepFlops(config) / 1e9},
          {"learn_step_gflops", gflops},
          {"learn_step_fraction_of_sgemm_2t", gflops / sgemm_gflops_2t},
          {"learn_threads", 2}};
}

}  // namespace bench
