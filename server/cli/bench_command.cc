// artiqn bench: the engine's hot paths with in-run baselines (bench/bench.h).
#include <iostream>
#include <memory>

#include "bench/bench.h"
#include "cli/commands.h"

namespace cli {

void AddBenchCommand(CLI::App* app, int* exit_code) {
  auto options = std::make_shared<bench::BenchOptions>();
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = app->add_subcommand("bench", "Benchmark env, decision, learning step, loops");
  cmd->add_flag("--json", *json, "print one JSON object");
  cmd->add_flag("--quick", options->quick, "short runs (noisier figures)");
  cmd->add_option("--only", options->only, "env | sgemm | decide | learn | train | eval")
      ->check(CLI::IsMember({"env", "sgemm", "decide", "learn", "train", "eval"}));
  cmd->add_option("--train-frames", options->train_frames, "frames timed by the training bench")
      ->check(CLI::Range(500, 1000000));
  cmd->callback([options, json, exit_code] {
    options->progress = [](const std::string& line) { std::cerr << line << "\n"; };
    const nlohmann::json result = bench::RunBenchmarks(*options);
    std::cout << (*json ? result.dump() : result.dump(2)) << "\n";
    *exit_code = kExitOk;
  });
}

}  // namespace cli
