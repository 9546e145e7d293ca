// The reproduction report of the paper's Table II: from the JSON reports of `artiqn eval --json
// --with-episodes` (one per training seed, same suite), markdown tables of our numbers beside
// the paper's, per seed and aggregated (mean over seeds with a Student-t 95% interval), the
// paired comparison of ART-IQN against every other agent on the same environments (pooled over
// seeds), and the reproduction's success targets for ART-IQN marked met or not.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/status.h"

namespace report {

struct Table2Input {
  std::vector<nlohmann::json> seed_reports;  // artiqn eval --json --with-episodes, one per seed
  std::vector<std::string> seed_labels;      // e.g. "seed 1"; same size
};

// Fails (field "eval") when the reports are not of one suite or lack their episodes.
engine::StatusOr<std::string> RenderTable2Markdown(const Table2Input& input);

}  // namespace report
