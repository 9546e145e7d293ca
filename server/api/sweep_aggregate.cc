#include "server/api/sweep_aggregate.h"

#include <algorithm>
#include <map>
#include <utility>

#include "engine/rl/eval_stats.h"
#include "engine/rl/evaluator.h"

namespace server {
namespace {

using nlohmann::json;

// Table II's figures first, in the order its columns read; any other numeric field of a row
// follows alphabetically, so a field the evaluator gains later is aggregated too.
const std::vector<std::string>& EvalMetricOrder() {
  static const std::vector<std::string> order = {
      "success_rate", "collision_rate", "timeout_rate", "return_mean",
      "return_sd",    "nav_time_s",     "nav_time_sd",  "episodes",
      "successes",    "detours",        "detour_share", "unseen_collisions"};
  return order;
}

// The numbers of one metric across the succeeded runs of a cell.
json Stat(const std::vector<double>& values) {
  json out = {
      {"n", values.size()}, {"mean", nullptr}, {"sd", nullptr}, {"lo", nullptr}, {"hi", nullptr}};
  if (values.empty()) return out;
  const engine::SeedMean m = engine::MeanOverSeeds(values);
  out["mean"] = m.mean;
  // MeanOverSeeds gives [mean, mean] for one seed; a single run has no interval to show.
  if (m.n >= 2) {
    out["sd"] = m.sd;
    out["lo"] = m.lo;
    out["hi"] = m.hi;
  }
  return out;
}

void AddNumber(const json& object, const std::string& key, std::vector<double>* values) {
  if (!object.is_object()) return;
  const auto it = object.find(key);
  if (it != object.end() && it->is_number()) values->push_back(it->get<double>());
}

// The metrics of the train cell whose succeeded runs' summaries these are.
json TrainMetrics(const std::vector<const AggregatePoint*>& runs) {
  json metrics = json::object();
  for (const std::string& name : TrainAggregateMetrics()) {
    std::vector<double> values;
    for (const AggregatePoint* p : runs) AddNumber(p->summary, name, &values);
    metrics[name] = Stat(values);
  }
  return metrics;
}

// Every numeric field of the rows but n_obs (a key of the row, not a figure), in display order.
std::vector<std::string> EvalMetricNames(const std::vector<AggregatePoint>& points) {
  std::vector<std::string> found;
  for (const AggregatePoint& p : points)
    for (const json& row : p.eval_rows)
      if (row.is_object())
        for (const auto& [key, value] : row.items())
          if (value.is_number() && key != "n_obs" &&
              std::find(found.begin(), found.end(), key) == found.end())
            found.push_back(key);
  std::vector<std::string> names;
  for (const std::string& key : EvalMetricOrder())
    if (std::find(found.begin(), found.end(), key) != found.end()) names.push_back(key);
  std::sort(found.begin(), found.end());
  for (const std::string& key : found)
    if (std::find(names.begin(), names.end(), key) == names.end()) names.push_back(key);
  return names;
}

// One row per (agent, n_obs) of the cell's runs, in Table II's order: its agents as the
// evaluator lists them (any other after them), each by n_obs.
json EvalCellRows(const std::vector<const AggregatePoint*>& runs,
                  const std::vector<std::string>& metric_names) {
  std::vector<std::pair<std::string, json>> keys;  // (agent, n_obs)
  for (const AggregatePoint* p : runs)
    for (const json& row : p->eval_rows) {
      if (!row.is_object()) continue;
      std::pair<std::string, json> key = {row.value("agent", ""), row.value("n_obs", json())};
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(std::move(key));
    }
  const std::vector<std::string> order = engine::Table2AgentNames(true, true);
  const auto rank = [&order](const std::pair<std::string, json>& key) {
    return std::make_pair(std::find(order.begin(), order.end(), key.first) - order.begin(),
                          key.second.is_number() ? key.second.get<double>() : 0.0);
  };
  std::stable_sort(keys.begin(), keys.end(),
                   [&rank](const auto& a, const auto& b) { return rank(a) < rank(b); });
  json rows = json::array();
  for (const auto& [agent, n_obs] : keys) {
    json metrics = json::object();
    for (const std::string& name : metric_names) {
      std::vector<double> values;
      for (const AggregatePoint* p : runs)
        for (const json& row : p->eval_rows)
          if (row.is_object() && row.value("agent", "") == agent &&
              row.value("n_obs", json()) == n_obs)
            AddNumber(row, name, &values);
      metrics[name] = Stat(values);
    }
    rows.push_back({{"agent", agent}, {"n_obs", n_obs}, {"metrics", metrics}});
  }
  return rows;
}

}  // namespace

json SweepAggregate(const std::string& kind, const json& grid,
                    const std::vector<AggregatePoint>& points) {
  json axes = json::array();
  bool has_seed = false;
  if (grid.is_object())
    for (const auto& [key, values] : grid.items()) {
      if (key == kSeedAxis)
        has_seed = true;
      else
        axes.push_back(key);
    }

  // Cells keyed by their values on the axes (the seed taken out), in first-seen order.
  std::vector<json> cell_values;
  std::vector<std::vector<const AggregatePoint*>> cell_points;
  for (const AggregatePoint& p : points) {
    json values = p.values.is_object() ? p.values : json::object();
    values.erase(kSeedAxis);
    const auto it = std::find(cell_values.begin(), cell_values.end(), values);
    if (it == cell_values.end()) {
      cell_values.push_back(std::move(values));
      cell_points.push_back({&p});
    } else {
      cell_points[it - cell_values.begin()].push_back(&p);
    }
  }

  const bool eval = kind == "eval";
  const std::vector<std::string> metric_names =
      eval ? EvalMetricNames(points) : TrainAggregateMetrics();
  json cells = json::array();
  for (size_t c = 0; c < cell_values.size(); ++c) {
    json run_ids = json::array(), succeeded_ids = json::array();
    std::vector<const AggregatePoint*> succeeded;
    for (const AggregatePoint* p : cell_points[c]) {
      if (p->run_id) run_ids.push_back(*p->run_id);
      if (p->run_id && p->status == "succeeded") {
        succeeded.push_back(p);
        succeeded_ids.push_back(*p->run_id);
      }
    }
    json cell = {{"values", cell_values[c]},
                 {"run_ids", run_ids},
                 {"succeeded_run_ids", succeeded_ids},
                 {"n", succeeded.size()},
                 {"not_succeeded", cell_points[c].size() - succeeded.size()}};
    if (eval)
      cell["rows"] = EvalCellRows(succeeded, metric_names);
    else
      cell["metrics"] = TrainMetrics(succeeded);
    cells.push_back(std::move(cell));
  }
  return {{"axes", axes},
          {"seed_axis", has_seed ? json(kSeedAxis) : json(nullptr)},
          {"metrics", metric_names},
          {"cells", cells}};
}

}  // namespace server
