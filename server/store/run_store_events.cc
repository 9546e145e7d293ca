// RunStore's event side: AppendEvents and the tables it feeds (episodes, metrics, trajectories,
// eval_rows), and their readers. Runs, jobs, checkpoints and models are in run_store.cc.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "store/run_store.h"
#include "store/run_store_internal.h"

namespace server {

using engine::Status;
using engine::StatusOr;
using nlohmann::json;
using store_internal::Clamp;
using store_internal::EventsFromRows;
using store_internal::RequireRun;
using store_internal::UnixNow;

namespace {

json JsonOf(const DbValue& v) {
  switch (v.index()) {
    case 1:
      return std::get<int64_t>(v);
    case 2:
      return std::get<double>(v);
    case 3:
      return std::get<std::string>(v);
    default:
      return nullptr;
  }
}

// Typed fields of one event's data. The first problem is kept as an InvalidArgument that names
// events[i].data.<field>; later reads return NULL.
class EventFields {
 public:
  EventFields(const json& data, size_t index) : data_(data), index_(index) {}

  // A number (missing or null: NULL, or an error when required).
  DbValue Number(const char* key, bool required) {
    const json* v = Find(key, required);
    if (v == nullptr) return nullptr;
    if (!v->is_number()) return Fail(key, "must be a number");
    return v->get<double>();
  }
  DbValue Integer(const char* key, bool required) {
    const json* v = Find(key, required);
    if (v == nullptr) return nullptr;
    if (v->is_number_unsigned()) {
      if (v->get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
        return Fail(key, "is out of range");
      }
      return static_cast<int64_t>(v->get<uint64_t>());
    }
    if (!v->is_number_integer()) return Fail(key, "must be an integer");
    return v->get<int64_t>();
  }
  DbValue Text(const char* key, bool required) {
    const json* v = Find(key, required);
    if (v == nullptr) return nullptr;
    if (!v->is_string()) return Fail(key, "must be a string");
    if (required && v->get_ref<const std::string&>().empty()) return Fail(key, "must not be empty");
    return v->get<std::string>();
  }
  void Require(bool condition, const char* key, const char* message) {
    if (!condition) Fail(key, message);
  }
  const Status& status() const { return status_; }

 private:
  const json* Find(const char* key, bool required) {
    auto it = data_.find(key);
    if (it == data_.end() || it->is_null()) {
      if (required) Fail(key, "is required");
      return nullptr;
    }
    return &*it;
  }
  DbValue Fail(const char* key, const char* message) {
    if (status_.ok()) {
      status_ =
          Status::InvalidArgument("events[" + std::to_string(index_) + "].data." + key, message);
    }
    return nullptr;
  }

  const json& data_;
  size_t index_;
  Status status_;
};

// Keeps <= max_points of `points` (sorted by step): per bucket its first, min and max points in
// step order, plus the series' last point, so spikes and the newest value survive.
std::vector<MetricPoint> Decimate(const std::vector<MetricPoint>& points, int max_points) {
  const size_t n = points.size();
  if (n <= static_cast<size_t>(max_points)) return points;
  std::vector<MetricPoint> out;
  auto keep = [&out, &points](size_t i) {
    if (out.empty() || out.back().step != points[i].step) out.push_back(points[i]);
  };
  if (max_points < 4) {  // too few for buckets: the first (if room), the min and the max
    size_t lo = 0, hi = 0;
    for (size_t i = 1; i < n; ++i) {
      if (points[i].value < points[lo].value) lo = i;
      if (points[i].value > points[hi].value) hi = i;
    }
    std::vector<size_t> picks = {lo, hi};
    if (max_points == 3) picks.push_back(0);
    std::sort(picks.begin(), picks.end());
    for (size_t i : picks) keep(i);
    return out;
  }
  const size_t buckets = static_cast<size_t>(max_points - 1) / 3;  // 3 per bucket + the last
  const size_t size = (n + buckets - 1) / buckets;
  out.reserve(static_cast<size_t>(max_points));
  for (size_t begin = 0; begin < n; begin += size) {
    const size_t end = std::min(n, begin + size);
    size_t lo = begin, hi = begin;
    for (size_t i = begin + 1; i < end; ++i) {
      if (points[i].value < points[lo].value) lo = i;
      if (points[i].value > points[hi].value) hi = i;
    }
    keep(begin);
    keep(std::min(lo, hi));
    keep(std::max(lo, hi));
  }
  keep(n - 1);
  return out;
}

}  // namespace

namespace {

// Plain INSERT where nothing can be replaced (the common case, and much cheaper than REPLACE on
// these WITHOUT ROWID tables), INSERT OR REPLACE where a resumed job may repeat an episode.
constexpr const char* kInsertEpisode =
    "INSERT INTO episodes (run_id, idx, agent, n_obs, episode, ret, outcome, steps, "
    "nav_time_s, mean_alpha, data) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)";
constexpr const char* kReplaceEpisode =
    "INSERT OR REPLACE INTO episodes (run_id, idx, agent, n_obs, episode, ret, outcome, steps, "
    "nav_time_s, mean_alpha, data) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)";
constexpr const char* kReplaceMetric =
    "INSERT OR REPLACE INTO metrics (run_id, key, step, value) VALUES (?1, ?2, ?3, ?4)";

// Rows per multi-row metrics INSERT (each count is its own cached statement).
constexpr size_t kMetricsPerStatement = 32;

// What one AppendEvents batch knows about its run's episodes, to spare a query per event.
struct EpisodeCursor {
  int64_t max_idx = -1;  // the highest episodes idx of the run; -1: not read yet
};

StatusOr<int64_t> MaxEpisodeIdx(Db* tx, int64_t run_id, EpisodeCursor* cursor) {
  if (cursor->max_idx < 0) {
    StatusOr<std::vector<DbRow>> rows =
        tx->Query("SELECT COALESCE(MAX(idx), 0) FROM episodes WHERE run_id = ?1", {run_id});
    if (!rows.ok()) return rows.status();
    cursor->max_idx = AsInt(rows->at(0)[0]);
  }
  return cursor->max_idx;
}

// A training (or flight) "episode": idx is the job's episode number; numeric fields become
// metric points at step = episode. Metric steps only ever come with their episode row, so an
// episode above the run's highest idx has no rows to replace.
Status StoreTrainEpisode(Db* tx, int64_t run_id, size_t index, const json& data,
                         const std::string& text, EpisodeCursor* cursor) {
  EventFields f(data, index);
  DbValue episode = f.Integer("episode", true);
  DbValue agent = f.Text("agent", false);
  std::vector<DbValue> params = {run_id,
                                 episode,
                                 IsNull(agent) ? DbValue(std::string()) : agent,
                                 f.Integer("n_obs", false),
                                 episode,
                                 f.Number("return", false),
                                 f.Text("outcome", false),
                                 f.Integer("steps", false),
                                 f.Number("nav_time_s", false),
                                 f.Number("mean_alpha", false),
                                 text};
  ENGINE_RETURN_IF_ERROR(f.status());
  const int64_t step = AsInt(episode);
  StatusOr<int64_t> max_idx = MaxEpisodeIdx(tx, run_id, cursor);
  if (!max_idx.ok()) return max_idx.status();
  const bool fresh = step > *max_idx;
  StatusOr<int64_t> inserted = tx->Run(fresh ? kInsertEpisode : kReplaceEpisode, params);
  if (!inserted.ok()) return inserted.status();
  cursor->max_idx = std::max(cursor->max_idx, step);
  if (!fresh) {  // a resumed job's repeat: row by row, replacing
    std::vector<DbValue> point = {run_id, std::string(), step, 0.0};
    for (auto it = data.begin(); it != data.end(); ++it) {
      if (!it.value().is_number() || it.key() == "episode") continue;
      point[1] = it.key();
      point[3] = it.value().get<double>();
      ENGINE_RETURN_IF_ERROR(tx->Run(kReplaceMetric, point).status());
    }
    return Status::Ok();
  }
  // New points: one multi-row INSERT per event (SQLite's per-statement cost dominates small rows).
  // OR FAIL instead of the default ABORT: the batch's transaction undoes everything on an error
  // anyway, and without ABORT's statement journal a many-row statement is cheaper, not dearer.
  std::vector<DbValue> points = {run_id, step};
  std::string sql;
  auto flush = [&]() -> Status {
    if (points.size() == 2) return Status::Ok();
    sql = "INSERT OR FAIL INTO metrics (run_id, key, step, value) VALUES ";
    for (size_t p = 3; p <= points.size(); p += 2) {
      if (p > 3) sql += ", ";
      sql += "(?1, ?" + std::to_string(p) + ", ?2, ?" + std::to_string(p + 1) + ")";
    }
    StatusOr<int64_t> rows = tx->Run(sql, points);
    points.resize(2);
    return rows.status();
  };
  for (auto it = data.begin(); it != data.end(); ++it) {
    if (!it.value().is_number() || it.key() == "episode") continue;
    points.push_back(it.key());
    points.push_back(it.value().get<double>());
    if (points.size() >= 2 + 2 * kMetricsPerStatement) ENGINE_RETURN_IF_ERROR(flush());
  }
  return flush();
}

// The idx of the evaluation episode (agent, n_obs, episode), or NULL when not stored.
StatusOr<DbValue> EvalEpisodeIdx(Db* tx, int64_t run_id, const DbValue& agent, const DbValue& n_obs,
                                 const DbValue& episode) {
  StatusOr<std::vector<DbRow>> rows = tx->Query(
      "SELECT idx FROM episodes WHERE run_id = ?1 AND agent = ?2 AND n_obs = ?3 AND episode = ?4",
      {run_id, agent, n_obs, episode});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return DbValue(nullptr);
  return rows->front()[0];
}

// An "eval_episode": idx is the next running index of the run (1-based), or the existing one
// when the same (agent, n_obs, episode) comes again (a resumed evaluation).
Status StoreEvalEpisode(Db* tx, int64_t run_id, size_t index, const json& data,
                        const std::string& text, EpisodeCursor* cursor) {
  EventFields f(data, index);
  DbValue agent = f.Text("agent", true);
  DbValue n_obs = f.Integer("n_obs", true);
  DbValue episode = f.Integer("episode", true);
  std::vector<DbValue> params = {run_id,
                                 nullptr,  // idx, below
                                 agent,
                                 n_obs,
                                 episode,
                                 f.Number("return", false),
                                 f.Text("outcome", false),
                                 f.Integer("steps", false),
                                 f.Number("nav_time_s", false),
                                 f.Number("mean_alpha", false),
                                 text};
  ENGINE_RETURN_IF_ERROR(f.status());
  StatusOr<DbValue> idx = EvalEpisodeIdx(tx, run_id, agent, n_obs, episode);
  if (!idx.ok()) return idx.status();
  const bool fresh = IsNull(*idx);
  if (fresh) {
    StatusOr<int64_t> max_idx = MaxEpisodeIdx(tx, run_id, cursor);
    if (!max_idx.ok()) return max_idx.status();
    *idx = *max_idx + 1;
    cursor->max_idx = *max_idx + 1;
  }
  params[1] = *idx;
  return tx->Run(fresh ? kInsertEpisode : kReplaceEpisode, params).status();
}

// A "trajectory" ({"episode", "steps": [...]}, plus "agent" and "n_obs" in evaluations): stored
// under the episode's idx. An evaluation trajectory needs its eval_episode stored first.
Status StoreTrajectory(Db* tx, int64_t run_id, size_t index, const json& data,
                       const std::string& text) {
  EventFields f(data, index);
  DbValue episode = f.Integer("episode", true);
  f.Require(data.contains("steps") && data["steps"].is_array(), "steps", "must be an array");
  const bool eval = data.contains("agent");
  DbValue agent = eval ? f.Text("agent", true) : DbValue(nullptr);
  DbValue n_obs = eval ? f.Integer("n_obs", true) : DbValue(nullptr);
  ENGINE_RETURN_IF_ERROR(f.status());
  DbValue key = episode;
  if (eval) {
    StatusOr<DbValue> idx = EvalEpisodeIdx(tx, run_id, agent, n_obs, episode);
    if (!idx.ok()) return idx.status();
    if (IsNull(*idx)) {
      return Status::InvalidArgument("events[" + std::to_string(index) + "].data.episode",
                                     "no eval_episode stored for this agent, n_obs and episode");
    }
    key = *idx;
  }
  return tx
      ->Run("INSERT OR REPLACE INTO trajectories (run_id, episode, data) VALUES (?1, ?2, ?3)",
            {run_id, key, text})
      .status();
}

// An "eval_row" ({"agent", "n_obs", ...}): one row per (agent, n_obs); a repeat replaces the
// data and keeps the row's place.
Status StoreEvalRow(Db* tx, int64_t run_id, size_t index, const json& data,
                    const std::string& text) {
  EventFields f(data, index);
  DbValue agent = f.Text("agent", true);
  DbValue n_obs = f.Integer("n_obs", true);
  ENGINE_RETURN_IF_ERROR(f.status());
  return tx
      ->Run(
          "INSERT INTO eval_rows (run_id, agent, n_obs, ord, data) VALUES (?1, ?2, ?3, "
          "(SELECT COALESCE(MAX(ord), 0) + 1 FROM eval_rows WHERE run_id = ?1), ?4) "
          "ON CONFLICT (run_id, agent, n_obs) DO UPDATE SET data = excluded.data",
          {run_id, agent, n_obs, text})
      .status();
}

// Event rows waiting for one multi-row INSERT (see the metrics insert for OR FAIL). Nothing in a
// batch reads the events table, so the rows may trail the tables derived from them.
class EventRows {
 public:
  static constexpr size_t kPerStatement = 16;
  explicit EventRows(int64_t run_id) : params_{run_id} {}
  void Add(int64_t seq, const std::string& type, double t, const std::string& data) {
    params_.push_back(seq);
    params_.push_back(type);
    params_.push_back(t);
    params_.push_back(data);
  }
  bool full() const { return params_.size() >= 1 + 4 * kPerStatement; }
  Status Flush(Db* tx) {
    if (params_.size() == 1) return Status::Ok();
    std::string sql = "INSERT OR FAIL INTO events (run_id, seq, type, t, data) VALUES ";
    for (size_t p = 2; p < params_.size(); p += 4) {
      if (p > 2) sql += ", ";
      sql += "(?1, ?" + std::to_string(p) + ", ?" + std::to_string(p + 1) + ", ?" +
             std::to_string(p + 2) + ", ?" + std::to_string(p + 3) + ")";
    }
    StatusOr<int64_t> inserted = tx->Run(sql, params_);
    params_.resize(1);
    return inserted.status();
  }

 private:
  std::vector<DbValue> params_;  // run_id, then (seq, type, t, data) per row
};

enum class EventKind { kPlain, kEpisode, kEvalEpisode, kTrajectory, kEvalRow };

EventKind KindOf(const std::string& type) {
  if (type == "episode") return EventKind::kEpisode;
  if (type == "eval_episode") return EventKind::kEvalEpisode;
  if (type == "trajectory") return EventKind::kTrajectory;
  if (type == "eval_row") return EventKind::kEvalRow;
  return EventKind::kPlain;
}

// Why `text` is not a JSON object, or null when it is.
const char* JsonObjectProblem(const std::string& text) {
  if (!json::accept(text)) return "is not valid JSON";
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || text[first] != '{') return "must be a JSON object";
  return nullptr;
}

}  // namespace

Status RunStore::AppendEvents(int64_t run_id, const std::vector<StoredEvent>& events) {
  if (events.empty()) return Status::Ok();
  // Foreign keys are not checked row by row: the run is checked once, inside the transaction.
  return db_->BulkTransaction([&](Db* tx) -> Status {
    StatusOr<int64_t> last = LastEventSeq(run_id);  // NotFound for an unknown run
    if (!last.ok()) return last.status();
    int64_t last_seq = *last;
    const double now = UnixNow();
    EpisodeCursor cursor;
    EventRows rows(run_id);
    json data;
    for (size_t i = 0; i < events.size(); ++i) {
      const StoredEvent& e = events[i];
      auto where = [i](const char* field) { return "events[" + std::to_string(i) + "]." + field; };
      if (e.seq <= last_seq) {
        return Status::InvalidArgument(where("seq"),
                                       "must be greater than " + std::to_string(last_seq));
      }
      if (e.type.empty()) return Status::InvalidArgument(where("type"), "must not be empty");
      const EventKind kind = KindOf(e.type);
      if (kind == EventKind::kPlain) {
        // Only checked, not built: the cheap path for telemetry and log events.
        const char* problem = JsonObjectProblem(e.data_json);
        if (problem != nullptr) return Status::InvalidArgument(where("data"), problem);
      } else {
        data = json::parse(e.data_json, nullptr, /*allow_exceptions=*/false);
        if (!data.is_object()) {
          return Status::InvalidArgument(
              where("data"), data.is_discarded() ? "is not valid JSON" : "must be a JSON object");
        }
      }
      rows.Add(e.seq, e.type, e.t > 0.0 ? e.t : now, e.data_json);
      if (rows.full()) ENGINE_RETURN_IF_ERROR(rows.Flush(tx));
      if (kind == EventKind::kPlain) {
        // Stored in events only.
      } else if (kind == EventKind::kEpisode) {
        ENGINE_RETURN_IF_ERROR(StoreTrainEpisode(tx, run_id, i, data, e.data_json, &cursor));
      } else if (kind == EventKind::kEvalEpisode) {
        ENGINE_RETURN_IF_ERROR(StoreEvalEpisode(tx, run_id, i, data, e.data_json, &cursor));
      } else if (kind == EventKind::kTrajectory) {
        ENGINE_RETURN_IF_ERROR(StoreTrajectory(tx, run_id, i, data, e.data_json));
      } else {
        ENGINE_RETURN_IF_ERROR(StoreEvalRow(tx, run_id, i, data, e.data_json));
      }
      last_seq = e.seq;
    }
    return rows.Flush(tx);
  });
}

StatusOr<int64_t> RunStore::LastEventSeq(int64_t run_id) {
  // One statement: NULL when the run does not exist, 0 when it has no events.
  StatusOr<std::vector<DbRow>> rows = db_->Query(
      "SELECT (SELECT COALESCE(MAX(seq), 0) FROM events WHERE run_id = ?1) FROM runs "
      "WHERE id = ?1",
      {run_id});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return Status::NotFound("run " + std::to_string(run_id) + " not found");
  return AsInt(rows->front()[0]);
}

StatusOr<std::vector<StoredEvent>> RunStore::EventsSince(int64_t run_id, int64_t since_seq,
                                                         int limit) {
  ENGINE_RETURN_IF_ERROR(RequireRun(db_, run_id));
  StatusOr<std::vector<DbRow>> rows = db_->Query(
      "SELECT seq, type, t, data FROM events WHERE run_id = ?1 AND seq > ?2 ORDER BY seq "
      "LIMIT ?3",
      {run_id, since_seq, int64_t{Clamp(limit, 1, 10000)}});
  if (!rows.ok()) return rows.status();
  return EventsFromRows(*rows);
}

StatusOr<std::vector<MetricPoint>> RunStore::Metrics(int64_t run_id, const std::string& key,
                                                     int64_t since, int max_points) {
  ENGINE_RETURN_IF_ERROR(RequireRun(db_, run_id));
  StatusOr<std::vector<DbRow>> rows = db_->Query(
      "SELECT step, value FROM metrics WHERE run_id = ?1 AND key = ?2 AND step > ?3 AND "
      "value IS NOT NULL ORDER BY step",
      {run_id, key, since});
  if (!rows.ok()) return rows.status();
  std::vector<MetricPoint> points;
  points.reserve(rows->size());
  for (const DbRow& r : *rows) points.push_back({AsInt(r[0]), AsDouble(r[1])});
  return Decimate(points, Clamp(max_points, 2, 100000));
}

StatusOr<std::vector<std::string>> RunStore::MetricKeys(int64_t run_id) {
  ENGINE_RETURN_IF_ERROR(RequireRun(db_, run_id));
  // A skip scan over the (run_id, key, step) key: one index seek per distinct key instead of a
  // walk over every point.
  StatusOr<std::vector<DbRow>> rows = db_->Query(
      "WITH RECURSIVE k(key) AS ("
      "SELECT MIN(key) FROM metrics WHERE run_id = ?1 UNION ALL "
      "SELECT (SELECT MIN(key) FROM metrics WHERE run_id = ?1 AND key > k.key) FROM k "
      "WHERE k.key IS NOT NULL) "
      "SELECT key FROM k WHERE key IS NOT NULL",
      {run_id});
  if (!rows.ok()) return rows.status();
  std::vector<std::string> keys;
  for (const DbRow& r : *rows) keys.push_back(AsText(r[0]));
  return keys;
}

StatusOr<std::vector<std::string>> RunStore::Episodes(int64_t run_id, int limit, int offset) {
  ENGINE_RETURN_IF_ERROR(RequireRun(db_, run_id));
  StatusOr<std::vector<DbRow>> rows = db_->Query(
      "SELECT idx, agent, n_obs, ret, outcome, steps, nav_time_s, mean_alpha, data FROM episodes "
      "WHERE run_id = ?1 ORDER BY idx LIMIT ?2 OFFSET ?3",
      {run_id, int64_t{Clamp(limit, 1, 10000)}, int64_t{std::max(offset, 0)}});
  if (!rows.ok()) return rows.status();
  static const char* const kNames[] = {"idx",     "agent", "n_obs",      "return",
                                       "outcome", "steps", "nav_time_s", "mean_alpha"};
  std::vector<std::string> out;
  out.reserve(rows->size());
  for (const DbRow& r : *rows) {
    json episode = json::parse(AsText(r[8]), nullptr, /*allow_exceptions=*/false);
    if (!episode.is_object()) episode = json::object();
    for (size_t c = 0; c < 8; ++c) episode[kNames[c]] = JsonOf(r[c]);  // the columns win
    out.push_back(episode.dump());
  }
  return out;
}

StatusOr<std::string> RunStore::Trajectory(int64_t run_id, int64_t episode) {
  StatusOr<std::vector<DbRow>> rows = db_->Query(
      "SELECT data FROM trajectories WHERE run_id = ?1 AND episode = ?2", {run_id, episode});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) {
    return Status::NotFound("no trajectory for episode " + std::to_string(episode) + " of run " +
                            std::to_string(run_id));
  }
  return AsText(rows->front()[0]);
}

StatusOr<std::vector<std::string>> RunStore::EvalRows(int64_t run_id) {
  ENGINE_RETURN_IF_ERROR(RequireRun(db_, run_id));
  StatusOr<std::vector<DbRow>> rows = db_->Query(
      "SELECT data FROM (SELECT data, n_obs, MIN(ord) OVER (PARTITION BY agent) AS agent_ord "
      "FROM eval_rows WHERE run_id = ?1) ORDER BY agent_ord, n_obs",
      {run_id});
  if (!rows.ok()) return rows.status();
  std::vector<std::string> out;
  for (const DbRow& r : *rows) out.push_back(AsText(r[0]));
  return out;
}

}  // namespace server
