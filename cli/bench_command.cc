// artiqn bench: the engine's hot paths with in-run baselines (bench/bench.h).
#include <iostream>
#include <memory>

#include "bench/bench.h"
#include "bench/flight_bench.h"
#include "bench/http_bench.h"
#include "bench/remote_bench.h"
#include "bench/store_bench.h"
#include "bench/ws_bench.h"
#include "cli/commands.h"

namespace cli {

void AddBenchCommand(CLI::App* app, int* exit_code) {
  auto options = std::make_shared<bench::BenchOptions>();
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = app->add_subcommand("bench", "Benchmark env, decision, learning step, loops");
  cmd->add_flag("--json", *json, "print one JSON object");
  cmd->add_flag("--quick", options->quick, "short runs (noisier figures)");
  cmd->add_option(
         "--only", options->only,
         "env | sgemm | decide | learn | train | eval | store | ws | flight | http (default: all)")
      ->check(CLI::IsMember({"env", "sgemm", "decide", "learn", "train", "eval", "store", "ws",
                             "flight", "http", "remote"}));
  cmd->add_option("--train-frames", options->train_frames, "frames timed by the training bench")
      ->check(CLI::Range(500, 1000000));
  cmd->callback([options, json, exit_code] {
    options->progress = [](const std::string& line) { std::cerr << line << "\n"; };
    nlohmann::json result = nlohmann::json::object();
    const bool engine_only = options->only != "store" && options->only != "ws" &&
                             options->only != "flight" && options->only != "http" &&
                             options->only != "remote";
    if (engine_only) result = bench::RunBenchmarks(*options);
    if (options->only.empty() || options->only == "store") {
      // Batched transactions (the server's ingest) against one transaction per event.
      const std::string db = "/tmp/artiqn-bench-ingest.db";
      std::string error;
      const int events = options->quick ? 20000 : 100000;
      const double batched = bench::BenchEventIngest(db, events, 500, "episode", "", &error);
      const double single = bench::BenchEventIngest(db, events / 20, 1, "episode", "", &error);
      // Plain events (flight frames, states, checkpoints) are one row each; training episodes
      // fan out into an episode row and 11 metric rows, so both are reported.
      const double plain = bench::BenchEventIngest(db, events, 500, "frame", "", &error);
      result["store_ingest_events_per_s"] = batched;
      result["store_ingest_plain_events_per_s"] = plain;
      result["store_ingest_unbatched_events_per_s"] = single;
      result["store_ingest_batching_speedup"] = single > 0 ? batched / single : 0.0;
      if (!error.empty()) result["store_error"] = error;
      options->progress("store: " + std::to_string(batched) + " events/s");
    }
    if (options->only.empty() || options->only == "ws") {
      result.update(bench::BenchWsFanout(100, 10.0, options->quick ? 3.0 : 10.0));
      options->progress("ws: done");
    }
    if (options->only.empty() || options->only == "flight") {
      result.update(bench::BenchFlightLoop(options->quick ? 50 : 200, 2));
      options->progress("flight: done");
    }
    if (options->only.empty() || options->only == "http") {
      // 256 idle keep-alive and 64 slowloris connections, a 2 s request-head deadline.
      result.update(bench::BenchHeldConnections(256, 64, 2.0));
      options->progress("http: done");
    }
    if (options->only.empty() || options->only == "remote") {
      // 20 Slurm jobs posting at once, as a 20-run sweep's relays do.
      result.update(bench::BenchRemoteIngest(20, options->quick ? 10 : 50, 50));
      options->progress("remote: done");
    }
    std::cout << (*json ? result.dump() : result.dump(2)) << "\n";
    *exit_code = kExitOk;
  });
}

}  // namespace cli
