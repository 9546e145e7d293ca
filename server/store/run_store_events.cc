// RunStore's event side: AppendEvents and the tables it feeds (episodes, metrics, trajectories,
// eval_rows), and their readers. Runs, jobs, checkpoints and models are in run_store.cc.
#include <algorithm>
#include <cstdint>
#include <limits>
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

// The members of a JSON object text, read without building a DOM (the hot path of ingest):
// scalars keep their value, nested objects and arrays only their kind (they are still checked,
// then skipped). A repeated key keeps its first place and its last value, as in nlohmann::json.
// Reused from event to event to keep its allocations.
class TopLevel {
 public:
  enum class Kind { kNull, kBool, kInteger, kUnsigned, kFloat, kString, kArray, kObject };
  struct Member {
    std::string key;
    Kind kind = Kind::kNull;
    int64_t integer = 0;          // kInteger
    uint64_t unsigned_value = 0;  // kUnsigned
    double number = 0.0;          // kInteger, kUnsigned, kFloat
    std::string text;             // kString
  };

  // Reads `text`. Null on success, else what is wrong with it.
  const char* Parse(const std::string& text) {
    size_ = 0;
    Reader reader(this);
    if (!json::sax_parse(text, &reader)) {
      return reader.not_object() ? "must be a JSON object" : "is not valid JSON";
    }
    return nullptr;
  }
  const Member* Find(const char* key) const {
    for (size_t i = 0; i < size_; ++i) {
      if (members_[i].key == key) return &members_[i];
    }
    return nullptr;
  }
  size_t size() const { return size_; }
  const Member& operator[](size_t i) const { return members_[i]; }

 private:
  // Depth 0 is outside the text, 1 inside the top-level object, more inside its members.
  class Reader : public nlohmann::json_sax<json> {
   public:
    explicit Reader(TopLevel* out) : out_(out) {}
    bool null() override { return Add(Kind::kNull, nullptr); }
    bool boolean(bool /*val*/) override { return Add(Kind::kBool, nullptr); }
    bool number_integer(number_integer_t val) override {
      Member* m = nullptr;
      if (!Add(Kind::kInteger, &m)) return false;
      if (m != nullptr) {
        m->integer = val;
        m->number = static_cast<double>(val);
      }
      return true;
    }
    bool number_unsigned(number_unsigned_t val) override {
      Member* m = nullptr;
      if (!Add(Kind::kUnsigned, &m)) return false;
      if (m != nullptr) {
        m->unsigned_value = val;
        m->number = static_cast<double>(val);
      }
      return true;
    }
    bool number_float(number_float_t val, const string_t& /*text*/) override {
      Member* m = nullptr;
      if (!Add(Kind::kFloat, &m)) return false;
      if (m != nullptr) m->number = val;
      return true;
    }
    bool string(string_t& val) override {
      Member* m = nullptr;
      if (!Add(Kind::kString, &m)) return false;
      if (m != nullptr) m->text.swap(val);
      return true;
    }
    bool binary(binary_t& /*val*/) override { return Add(Kind::kNull, nullptr); }
    bool start_object(std::size_t /*elements*/) override {
      if (depth_ > 0 && !Add(Kind::kObject, nullptr)) return false;
      ++depth_;
      return true;
    }
    bool key(string_t& val) override {
      if (depth_ == 1) key_.swap(val);
      return true;
    }
    bool end_object() override {
      --depth_;
      return true;
    }
    bool start_array(std::size_t /*elements*/) override {
      if (!Add(Kind::kArray, nullptr)) return false;
      ++depth_;
      return true;
    }
    bool end_array() override {
      --depth_;
      return true;
    }
    bool parse_error(std::size_t /*position*/, const std::string& /*last_token*/,
                     const nlohmann::detail::exception& /*ex*/) override {
      return false;
    }
    bool not_object() const { return not_object_; }

   private:
    // Records a value: a member of the top-level object (*member set when member is not null),
    // or nothing for values nested deeper. False for a value at depth 0: not an object.
    bool Add(Kind kind, Member** member) {
      if (depth_ == 0) {
        not_object_ = true;
        return false;
      }
      if (depth_ != 1) return true;
      Member* m = nullptr;
      for (size_t i = 0; i < out_->size_ && m == nullptr; ++i) {  // a repeated key: replaced
        if (out_->members_[i].key == key_) m = &out_->members_[i];
      }
      if (m == nullptr) {
        if (out_->size_ == out_->members_.size()) out_->members_.emplace_back();
        m = &out_->members_[out_->size_++];
        m->key.swap(key_);
      }
      m->kind = kind;
      if (member != nullptr) *member = m;
      return true;
    }

    TopLevel* out_;
    int depth_ = 0;
    bool not_object_ = false;
    std::string key_;
  };

  std::vector<Member> members_;
  size_t size_ = 0;
};

// Typed fields of one event's data. The first problem is kept as an InvalidArgument that names
// events[i].data.<field>; later reads return NULL.
class EventFields {
 public:
  EventFields(const TopLevel& data, size_t index) : data_(data), index_(index) {}

  // A number (missing or null: NULL, or an error when required).
  DbValue Number(const char* key, bool required) {
    const TopLevel::Member* m = Find(key, required);
    if (m == nullptr) return nullptr;
    if (!IsNumber(*m)) return Fail(key, "must be a number");
    return m->number;
  }
  DbValue Integer(const char* key, bool required) {
    const TopLevel::Member* m = Find(key, required);
    if (m == nullptr) return nullptr;
    if (m->kind == TopLevel::Kind::kInteger) return m->integer;
    if (m->kind != TopLevel::Kind::kUnsigned) return Fail(key, "must be an integer");
    if (m->unsigned_value > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
      return Fail(key, "is out of range");
    }
    return static_cast<int64_t>(m->unsigned_value);
  }
  DbValue Text(const char* key, bool required) {
    const TopLevel::Member* m = Find(key, required);
    if (m == nullptr) return nullptr;
    if (m->kind != TopLevel::Kind::kString) return Fail(key, "must be a string");
    if (required && m->text.empty()) return Fail(key, "must not be empty");
    return m->text;
  }
  void Require(bool condition, const char* key, const char* message) {
    if (!condition) Fail(key, message);
  }
  const Status& status() const { return status_; }

  static bool IsNumber(const TopLevel::Member& m) {
    return m.kind == TopLevel::Kind::kInteger || m.kind == TopLevel::Kind::kUnsigned ||
           m.kind == TopLevel::Kind::kFloat;
  }

 private:
  const TopLevel::Member* Find(const char* key, bool required) {
    const TopLevel::Member* m = data_.Find(key);
    if (m == nullptr || m->kind == TopLevel::Kind::kNull) {
      if (required) Fail(key, "is required");
      return nullptr;
    }
    return m;
  }
  DbValue Fail(const char* key, const char* message) {
    if (status_.ok()) {
      status_ =
          Status::InvalidArgument("events[" + std::to_string(index_) + "].data." + key, message);
    }
    return nullptr;
  }

  const TopLevel& data_;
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

// A training (or flight) "episode": idx is the job's episode number; numeric fields become
// metric points at step = episode. Metric steps only ever come with their episode row, so an
// episode above the run's highest idx has no rows to replace.
Status StoreTrainEpisode(Db* tx, int64_t run_id, size_t index, const TopLevel& data,
                         const std::string& text, Batch* batch) {
  EventFields f(data, index);
  DbValue episode = f.Integer("episode", true);
  DbValue agent = f.Text("agent", false);
  if (IsNull(agent)) agent = std::string();
  DbValue n_obs = f.Integer("n_obs", false);
  DbValue ret = f.Number("return", false);
  DbValue outcome = f.Text("outcome", false);
  DbValue steps = f.Integer("steps", false);
  DbValue nav_time_s = f.Number("nav_time_s", false);
  DbValue mean_alpha = f.Number("mean_alpha", false);
  ENGINE_RETURN_IF_ERROR(f.status());
  const int64_t step = AsInt(episode);
  StatusOr<int64_t> max_idx = MaxEpisodeIdx(tx, run_id, batch);
  if (!max_idx.ok()) return max_idx.status();
  if (step > *max_idx) {  // new: its rows wait for multi-row statements
    batch->max_idx = step;
    ENGINE_RETURN_IF_ERROR(batch->episodes.Add(tx, episode, agent, n_obs, episode, ret, outcome,
                                               steps, nav_time_s, mean_alpha, text));
    for (size_t i = 0; i < data.size(); ++i) {
      const TopLevel::Member& m = data[i];
      if (!EventFields::IsNumber(m) || m.key == "episode") continue;
      ENGINE_RETURN_IF_ERROR(batch->metrics.Add(tx, m.key, step, m.number));
    }
    return Status::Ok();
  }
  {  // a resumed job's repeat: replaced row by row, after the pending new rows
    ENGINE_RETURN_IF_ERROR(batch->FlushEpisodes(tx));
    ENGINE_RETURN_IF_ERROR(tx->Run(kReplaceEpisode, {run_id, episode, agent, n_obs, episode, ret,
                                                     outcome, steps, nav_time_s, mean_alpha, text})
                               .status());
    std::vector<DbValue> point = {run_id, std::string(), step, 0.0};
    for (size_t i = 0; i < data.size(); ++i) {
      const TopLevel::Member& m = data[i];
      if (!EventFields::IsNumber(m) || m.key == "episode") continue;
      point[1] = m.key;
      point[3] = m.number;
      ENGINE_RETURN_IF_ERROR(tx->Run(kReplaceMetric, point).status());
    }
    return Status::Ok();
  }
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
Status StoreEvalEpisode(Db* tx, int64_t run_id, size_t index, const TopLevel& data,
                        const std::string& text, Batch* batch) {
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
  params[1] = *idx;
  return tx->Run(fresh ? kInsertEpisode : kReplaceEpisode, params).status();
}

// A "trajectory" ({"episode", "steps": [...]}, plus "agent" and "n_obs" in evaluations): stored
// under the episode's idx. An evaluation trajectory needs its eval_episode stored first.
Status StoreTrajectory(Db* tx, int64_t run_id, size_t index, const TopLevel& data,
                       const std::string& text, Batch* batch) {
  EventFields f(data, index);
  DbValue episode = f.Integer("episode", true);
  const TopLevel::Member* steps = data.Find("steps");
  f.Require(steps != nullptr && steps->kind == TopLevel::Kind::kArray, "steps", "must be an array");
  const bool eval = data.Find("agent") != nullptr;
  DbValue agent = eval ? f.Text("agent", true) : DbValue(nullptr);
  DbValue n_obs = eval ? f.Integer("n_obs", true) : DbValue(nullptr);
  ENGINE_RETURN_IF_ERROR(f.status());
  DbValue key = episode;
  if (eval) {
    ENGINE_RETURN_IF_ERROR(batch->FlushEpisodes(tx));  // the lookup reads episodes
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
Status StoreEvalRow(Db* tx, int64_t run_id, size_t index, const TopLevel& data,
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

// A training's "heldout" check: its flat rates (success_nN, collision_nN, timeout_nN) become
// metrics "heldout_<key>" at step = the episode after which it ran, beside the training curves.
// Replaced, not added: a resumed job repeats the checks after its checkpoint.
Status StoreHeldout(Db* tx, int64_t run_id, size_t index, const TopLevel& data) {
  EventFields f(data, index);
  DbValue episode = f.Integer("episode", true);
  ENGINE_RETURN_IF_ERROR(f.status());
  std::vector<DbValue> point = {run_id, std::string(), AsInt(episode), 0.0};
  for (size_t i = 0; i < data.size(); ++i) {
    const TopLevel::Member& m = data[i];
    const bool rate = m.key.rfind("success_n", 0) == 0 || m.key.rfind("collision_n", 0) == 0 ||
                      m.key.rfind("timeout_n", 0) == 0;
    if (!rate || !EventFields::IsNumber(m)) continue;
    point[1] = "heldout_" + m.key;
    point[3] = m.number;
    ENGINE_RETURN_IF_ERROR(tx->Run(kReplaceMetric, point).status());
  }
  return Status::Ok();
}

enum class EventKind { kPlain, kEpisode, kEvalEpisode, kTrajectory, kEvalRow, kHeldout };

EventKind KindOf(const std::string& type) {
  if (type == "episode") return EventKind::kEpisode;
  if (type == "eval_episode") return EventKind::kEvalEpisode;
  if (type == "trajectory") return EventKind::kTrajectory;
  if (type == "eval_row") return EventKind::kEvalRow;
  if (type == "heldout") return EventKind::kHeldout;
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
    Batch batch(run_id);
    TopLevel data;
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
        const char* problem = data.Parse(e.data_json);
        if (problem != nullptr) return Status::InvalidArgument(where("data"), problem);
      }
      ENGINE_RETURN_IF_ERROR(
          batch.events.Add(tx, e.seq, e.type, e.t > 0.0 ? e.t : now, e.data_json));
      if (kind == EventKind::kPlain) {
        // Stored in events only.
      } else if (kind == EventKind::kEpisode) {
        ENGINE_RETURN_IF_ERROR(StoreTrainEpisode(tx, run_id, i, data, e.data_json, &batch));
      } else if (kind == EventKind::kEvalEpisode) {
        ENGINE_RETURN_IF_ERROR(StoreEvalEpisode(tx, run_id, i, data, e.data_json, &batch));
      } else if (kind == EventKind::kTrajectory) {
        ENGINE_RETURN_IF_ERROR(StoreTrajectory(tx, run_id, i, data, e.data_json, &batch));
      } else if (kind == EventKind::kHeldout) {
        ENGINE_RETURN_IF_ERROR(StoreHeldout(tx, run_id, i, data));
      } else {
        ENGINE_RETURN_IF_ERROR(StoreEvalRow(tx, run_id, i, data, e.data_json));
      }
      last_seq = e.seq;
    }
    return batch.Flush(tx);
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
