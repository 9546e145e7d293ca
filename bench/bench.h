// Engine benchmarks: environment step, pilot decision, learning step, Eigen sgemm (the
// baseline of the network paths), training loop, evaluation, peak memory. Each returns its
// figures as JSON, including the ratio against its in-run baseline.
#pragma once

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

namespace bench {

struct BenchOptions {
  bool quick = false;           // shorter runs (CI smoke); figures are noisier
  std::string only;             // run just this benchmark (env, decide, learn, sgemm, train, eval)
  int64_t train_frames = 3000;  // frames of the training-loop benchmark (>= 2000 after warm-up)
  std::function<void(const std::string&)> progress;  // one line per finished benchmark
};

// Runs the benchmarks and returns one flat JSON object, e.g. {"env_steps_per_s": ...}.
nlohmann::json RunBenchmarks(const BenchOptions& options);

nlohmann::json BenchEnv(const BenchOptions& options);
nlohmann::json BenchSgemm(const BenchOptions& options);
nlohmann::json BenchDecide(const BenchOptions& options, double sgemm_gflops_1t);
nlohmann::json BenchLearn(const BenchOptions& options, double sgemm_gflops_2t);
nlohmann::json BenchTrain(const BenchOptions& options);
nlohmann::json BenchEval(const BenchOptions& options);
double PeakRssMb();

}  // namespace bench
