// Network hot paths against Eigen's own sgemm rate on the learning step's largest product
// (512 x 512 times 512 x 512), measured in the same run on 1 and 2 threads.
#include <Eigen/Core>

#include "bench/bench.h"
#include "bench/timing.h"
#include "engine/nn/iqn_net.h"
#include "engine/nn/tensor.h"
#include "engine/rl/learner.h"
#include "engine/rl/pilot.h"
#include "engine/rl/replay.h"

namespace bench {
namespace {

// The learn step's product shape: rows x 512 times 512 x 512 (512 rows at the paper's
// B = 32, N = 16; 256 at the reference preset's N = 8).
struct Gemm {
  explicit Gemm(int rows)
      : a(engine::Matrix::Random(rows, 512)),
        b(engine::Matrix::Random(512, 512)),
        c(engine::Matrix::Zero(rows, 512)) {}
  double flops() const { return 2.0 * static_cast<double>(a.rows()) * 512 * 512; }
  engine::Matrix a, b, c;
};

template <class Product>
double Gflops(Gemm* g, int reps, const Product& product) {
  for (int i = 0; i < 3; ++i) product(g);
  std::vector<double> times;
  for (int i = 0; i < reps; ++i) {
    const double t0 = NowS();
    product(g);
    times.push_back(NowS() - t0);
  }
  return g->flops() / Quantile(&times, 0.5) / 1e9;
}

// Eigen's own parallel GEMM on `threads` threads: the baseline the learn step is held to.
double EigenGflops(int rows, int threads, int reps) {
  const engine::ScopedEigenThreads eigen_threads(threads);
  Gemm g(rows);
  return Gflops(&g, reps, [](Gemm* m) { m->c.noalias() = m->a * m->b; });
}

// The product as Linear runs it while learning: rows split evenly over two threads, each block
// a one-thread Eigen product.
double RowSplitGflops(int rows, int reps) {
  Gemm g(rows);
  return Gflops(&g, reps, [](Gemm* m) {
    engine::ParallelRows(
        m->c.rows(),
        [m](Eigen::Index r0, Eigen::Index r1) {
          m->c.middleRows(r0, r1 - r0).noalias() = m->a.middleRows(r0, r1 - r0) * m->b;
        },
        /*min_parallel=*/64, engine::EvenSplit(2));
  });
}

}  // namespace

nlohmann::json BenchSgemm(const BenchOptions& options) {
  const int reps = options.quick ? 50 : 300;
  const double one = EigenGflops(512, 1, reps);
  const double two = EigenGflops(512, 2, reps);
  const double split = RowSplitGflops(512, reps);
  const double two_256 = EigenGflops(256, 2, reps);
  const double split_256 = RowSplitGflops(256, reps);
  return {{"sgemm_gflops_1t", one},
          {"sgemm_gflops_2t", two},
          {"sgemm_shape", "512x512x512"},
          {"sgemm_gflops_2t_row_split", split},
          {"sgemm_row_split_vs_eigen_2t", split / two},
          {"sgemm_gflops_2t_256_rows", two_256},
          {"sgemm_gflops_2t_row_split_256_rows", split_256},
          {"sgemm_row_split_vs_eigen_2t_256_rows", split_256 / two_256}};
}

nlohmann::json BenchDecide(const BenchOptions& options, double sgemm_gflops_1t) {
  engine::NetSpec spec;
  engine::IqnNet net(spec);
  engine::Rng rng(3);
  net.Init(&rng);
  engine::PilotConfig pc;  // K = 64, RTV at 8 taus: 72 rows per decision, on one thread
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

namespace {

struct LearnStepTiming {
  double balanced_ms = 0.0;         // the learner as training runs it: rows split by core speed
  double even_ms = 0.0;             // the same step with an even split, timed in alternate blocks
  double first_thread_share = 0.0;  // where the balance settled
};

// Median milliseconds of one learning step of `config` on two threads, on a replay of random
// transitions (the step's cost does not depend on the values). The balanced and the evenly split
// learner take turns in blocks of 10 steps, so a machine that drifts moves both alike.
LearnStepTiming TimeLearnStep(const engine::TrainConfig& preset, int reps) {
  engine::Rng rng(9);
  engine::TrainConfig config = preset;
  config.threads = 2;
  engine::TrainConfig even_config = config;
  even_config.balance_threads = false;
  std::unique_ptr<engine::Learner> balanced = engine::MakeLearner(config, &rng);
  std::unique_ptr<engine::Learner> even = engine::MakeLearner(even_config, &rng);
  engine::ReplayBuffer replay(1024);
  for (int i = 0; i < 1024; ++i) {
    float obs[7], next[7];
    for (int d = 0; d < 7; ++d) {
      obs[d] = static_cast<float>(rng.Uniform(-3, 3));
      next[d] = obs[d] + 0.05f;
    }
    replay.Add(obs, static_cast<int>(rng.UniformInt(0, 11)), -0.1f, next, i % 50 == 0, 0.99f);
  }
  engine::ReplayBatch batch;
  for (int i = 0; i < 10; ++i) {
    replay.Sample(config.batch_size, &rng, &batch);
    balanced->Learn(batch, &rng);
    even->Learn(batch, &rng);
  }
  constexpr int kBlock = 10;
  std::vector<double> balanced_ms, even_ms;
  for (int done = 0; done < reps; done += kBlock) {
    for (engine::Learner* learner : {balanced.get(), even.get()}) {
      std::vector<double>& out = learner == balanced.get() ? balanced_ms : even_ms;
      for (int i = 0; i < kBlock; ++i) {
        replay.Sample(config.batch_size, &rng, &batch);
        const double t0 = NowS();
        learner->Learn(batch, &rng);
        out.push_back((NowS() - t0) * 1e3);
      }
    }
  }
  return {Quantile(&balanced_ms, 0.5), Quantile(&even_ms, 0.5), balanced->balance().share(0)};
}

}  // namespace

nlohmann::json BenchLearn(const BenchOptions& options, double sgemm_gflops_2t) {
  const int reps = options.quick ? 30 : 200;
  const engine::TrainConfig paper = engine::TrainPresetPaper();
  const engine::TrainConfig reference = engine::TrainPresetReference();
  const LearnStepTiming paper_timing = TimeLearnStep(paper, reps);
  const LearnStepTiming reference_timing = TimeLearnStep(reference, reps);
  const double paper_ms = paper_timing.balanced_ms;
  const double reference_ms = reference_timing.balanced_ms;
  const double gflops = engine::IqnLearnStepFlops(paper) / (paper_ms * 1e-3) / 1e9;
  const double reference_gflops =
      engine::IqnLearnStepFlops(reference) / (reference_ms * 1e-3) / 1e9;
  return {{"learn_step_ms", paper_ms},
          {"learn_step_gflop", engine::IqnLearnStepFlops(paper) / 1e9},
          {"learn_step_gflops", gflops},
          {"learn_step_fraction_of_sgemm_2t", gflops / sgemm_gflops_2t},
          {"learn_step_ms_even_split", paper_timing.even_ms},
          {"learn_step_balance_speedup", paper_timing.even_ms / paper_ms},
          {"learn_step_ms_reference", reference_ms},
          {"learn_step_gflop_reference", engine::IqnLearnStepFlops(reference) / 1e9},
          {"learn_step_gflops_reference", reference_gflops},
          {"learn_step_reference_fraction_of_sgemm_2t", reference_gflops / sgemm_gflops_2t},
          {"learn_step_ms_reference_even_split", reference_timing.even_ms},
          {"learn_step_balance_speedup_reference", reference_timing.even_ms / reference_ms},
          {"learn_balance_first_thread_share", reference_timing.first_thread_share},
          {"learn_threads", 2}};
}

}  // namespace bench
