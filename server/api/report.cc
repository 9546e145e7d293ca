#include "api/report.h"

#include <sstream>

namespace server {
namespace {

using nlohmann::json;

json ParseOr(const std::string& text, json fallback) {
  json j = json::parse(text, nullptr, false);
  return j.is_discarded() ? fallback : j;
}

std::string CsvCell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) {
    std::string s = v.get<std::string>();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string out = "\"";
    for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
  }
  if (v.is_array() || v.is_object()) return CsvCell(json(v.dump()));
  return v.dump();
}

std::string ToCsv(const std::vector<json>& rows) {
  std::vector<std::string> columns;
  for (const json& r : rows)
    for (const auto& [k, v] : r.items())
      if (std::find(columns.begin(), columns.end(), k) == columns.end()) columns.push_back(k);
  std::ostringstream out;
  for (size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << "\n";
  for (const json& r : rows) {
    for (size_t i = 0; i < columns.size(); ++i)
      out << (i ? "," : "") << (r.contains(columns[i]) ? CsvCell(r[columns[i]]) : "");
    out << "\n";
  }
  return out.str();
}

std::vector<json> Rows(const std::vector<std::string>& texts) {
  std::vector<json> out;
  for (const std::string& t : texts) out.push_back(ParseOr(t, json::object()));
  return out;
}

}  // namespace

json RunJson(const RunRecord& run) {
  json j = {{"id", run.id},
            {"kind", run.kind},
            {"name", run.name},
            {"status", run.status},
            {"progress", run.progress},
            {"config", ParseOr(run.config_json, json::object())},
            {"summary", ParseOr(run.summary_json, json::object())},
            {"created_at", run.created_at}};
  j["outcome"] = run.outcome.empty() ? json(nullptr) : json(run.outcome);
  j["error"] = run.error.empty() ? json(nullptr) : json(run.error);
  j["exit_code"] = run.exit_code ? json(*run.exit_code) : json(nullptr);
  j["started_at"] = run.started_at.empty() ? json(nullptr) : json(run.started_at);
  j["finished_at"] = run.finished_at.empty() ? json(nullptr) : json(run.finished_at);
  j["parent_run"] = run.parent_run ? json(*run.parent_run) : json(nullptr);
  return j;
}

std::string RunListItemJson(const RunRecord& run) {
  json j = {{"id", run.id},         {"kind", run.kind},         {"name", run.name},
            {"status", run.status}, {"progress", run.progress}, {"created_at", run.created_at}};
  j["outcome"] = run.outcome.empty() ? json(nullptr) : json(run.outcome);
  j["error"] = run.error.empty() ? json(nullptr) : json(run.error);
  j["started_at"] = run.started_at.empty() ? json(nullptr) : json(run.started_at);
  j["finished_at"] = run.finished_at.empty() ? json(nullptr) : json(run.finished_at);
  std::string out = j.dump();
  out.pop_back();  // reopen the object for the summary
  out += ",\"summary\":";
  out += run.summary_json.empty() ? "{}" : run.summary_json;
  out += '}';
  return out;
}

json JudgeThreshold(const Threshold& rule, const std::vector<json>& rows) {
  json out = {{"agent", rule.agent},
              {"n_obs", rule.n_obs},
              {"metric", rule.metric},
              {rule.is_min ? "min" : "max", rule.value}};
  for (const json& row : rows) {
    if (row.value("agent", "") != rule.agent || row.value("n_obs", -1) != rule.n_obs) continue;
    out["observed"] = row.contains(rule.metric) ? row[rule.metric] : json(nullptr);
    // Rates are judged on their 95% Wilson interval: a min on its lower end, a max on its upper.
    json bound = out["observed"];
    const std::string ci_key = rule.metric.substr(0, rule.metric.find('_')) + "_ci";
    if (rule.metric != "return_mean" && row.contains(ci_key) && row[ci_key].is_array())
      bound = row[ci_key][rule.is_min ? 0 : 1];
    out["judged_on"] = bound;
    out["pass"] = bound.is_number() && (rule.is_min ? bound.get<double>() >= rule.value
                                                    : bound.get<double>() <= rule.value);
    return out;
  }
  out["observed"] = nullptr;
  out["judged_on"] = nullptr;
  out["pass"] = false;
  out["reason"] = "no such row in the evaluation";
  return out;
}

engine::StatusOr<json> BuildReport(RunStore* store, int64_t run_id) {
  engine::StatusOr<RunRecord> run = store->GetRun(run_id);
  if (!run.ok()) return run.status();
  json report = {{"run", RunJson(*run)}};
  engine::StatusOr<std::vector<std::string>> rows = store->EvalRows(run_id);
  std::vector<json> eval = rows.ok() ? Rows(*rows) : std::vector<json>{};
  report["eval"] = eval;
  const json config = ParseOr(run->config_json, json::object());
  engine::StatusOr<std::vector<Threshold>> rules = ParseThresholds(config);
  json judged = json::array();
  bool pass = run->status == "succeeded";
  if (rules.ok()) {
    for (const Threshold& t : *rules) {
      judged.push_back(JudgeThreshold(t, eval));
      pass = pass && judged.back()["pass"].get<bool>();
    }
  }
  report["thresholds"] = judged;
  report["pass"] =
      judged.empty() ? json(run->status == "succeeded" ? json(nullptr) : json(false)) : json(pass);
  if (run->kind == "train") {
    engine::StatusOr<std::vector<std::string>> eps = store->Episodes(run_id, 100000, 0);
    if (eps.ok()) {
      const std::vector<json> e = Rows(*eps);
      int successes = 0;
      const size_t tail = std::min<size_t>(100, e.size());
      for (size_t i = e.size() - tail; i < e.size(); ++i)
        successes += e[i].value("outcome", "") == "goal" ? 1 : 0;
      report["training"] = {{"episodes", e.size()},
                            {"success_rate_last_100", tail ? double(successes) / tail : 0.0}};
    }
  }
  return report;
}

engine::StatusOr<std::string> ExportCsv(RunStore* store, int64_t run_id) {
  engine::StatusOr<RunRecord> run = store->GetRun(run_id);
  if (!run.ok()) return run.status();
  if (run->kind == "eval") {
    engine::StatusOr<std::vector<std::string>> rows = store->EvalRows(run_id);
    if (!rows.ok()) return rows.status();
    return ToCsv(Rows(*rows));
  }
  engine::StatusOr<std::vector<std::string>> eps = store->Episodes(run_id, 1000000, 0);
  if (!eps.ok()) return eps.status();
  return ToCsv(Rows(*eps));
}

engine::StatusOr<json> ExportJson(RunStore* store, int64_t run_id) {
  engine::StatusOr<RunRecord> run = store->GetRun(run_id);
  if (!run.ok()) return run.status();
  engine::StatusOr<std::vector<std::string>> eps = store->Episodes(run_id, 1000000, 0);
  engine::StatusOr<std::vector<std::string>> rows = store->EvalRows(run_id);
  return json{{"run", RunJson(*run)},
              {"episodes", eps.ok() ? Rows(*eps) : std::vector<json>{}},
              {"eval", rows.ok() ? Rows(*rows) : std::vector<json>{}}};
}

engine::StatusOr<json> Compare(RunStore* store, const std::vector<int64_t>& run_ids) {
  json runs = json::array();
  for (int64_t id : run_ids) {
    engine::StatusOr<RunRecord> run = store->GetRun(id);
    if (!run.ok()) return engine::Status::NotFound("run " + std::to_string(id) + " does not exist");
    json entry = RunJson(*run);
    engine::StatusOr<std::vector<std::string>> rows = store->EvalRows(id);
    entry["eval"] = rows.ok() ? Rows(*rows) : std::vector<json>{};
    engine::StatusOr<std::vector<MetricPoint>> ret = store->Metrics(id, "return", -1, 500);
    json curve = json::array();
    if (ret.ok())
      for (const MetricPoint& p : *ret) curve.push_back({p.step, p.value});
    entry["return_curve"] = curve;
    runs.push_back(entry);
  }
  return json{{"runs", runs}};
}

}  // namespace server
