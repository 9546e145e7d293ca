// RunStore's event side: AppendEvents and the tables it feeds (episodes, metrics, trajectories,
// eval_rows), and their readers. Runs, jobs, checkpoints and models are in run_store.cc.
#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/store/run_store.h"
#include "server/store/run_store_internal.h"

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

DbValue Column(const std::optional<int64_t>& v) { return v ? DbValue(*v) : DbValue(nullptr); }
DbValue Column(const std::optional<double>& v) { return v ? DbValue(*v) : DbValue(nullptr); }
DbValue Column(const std::optional<std::string>& v) { return v ? DbValue(*v) : DbValue(nullptr); }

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

// Plain INSERT where nothing can be replaced (the common case), INSERT OR REPLACE where a resumed
// job may repeat an episode.
constexpr const char* kInsertEpisode =
    "INSERT INTO episodes (run_id, idx, agent, n_obs, episode, ret, outcome, steps, "
    "nav_time_s, mean_alpha, data) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)";
constexpr const char* kReplaceEpisode =
    "INSERT OR REPLACE INTO episodes (run_id, idx, agent, n_obs, episode, ret, outcome, steps, "
    "nav_time_s, mean_alpha, data) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)";
constexpr const char* kReplaceMetric =
    "INSERT OR REPLACE INTO metrics (run_id, key, step, value) VALUES (?1, ?2, ?3, ?4)";

// New rows waiting for a multi-row INSERT into one table: after the shared ?1 (the run id) come
// `columns` values per row, `per_statement` rows at most per statement (each row count is its
// own cached statement). SQLite's cost per statement dominates small rows, so this is the main
// lever of ingest speed. OR FAIL, not the default ABORT: the batch's transaction undoes
// everything on an error anyway, and without ABORT's statement journal a many-row statement
// costs less per row, not more (with foreign-key checks off: see Db::BulkTransaction).
class PendingRows {
 public:
  PendingRows(const char* insert_head, size_t columns, size_t per_statement, int64_t run_id)
      : head_(insert_head), columns_(columns), per_statement_(per_statement), params_{run_id} {}

  template <class... Values>
  Status Add(Db* tx, Values&&... values) {
    static_assert(sizeof...(Values) > 0);
    (params_.emplace_back(std::forward<Values>(values)), ...);
    if (params_.size() >= 1 + columns_ * per_statement_) return Flush(tx);
    return Status::Ok();
  }
  Status Flush(Db* tx) {
    if (params_.size() == 1) return Status::Ok();
    std::string sql = head_;
    for (size_t p = 2; p < params_.size(); p += columns_) {
      sql += p > 2 ? ", (?1" : "(?1";
      for (size_t c = 0; c < columns_; ++c) sql += ", ?" + std::to_string(p + c);
      sql += ")";
    }
    StatusOr<int64_t> inserted = tx->Run(sql, params_);
    params_.resize(1);
    return inserted.status();
  }

 private:
  const char* head_;
  size_t columns_, per_statement_;
  std::vector<DbValue> params_;
};

// What one AppendEvents batch carries from event to event. Nothing in a batch reads the events
// table or new metric points, so those rows may trail the events they come from; new training
// episodes wait too, until something reads or replaces episodes (FlushEpisodes).
struct Batch {
  explicit Batch(int64_t run_id)
      : events("INSERT OR FAIL INTO events (run_id, seq, type, t, data) VALUES ", 4, 16, run_id),
        episodes(
            "INSERT OR FAIL INTO episodes (run_id, idx, agent, n_obs, episode, ret, outcome, "
            "steps, nav_time_s, mean_alpha, data) VALUES ",
            10, 16, run_id),
        metrics("INSERT OR FAIL INTO metrics (run_id, key, step, value) VALUES ", 3, 32, run_id) {}
  Status FlushEpisodes(Db* tx) {
    ENGINE_RETURN_IF_ERROR(episodes.Flush(tx));
    return metrics.Flush(tx);
  }
  Status Flush(Db* tx) {
    ENGINE_RETURN_IF_ERROR(events.Flush(tx));
    return FlushEpisodes(tx);
  }

  int64_t max_idx = -1;  // the highest episodes idx of the run (pending included); -1: not read
  PendingRows events;
  PendingRows episodes;  // new training episodes only
  PendingRows metrics;   // new points only
};

StatusOr<int64_t> MaxEpisodeIdx(Db* tx, int64_t run_id, Batch* batch) {
  if (batch->max_idx < 0) {
    StatusOr<std::vector<DbRow>> rows =
        tx->Query("SELECT COALESCE(MAX(idx), 0) FROM episodes WHERE run_id = ?1", {run_id});
    if (!rows.ok()) return rows.status();
    batch->max_idx = AsInt(rows->at(0)[0]);
  }
  return batch->max_idx;
}

// A training (or flight) episode: idx is the job's episode number, its metric points at step =
// episode. Metric steps only ever come with their episode row, so an episode above the run's
// highest idx has no rows to replace.
Status StoreTrainEpisode(Db* tx, int64_t run_id, const TrainEpisodeRow& row,
                         const std::string& text, Batch* batch) {
  const EpisodeColumns& c = row.columns;
  const int64_t step = c.episode;
  StatusOr<int64_t> max_idx = MaxEpisodeIdx(tx, run_id, batch);
  if (!max_idx.ok()) return max_idx.status();
  if (step > *max_idx) {  // new: its rows wait for multi-row statements
    batch->max_idx = step;
    ENGINE_RETURN_IF_ERROR(batch->episodes.Add(
        tx, step, c.agent, Column(c.n_obs), step, Column(c.episode_return), Column(c.outcome),
        Column(c.steps), Column(c.nav_time_s), Column(c.mean_alpha), text));
    for (const MetricValue& m : row.metrics) {
      ENGINE_RETURN_IF_ERROR(batch->metrics.Add(tx, m.key, step, m.value));
    }
    return Status::Ok();
  }
  // A resumed job's repeat: replaced row by row, after the pending new rows.
  ENGINE_RETURN_IF_ERROR(batch->FlushEpisodes(tx));
  ENGINE_RETURN_IF_ERROR(
      tx->Run(kReplaceEpisode, {run_id, step, c.agent, Column(c.n_obs), step,
                                Column(c.episode_return), Column(c.outcome), Column(c.steps),
                                Column(c.nav_time_s), Column(c.mean_alpha), text})
          .status());
  std::vector<DbValue> point = {run_id, std::string(), step, 0.0};
  for (const MetricValue& m : row.metrics) {
    point[1] = m.key;
    point[3] = m.value;
    ENGINE_RETURN_IF_ERROR(tx->Run(kReplaceMetric, point).status());
  }
  return Status::Ok();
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

// An evaluation episode: idx is the next running index of the run (1-based), or the existing
// one when the same (agent, n_obs, episode) comes again (a resumed evaluation).
Status StoreEvalEpisode(Db* tx, int64_t run_id, const EvalEpisodeRow& row, const std::string& text,
                        Batch* batch) {
  const EpisodeColumns& c = row.columns;
  const DbValue agent = c.agent, n_obs = Column(c.n_obs), episode = c.episode;
  ENGINE_RETURN_IF_ERROR(batch->FlushEpisodes(tx));  // the lookup reads episodes
  StatusOr<DbValue> idx = EvalEpisodeIdx(tx, run_id, agent, n_obs, episode);
  if (!idx.ok()) return idx.status();
  const bool fresh = IsNull(*idx);
  if (fresh) {
    StatusOr<int64_t> max_idx = MaxEpisodeIdx(tx, run_id, batch);
    if (!max_idx.ok()) return max_idx.status();
    *idx = *max_idx + 1;
    batch->max_idx = *max_idx + 1;
  }
  return tx
      ->Run(fresh ? kInsertEpisode : kReplaceEpisode,
            {run_id, *idx, agent, n_obs, episode, Column(c.episode_return), Column(c.outcome),
             Column(c.steps), Column(c.nav_time_s), Column(c.mean_alpha), text})
      .status();
}

// A trajectory under its episode's idx. An evaluation trajectory needs its episode stored first.
Status StoreTrajectory(Db* tx, int64_t run_id, size_t index, const TrajectoryRow& row,
                       const std::string& text, Batch* batch) {
  DbValue key = row.episode;
  if (row.agent) {
    ENGINE_RETURN_IF_ERROR(batch->FlushEpisodes(tx));  // the lookup reads episodes
    StatusOr<DbValue> idx = EvalEpisodeIdx(tx, run_id, *row.agent, row.n_obs, row.episode);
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

// One row per (agent, n_obs); a repeat replaces the data and keeps the row's place.
Status StoreEvalRow(Db* tx, int64_t run_id, const EvalTableRow& row, const std::string& text) {
  return tx
      ->Run(
          "INSERT INTO eval_rows (run_id, agent, n_obs, ord, data) VALUES (?1, ?2, ?3, "
          "(SELECT COALESCE(MAX(ord), 0) + 1 FROM eval_rows WHERE run_id = ?1), ?4) "
          "ON CONFLICT (run_id, agent, n_obs) DO UPDATE SET data = excluded.data",
          {run_id, row.agent, row.n_obs, text})
      .status();
}

// Replaced, not added: a resumed job repeats its held-out checks after its checkpoint.
Status StoreMetricPoints(Db* tx, int64_t run_id, const MetricPointsRow& row) {
  std::vector<DbValue> point = {run_id, std::string(), row.step, 0.0};
  for (const MetricValue& m : row.values) {
    point[1] = m.key;
    point[3] = m.value;
    ENGINE_RETURN_IF_ERROR(tx->Run(kReplaceMetric, point).status());
  }
  return Status::Ok();
}

// The rows `row` adds beside the events table.
Status StoreRow(Db* tx, int64_t run_id, size_t index, const StoredEvent& e, Batch* batch) {
  if (const auto* r = std::get_if<TrainEpisodeRow>(&e.row))
    return StoreTrainEpisode(tx, run_id, *r, e.data_json, batch);
  if (const auto* r = std::get_if<EvalEpisodeRow>(&e.row))
    return StoreEvalEpisode(tx, run_id, *r, e.data_json, batch);
  if (const auto* r = std::get_if<TrajectoryRow>(&e.row))
    return StoreTrajectory(tx, run_id, index, *r, e.data_json, batch);
  if (const auto* r = std::get_if<EvalTableRow>(&e.row))
    return StoreEvalRow(tx, run_id, *r, e.data_json);
  if (const auto* r = std::get_if<MetricPointsRow>(&e.row))
    return StoreMetricPoints(tx, run_id, *r);
  return Status::Ok();
}

// The shape of a JSON object text. Its writer made it from a parsed document, so the store does
// not parse it again; this catches a caller that passes something else.
bool LooksLikeObject(const std::string& text) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  const size_t last = text.find_last_not_of(" \t\r\n");
  return first != std::string::npos && text[first] == '{' && text[last] == '}';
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
    Batch batch(run_id);
    std::map<int64_t, int64_t> lines_taken;  // remote job -> its lines, once these are stored
    for (size_t i = 0; i < events.size(); ++i) {
      const StoredEvent& e = events[i];
      auto where = [i](const char* field) { return "events[" + std::to_string(i) + "]." + field; };
      if (e.seq <= last_seq) {
        return Status::InvalidArgument(where("seq"),
                                       "must be greater than " + std::to_string(last_seq));
      }
      if (e.type.empty()) return Status::InvalidArgument(where("type"), "must not be empty");
      if (!LooksLikeObject(e.data_json)) {
        return Status::InvalidArgument(where("data"), "must be a JSON object");
      }
      ENGINE_RETURN_IF_ERROR(
          batch.events.Add(tx, e.seq, e.type, e.t > 0.0 ? e.t : now, e.data_json));
      ENGINE_RETURN_IF_ERROR(StoreRow(tx, run_id, i, e, &batch));
      last_seq = e.seq;
      if (e.job_id > 0) lines_taken[e.job_id] = std::max(lines_taken[e.job_id], e.job_lines);
    }
    ENGINE_RETURN_IF_ERROR(batch.Flush(tx));
    for (const auto& [job_id, lines] : lines_taken) {
      StatusOr<int64_t> counted =
          tx->Run("UPDATE jobs SET lines_received = MAX(lines_received, ?2) WHERE id = ?1",
                  {job_id, lines});
      if (!counted.ok()) return counted.status();
    }
    return Status::Ok();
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
