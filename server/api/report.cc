#include "server/api/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "engine/rl/evaluator.h"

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
  if (v.is_number_float()) {
    // As JavaScript's String(number) writes it, so the API's CSV and the dashboard's are the
    // same bytes: integral values without ".0", exponents without leading zeros (1e-7).
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 1e21) {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%.0f", d);
      return std::string(buf) == "-0" ? "0" : buf;
    }
    std::string text = v.dump();
    const size_t e = text.find('e');
    if (e != std::string::npos) {
      size_t digits = e + 1;
      if (digits < text.size() && (text[digits] == '-' || text[digits] == '+')) ++digits;
      size_t zeros = digits;
      while (zeros + 1 < text.size() && text[zeros] == '0') ++zeros;
      text.erase(digits, zeros - digits);
    }
    return text;
  }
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

// Table II as flat CSV: one column per number, intervals as _lo / _hi, the blocked / free splits
// flattened. The dashboard's "Download CSV" writes the same layout (web/js/table2.js).
std::string EvalTableCsv(const RunRecord& run, std::vector<json> rows) {
  const std::vector<std::string> order = engine::Table2AgentNames(true, true);
  const auto rank = [&](const json& r) {
    const auto it = std::find(order.begin(), order.end(), r.value("agent", ""));
    return std::make_pair(it - order.begin(), r.value("n_obs", 0));
  };
  std::stable_sort(rows.begin(), rows.end(),
                   [&](const json& a, const json& b) { return rank(a) < rank(b); });
  std::ostringstream out;
  out << "run_id,run_name,agent,n_obs,episodes,return_mean,return_sd,return_ci_lo,return_ci_hi,"
         "success_rate,success_ci_lo,success_ci_hi,collision_rate,collision_ci_lo,"
         "collision_ci_hi,timeout_rate,timeout_ci_lo,timeout_ci_hi,nav_time_s,successes,detours,"
         "detour_share,unseen_collisions,line_blocked_episodes,line_blocked_successes,"
         "line_blocked_success_rate,line_blocked_collision_rate,line_free_episodes,"
         "line_free_successes,line_free_success_rate,line_free_collision_rate\n";
  const auto field = [](const json& r, const char* key) {
    return r.contains(key) ? r[key] : json();
  };
  const auto pair = [](const json& r, const char* key, int i) {
    return r.contains(key) && r[key].is_array() && r[key].size() == 2 ? r[key][i] : json();
  };
  for (const json& r : rows) {
    std::vector<json> cells = {run.id,
                               run.name,
                               field(r, "agent"),
                               field(r, "n_obs"),
                               field(r, "episodes"),
                               field(r, "return_mean"),
                               field(r, "return_sd")};
    // mean +- 1.96 SE, as the dashboard shows it.
    const json mean = field(r, "return_mean"), sd = field(r, "return_sd"), n = field(r, "episodes");
    if (mean.is_number() && sd.is_number() && n.is_number() && n.get<double>() > 0) {
      const double half = 1.96 * sd.get<double>() / std::sqrt(n.get<double>());
      cells.push_back(mean.get<double>() - half);
      cells.push_back(mean.get<double>() + half);
    } else {
      cells.push_back(json());
      cells.push_back(json());
    }
    for (const char* rate : {"success", "collision", "timeout"}) {
      const std::string ci = std::string(rate) + "_ci";
      cells.push_back(field(r, (std::string(rate) + "_rate").c_str()));
      cells.push_back(pair(r, ci.c_str(), 0));
      cells.push_back(pair(r, ci.c_str(), 1));
    }
    for (const char* key :
         {"nav_time_s", "successes", "detours", "detour_share", "unseen_collisions"})
      cells.push_back(field(r, key));
    for (const char* split : {"line_blocked", "line_free"}) {
      const json b = field(r, split);
      for (const char* key : {"episodes", "successes", "success_rate", "collision_rate"})
        cells.push_back(b.is_object() ? field(b, key) : json());
    }
    for (size_t i = 0; i < cells.size(); ++i) out << (i ? "," : "") << CsvCell(cells[i]);
    out << "\n";
  }
  return out.str();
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
  j["tags"] = run.tags;
  j["note"] = run.note;
  return j;
}

namespace {

// What the runs list groups by: the model a run flies or evaluates ("" for a training, which
// makes its own) and its seed, read from the stored config.
void AddModelAndSeed(const std::string& config_json, json* item) {
  const json config = ParseOr(config_json, json::object());
  std::string model;
  json models = json::array();  // each as the config gives it (a run id or a file), for filters
  for (const char* key : {"model", "iqn", "dqn"}) {
    if (!config.contains(key)) continue;
    const json& v = config[key];
    const std::string ref = v.is_string() ? v.get<std::string>() : "run " + v.dump();
    model += (model.empty() ? "" : " + ") + ref;
    models.push_back(v);
  }
  (*item)["model"] = model;
  (*item)["models"] = models;
  (*item)["seed"] = config.contains("seed") && config["seed"].is_number_integer() ? config["seed"]
                                                                                  : json(nullptr);
}

}  // namespace

std::string RunListItemJson(const RunRecord& run) {
  json j = {{"id", run.id},         {"kind", run.kind},         {"name", run.name},
            {"status", run.status}, {"progress", run.progress}, {"created_at", run.created_at}};
  j["outcome"] = run.outcome.empty() ? json(nullptr) : json(run.outcome);
  j["error"] = run.error.empty() ? json(nullptr) : json(run.error);
  j["started_at"] = run.started_at.empty() ? json(nullptr) : json(run.started_at);
  j["finished_at"] = run.finished_at.empty() ? json(nullptr) : json(run.finished_at);
  j["tags"] = run.tags;
  j["note"] = run.note;
  AddModelAndSeed(run.config_json, &j);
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

std::vector<json> EvalTableRows(RunStore* store, int64_t run_id) {
  engine::StatusOr<std::vector<std::string>> rows = store->EvalRows(run_id);
  return rows.ok() ? Rows(*rows) : std::vector<json>{};
}

engine::StatusOr<json> BuildReport(RunStore* store, int64_t run_id) {
  engine::StatusOr<RunRecord> run = store->GetRun(run_id);
  if (!run.ok()) return run.status();
  json report = {{"run", RunJson(*run)}};
  const std::vector<json> eval = EvalTableRows(store, run_id);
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
    return EvalTableCsv(*run, Rows(*rows));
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
