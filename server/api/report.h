// The CI artifact of a run (GET /runs/{id}/report), its exports (CSV/JSON) and run comparisons:
// pure functions of what the store holds.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/status.h"
#include "server/api/job_spec.h"
#include "server/store/run_store.h"

namespace server {

nlohmann::json RunJson(const RunRecord& run);
// The compact form of a run for listings, as JSON text: everything but the config, with the
// stored summary spliced in as it is (no parse, no re-dump: the list is the API's hot path).
std::string RunListItemJson(const RunRecord& run);
// {"run", "config", "summary", "eval": [rows], "thresholds": [{rule, observed, bound, pass}],
//  "pass": true|false|null (null: no thresholds)}.
engine::StatusOr<nlohmann::json> BuildReport(RunStore* store, int64_t run_id);
// The report's "eval": the stored Table II rows of a run, one per (agent, n_obs); none for a run
// that has none (a training, a flight, an evaluation still running its first agent).
std::vector<nlohmann::json> EvalTableRows(RunStore* store, int64_t run_id);
// Judges one rule against the eval rows (exposed for tests).
nlohmann::json JudgeThreshold(const Threshold& rule, const std::vector<nlohmann::json>& rows);
// CSV of a run: eval rows for evaluations, episodes for training and flights.
engine::StatusOr<std::string> ExportCsv(RunStore* store, int64_t run_id);
engine::StatusOr<nlohmann::json> ExportJson(RunStore* store, int64_t run_id);
engine::StatusOr<nlohmann::json> Compare(RunStore* store, const std::vector<int64_t>& run_ids);

}  // namespace server
