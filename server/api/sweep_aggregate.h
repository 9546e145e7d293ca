// The aggregate table of a sweep (the "aggregate" of GET /api/v1/sweeps/{id}): its points
// grouped into cells by their values on every grid axis but "seed", and per cell each metric's
// mean over the seeds that succeeded with its Student-t 95% interval. A pure function of what the
// store holds, handed in as plain structs, so it is tested on hand-computed numbers.
//
//   {"axes": ["far_start"],            grid keys the cells differ by ("seed" left out)
//    "seed_axis": "seed" | null,       the key pooled inside a cell, null when the grid has none
//    "metrics": ["success_rate", ...], the metric names, in the order a table shows them
//    "cells": [{"values": {"far_start": true}, "run_ids": [3, 4], "succeeded_run_ids": [3],
//               "n": 1, "not_succeeded": 1,
//               train: "metrics": {"success_rate": Stat, ...}
//               eval:  "rows": [{"agent": "ART-IQN", "n_obs": 6, "metrics": {name: Stat}}]}]}
//   (eval rows in Table II's order: its agents as the evaluator lists them, each by n_obs)
//   Stat = {"n", "mean", "sd", "lo", "hi"}: n the succeeded runs that report the metric; mean
//   null when n = 0; sd, lo and hi null when n < 2 (one seed has no interval).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace server {

// The grid key a cell pools over: its runs differ only by seed.
inline constexpr const char* kSeedAxis = "seed";

// A training's figures in the aggregate: the last episode event's, from the run's summary.
inline const std::vector<std::string>& TrainAggregateMetrics() {
  static const std::vector<std::string> names = {"success_rate", "return", "frames_per_s"};
  return names;
}

// One point of the sweep as the store has it.
struct AggregatePoint {
  nlohmann::json values = nlohmann::json::object();   // its grid values by key
  std::optional<int64_t> run_id;                      // none once its run was deleted
  std::string status;                                 // the run's ("deleted" without one)
  nlohmann::json summary = nlohmann::json::object();  // train: the run's summary
  std::vector<nlohmann::json> eval_rows;              // eval: the run's Table II rows
};

// kind: "train" or "eval"; grid: the sweep's grid ({key: [values]}); points in grid order.
// Cells come in the order of their first point. Only succeeded runs count; a metric a run does
// not report as a number (null, absent) is left out of that metric's n.
nlohmann::json SweepAggregate(const std::string& kind, const nlohmann::json& grid,
                              const std::vector<AggregatePoint>& points);

}  // namespace server
