#include "server/store/run_store.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <utility>

#include <nlohmann/json.hpp>

#include "engine/version.h"
#include "server/store/run_store_internal.h"

namespace server {

using engine::Status;
using engine::StatusOr;
using nlohmann::json;
using store_internal::Clamp;
using store_internal::EventsFromRows;
using store_internal::ParseObject;
using store_internal::RequireRun;
using store_internal::UnixNow;

namespace store_internal {

int Clamp(int value, int lo, int hi) { return std::min(std::max(value, lo), hi); }

double UnixNow() {
  using std::chrono::duration;
  return duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// `text` parsed as a JSON object, or InvalidArgument naming `field`.
Status ParseObject(const std::string& text, const std::string& field, json* out) {
  *out = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (out->is_discarded()) return Status::InvalidArgument(field, "is not valid JSON");
  if (!out->is_object()) return Status::InvalidArgument(field, "must be a JSON object");
  return Status::Ok();
}

Status RequireRun(Db* db, int64_t run_id) {
  StatusOr<std::vector<DbRow>> rows = db->Query("SELECT 1 FROM runs WHERE id = ?1", {run_id});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return Status::NotFound("run " + std::to_string(run_id) + " not found");
  return Status::Ok();
}

std::vector<StoredEvent> EventsFromRows(const std::vector<DbRow>& rows) {
  std::vector<StoredEvent> events;
  events.reserve(rows.size());
  for (const DbRow& r : rows) {
    events.push_back({AsInt(r[0]), AsText(r[1]), AsDouble(r[2]), AsText(r[3]), EventRow{}});
  }
  return events;
}

}  // namespace store_internal

namespace {

constexpr const char* kRunColumns =
    "id, kind, name, status, outcome, config_json, summary_json, error, exit_code, parent_run, "
    "build_rev, progress, created_at, started_at, finished_at, note, "
    "(SELECT group_concat(tag, char(10)) FROM run_tags WHERE run_tags.run_id = runs.id)";
constexpr const char* kJobColumns =
    "id, run_id, status, resume, pid, exit_code, error, created_at, started_at, finished_at, "
    "executor, external_id, lines_received";

bool OneOf(const std::string& value, std::initializer_list<const char*> allowed) {
  for (const char* a : allowed) {
    if (value == a) return true;
  }
  return false;
}

bool ValidKind(const std::string& kind) { return OneOf(kind, {"train", "eval", "flight"}); }
bool FinishedStatus(const std::string& status) {
  return OneOf(status, {"succeeded", "failed", "cancelled", "interrupted"});
}
bool ValidOutcome(const std::string& outcome) {
  return OneOf(outcome, {"reached", "landed", "collision", "timeout", "aborted"});
}

DbValue TextOrNull(const std::string& text) {
  if (text.empty()) return nullptr;
  return text;
}

DbValue OptionalInt(const std::optional<int64_t>& v) {
  if (!v) return nullptr;
  return *v;
}

std::optional<int64_t> IntOrNone(const DbValue& v) {
  if (IsNull(v)) return std::nullopt;
  return AsInt(v);
}

RunRecord RunFromRow(const DbRow& r) {
  RunRecord run;
  run.id = AsInt(r[0]);
  run.kind = AsText(r[1]);
  run.name = AsText(r[2]);
  run.status = AsText(r[3]);
  run.outcome = AsText(r[4]);
  run.config_json = AsText(r[5]);
  run.summary_json = AsText(r[6]);
  run.error = AsText(r[7]);
  run.exit_code = IntOrNone(r[8]);
  run.parent_run = IntOrNone(r[9]);
  run.build_rev = AsText(r[10]);
  run.progress = AsDouble(r[11]);
  run.created_at = AsText(r[12]);
  run.started_at = AsText(r[13]);
  run.finished_at = AsText(r[14]);
  run.note = AsText(r[15]);
  // Tags never hold a newline (ValidateRunAnnotation), so it separates them safely.
  const std::string tags = AsText(r[16]);
  for (size_t start = 0; start < tags.size();) {
    const size_t end = std::min(tags.find('\n', start), tags.size());
    run.tags.push_back(tags.substr(start, end - start));
    start = end + 1;
  }
  std::sort(run.tags.begin(), run.tags.end());
  return run;
}

JobRecord JobFromRow(const DbRow& r) {
  JobRecord job;
  job.id = AsInt(r[0]);
  job.run_id = AsInt(r[1]);
  job.status = AsText(r[2]);
  job.resume = AsInt(r[3]) != 0;
  job.pid = IntOrNone(r[4]);
  job.exit_code = IntOrNone(r[5]);
  job.error = AsText(r[6]);
  job.created_at = AsText(r[7]);
  job.started_at = AsText(r[8]);
  job.finished_at = AsText(r[9]);
  job.executor = AsText(r[10]);
  job.external_id = AsText(r[11]);
  job.lines_received = AsInt(r[12]);
  return job;
}

// "a\%b" for "a%b": the text matched literally inside LIKE ... ESCAPE '\'.
std::string LikeLiteral(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 2);
  for (char c : text) {
    if (c == '\\' || c == '%' || c == '_') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

std::string NowIso8601() {
  using std::chrono::duration_cast;
  const auto since_epoch = std::chrono::system_clock::now().time_since_epoch();
  const int64_t ms = duration_cast<std::chrono::milliseconds>(since_epoch).count();
  const std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm utc{};
  gmtime_r(&secs, &utc);
  char text[64];  // room for any int the format could see
  std::snprintf(text, sizeof(text), "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(ms % 1000));
  return text;
}

// ---------------------------------------------------------------------------------------------
// Runs and jobs

StatusOr<std::pair<int64_t, int64_t>> RunStore::CreateRun(const std::string& kind,
                                                          const std::string& name,
                                                          const std::string& config_json,
                                                          std::optional<int64_t> parent_run) {
  const VersionBump bump{&version_};
  if (!ValidKind(kind)) return Status::InvalidArgument("kind", "must be train, eval or flight");
  json config;
  ENGINE_RETURN_IF_ERROR(ParseObject(config_json, "config_json", &config));
  std::pair<int64_t, int64_t> ids;
  Status status = db_->Transaction([&](Db* tx) -> Status {
    if (parent_run) ENGINE_RETURN_IF_ERROR(RequireRun(tx, *parent_run));
    const std::string now = NowIso8601();
    StatusOr<std::vector<DbRow>> run = tx->Query(
        "INSERT INTO runs (kind, name, status, config_json, parent_run, build_rev, created_at) "
        "VALUES (?1, ?2, 'queued', ?3, ?4, ?5, ?6) RETURNING id",
        {kind, name, config_json, OptionalInt(parent_run), std::string(engine::BuildRevision()),
         now});
    if (!run.ok()) return run.status();
    ids.first = AsInt(run->at(0)[0]);
    StatusOr<std::vector<DbRow>> job = tx->Query(
        "INSERT INTO jobs (run_id, status, resume, created_at) VALUES (?1, 'queued', 0, ?2) "
        "RETURNING id",
        {ids.first, now});
    if (!job.ok()) return job.status();
    ids.second = AsInt(job->at(0)[0]);
    return Status::Ok();
  });
  if (!status.ok()) return status;
  return ids;
}

StatusOr<int64_t> RunStore::CreateJob(int64_t run_id, bool resume) {
  const VersionBump bump{&version_};
  int64_t job_id = 0;
  Status status = db_->Transaction([&](Db* tx) -> Status {
    ENGINE_RETURN_IF_ERROR(RequireRun(tx, run_id));
    StatusOr<std::vector<DbRow>> active = tx->Query(
        "SELECT id FROM jobs WHERE run_id = ?1 AND status IN ('queued', 'running') LIMIT 1",
        {run_id});
    if (!active.ok()) return active.status();
    if (!active->empty()) {
      return Status::FailedPrecondition("run " + std::to_string(run_id) + " already has job " +
                                        std::to_string(AsInt(active->front()[0])) + " active");
    }
    const std::string now = NowIso8601();
    StatusOr<std::vector<DbRow>> job = tx->Query(
        "INSERT INTO jobs (run_id, status, resume, created_at) VALUES (?1, 'queued', ?2, ?3) "
        "RETURNING id",
        {run_id, int64_t{resume ? 1 : 0}, now});
    if (!job.ok()) return job.status();
    job_id = AsInt(job->at(0)[0]);
    // The run is live again: its previous ending no longer describes it.
    StatusOr<int64_t> updated = tx->Run(
        "UPDATE runs SET status = 'queued', error = NULL, exit_code = NULL, finished_at = NULL "
        "WHERE id = ?1",
        {run_id});
    return updated.status();
  });
  if (!status.ok()) return status;
  return job_id;
}

StatusOr<RunRecord> RunStore::GetRun(int64_t id) {
  StatusOr<std::vector<DbRow>> rows =
      db_->Query(std::string("SELECT ") + kRunColumns + " FROM runs WHERE id = ?1", {id});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return Status::NotFound("run " + std::to_string(id) + " not found");
  return RunFromRow(rows->front());
}

StatusOr<std::pair<std::vector<RunRecord>, int64_t>> RunStore::ListRuns(const RunQuery& query) {
  // Only fixed fragments and ?N placeholders go into the SQL text; every value is bound.
  std::string where = " WHERE 1 = 1";
  std::vector<DbValue> params;
  auto add = [&](const char* fragment, DbValue value) {
    params.push_back(std::move(value));
    where += fragment;
    where += std::to_string(params.size());
  };
  if (!query.kind.empty()) add(" AND kind = ?", query.kind);
  if (!query.status.empty()) add(" AND status = ?", query.status);
  if (!query.tag.empty()) {
    add(" AND EXISTS (SELECT 1 FROM run_tags WHERE run_tags.run_id = runs.id AND tag = ?",
        query.tag);
    where += ")";
  }
  if (!query.model.empty()) {
    // json_extract gives a run id as an integer and a file as text: bind the same kind.
    const bool run_id =
        query.model.size() <= 18 && std::all_of(query.model.begin(), query.model.end(),
                                                [](char c) { return c >= '0' && c <= '9'; });
    add(" AND ?", run_id ? DbValue(int64_t{std::stoll(query.model)}) : DbValue(query.model));
    where +=
        " IN (json_extract(config_json, '$.model'), json_extract(config_json, '$.iqn'), "
        "json_extract(config_json, '$.dqn'))";
  }
  if (query.seed) add(" AND json_extract(config_json, '$.seed') = ?", *query.seed);
  if (!query.name.empty()) {
    add(" AND name LIKE ?", "%" + LikeLiteral(query.name) + "%");
    where += " ESCAPE '\\'";
  }
  const std::string count_sql = "SELECT COUNT(*) FROM runs" + where;
  std::vector<DbValue> page_params = params;
  page_params.push_back(int64_t{Clamp(query.limit, 1, 500)});
  page_params.push_back(int64_t{std::max(query.offset, 0)});
  const std::string list_sql = std::string("SELECT ") + kRunColumns + " FROM runs" + where +
                               " ORDER BY id DESC LIMIT ?" + std::to_string(params.size() + 1) +
                               " OFFSET ?" + std::to_string(params.size() + 2);
  std::pair<std::vector<RunRecord>, int64_t> result;
  // One read transaction: the page and the total describe the same moment.
  Status status = db_->ReadTransaction([&](Db* tx) -> Status {
    StatusOr<std::vector<DbRow>> rows = tx->Query(list_sql, page_params);
    if (!rows.ok()) return rows.status();
    for (const DbRow& r : *rows) result.first.push_back(RunFromRow(r));
    StatusOr<std::vector<DbRow>> count = tx->Query(count_sql, params);
    if (!count.ok()) return count.status();
    result.second = AsInt(count->at(0)[0]);
    return Status::Ok();
  });
  if (!status.ok()) return status;
  return result;
}

StatusOr<JobRecord> RunStore::GetJob(int64_t id) {
  StatusOr<std::vector<DbRow>> rows =
      db_->Query(std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = ?1", {id});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return Status::NotFound("job " + std::to_string(id) + " not found");
  return JobFromRow(rows->front());
}

StatusOr<JobRecord> RunStore::LatestJob(int64_t run_id) {
  StatusOr<std::vector<DbRow>> rows =
      db_->Query(std::string("SELECT ") + kJobColumns +
                     " FROM jobs WHERE run_id = ?1 ORDER BY id DESC LIMIT 1",
                 {run_id});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return Status::NotFound("run " + std::to_string(run_id) + " not found");
  return JobFromRow(rows->front());
}

StatusOr<std::vector<JobRecord>> RunStore::ListJobs(int limit) {
  StatusOr<std::vector<DbRow>> rows =
      db_->Query(std::string("SELECT ") + kJobColumns + " FROM jobs ORDER BY id DESC LIMIT ?1",
                 {int64_t{Clamp(limit, 1, 500)}});
  if (!rows.ok()) return rows.status();
  std::vector<JobRecord> jobs;
  for (const DbRow& r : *rows) jobs.push_back(JobFromRow(r));
  return jobs;
}

StatusOr<std::vector<JobRecord>> RunStore::ActiveRemoteJobs(const std::string& executor) {
  StatusOr<std::vector<DbRow>> rows = db_->Query(
      std::string("SELECT ") + kJobColumns +
          " FROM jobs WHERE executor = ?1 AND external_id IS NOT NULL AND status IN ('queued', "
          "'running') ORDER BY id",
      {executor});
  if (!rows.ok()) return rows.status();
  std::vector<JobRecord> jobs;
  for (const DbRow& r : *rows) jobs.push_back(JobFromRow(r));
  return jobs;
}

Status RunStore::DeleteRun(int64_t id) {
  const VersionBump bump{&version_};
  StatusOr<int64_t> changed = db_->Run("DELETE FROM runs WHERE id = ?1", {id});
  if (!changed.ok()) return changed.status();
  if (*changed == 0) return Status::NotFound("run " + std::to_string(id) + " not found");
  return Status::Ok();
}

Status RunStore::MarkJobRunning(int64_t job_id, int64_t pid) {
  const VersionBump bump{&version_};
  return db_->Transaction([&](Db* tx) -> Status {
    StatusOr<JobRecord> job = GetJob(job_id);
    if (!job.ok()) return job.status();
    if (job->status != "queued") {
      return Status::FailedPrecondition("job " + std::to_string(job_id) + " is " + job->status +
                                        ", not queued");
    }
    const std::string now = NowIso8601();
    StatusOr<int64_t> updated =
        tx->Run("UPDATE jobs SET status = 'running', pid = ?2, started_at = ?3 WHERE id = ?1",
                {job_id, pid > 0 ? DbValue(pid) : DbValue(nullptr), now});
    if (!updated.ok()) return updated.status();
    updated = tx->Run(
        "UPDATE runs SET status = 'running', started_at = CASE WHEN started_at IS NULL OR "
        "started_at = '' THEN ?2 ELSE started_at END WHERE id = ?1",
        {job->run_id, now});
    return updated.status();
  });
}

Status RunStore::FinishJob(int64_t job_id, const std::string& status,
                           std::optional<int64_t> exit_code, const std::string& error) {
  const VersionBump bump{&version_};
  if (!FinishedStatus(status)) {
    return Status::InvalidArgument("status", "must be succeeded, failed, cancelled or interrupted");
  }
  return db_->Transaction([&](Db* tx) -> Status {
    StatusOr<JobRecord> job = GetJob(job_id);
    if (!job.ok()) return job.status();
    if (job->status != "queued" && job->status != "running") {
      return Status::FailedPrecondition("job " + std::to_string(job_id) + " already ended (" +
                                        job->status + ")");
    }
    const std::string now = NowIso8601();
    StatusOr<int64_t> updated = tx->Run(
        "UPDATE jobs SET status = ?2, exit_code = ?3, error = ?4, finished_at = ?5 WHERE id = ?1",
        {job_id, status, OptionalInt(exit_code), TextOrNull(error), now});
    if (!updated.ok()) return updated.status();
    updated = tx->Run(
        "UPDATE runs SET status = ?2, exit_code = ?3, error = ?4, finished_at = ?5 WHERE id = ?1",
        {job->run_id, status, OptionalInt(exit_code), TextOrNull(error), now});
    return updated.status();
  });
}

Status RunStore::SetRunOutcome(int64_t run_id, const std::string& outcome) {
  const VersionBump bump{&version_};
  if (!ValidOutcome(outcome)) {
    return Status::InvalidArgument("outcome",
                                   "must be reached, landed, collision, timeout or aborted");
  }
  StatusOr<int64_t> changed =
      db_->Run("UPDATE runs SET outcome = ?2 WHERE id = ?1", {run_id, outcome});
  if (!changed.ok()) return changed.status();
  if (*changed == 0) return Status::NotFound("run " + std::to_string(run_id) + " not found");
  return Status::Ok();
}

Status RunStore::SetRunProgress(int64_t run_id, double progress, const std::string& summary_json) {
  const VersionBump bump{&version_};
  if (!std::isfinite(progress) || progress < 0.0 || progress > 1.0) {
    return Status::InvalidArgument("progress", "must be in [0, 1]");
  }
  json summary;
  ENGINE_RETURN_IF_ERROR(ParseObject(summary_json, "summary_json", &summary));
  StatusOr<int64_t> changed =
      db_->Run("UPDATE runs SET progress = ?2, summary_json = ?3 WHERE id = ?1",
               {run_id, progress, summary_json});
  if (!changed.ok()) return changed.status();
  if (*changed == 0) return Status::NotFound("run " + std::to_string(run_id) + " not found");
  return Status::Ok();
}

StatusOr<std::vector<int64_t>> RunStore::MarkInterrupted(const std::string& reason,
                                                         const std::string& keep_executor) {
  const VersionBump bump{&version_};
  std::vector<int64_t> run_ids;
  // ?2: the executor whose submitted jobs are left alone ('' keeps none).
  const std::string live_jobs =
      "status IN ('queued', 'running') AND NOT (executor = ?2 AND external_id IS NOT NULL)";
  Status status = db_->Transaction([&](Db* tx) -> Status {
    const std::string live_runs =
        "SELECT run_id FROM jobs WHERE " + live_jobs +
        " UNION SELECT id FROM runs WHERE status IN ('queued', 'running') AND id NOT IN "
        "(SELECT run_id FROM jobs WHERE status IN ('queued', 'running'))";
    StatusOr<std::vector<DbRow>> rows =
        tx->Query(live_runs + " ORDER BY 1", {nullptr, keep_executor});
    if (!rows.ok()) return rows.status();
    for (const DbRow& r : *rows) run_ids.push_back(AsInt(r[0]));
    const std::string now = NowIso8601();
    StatusOr<int64_t> updated = tx->Run(
        "UPDATE runs SET status = 'interrupted', error = ?1, finished_at = ?3 WHERE id IN (" +
            live_runs + ")",
        {TextOrNull(reason), keep_executor, now});
    if (!updated.ok()) return updated.status();
    updated = tx->Run(
        "UPDATE jobs SET status = 'interrupted', error = ?1, finished_at = ?3 WHERE " + live_jobs,
        {TextOrNull(reason), keep_executor, now});
    return updated.status();
  });
  if (!status.ok()) return status;
  return run_ids;
}

// ---------------------------------------------------------------------------------------------
// Checkpoints and models

Status RunStore::PutCheckpoint(int64_t run_id, int64_t frames, const std::string& header_json,
                               const std::vector<uint8_t>& bytes) {
  json header;
  ENGINE_RETURN_IF_ERROR(ParseObject(header_json, "header_json", &header));
  if (bytes.empty()) return Status::InvalidArgument("bytes", "a checkpoint cannot be empty");
  if (frames < 0) return Status::InvalidArgument("frames", "must be >= 0");
  return db_->Transaction([&](Db* tx) -> Status {
    ENGINE_RETURN_IF_ERROR(RequireRun(tx, run_id));
    return tx
        ->Run(
            "INSERT OR REPLACE INTO checkpoints (run_id, frames, header, bytes, created_at) "
            "VALUES (?1, ?2, ?3, ?4, ?5)",
            {run_id, frames, header_json, bytes, NowIso8601()})
        .status();
  });
}

StatusOr<std::vector<uint8_t>> RunStore::LatestCheckpoint(int64_t run_id, int64_t* frames) {
  StatusOr<std::vector<DbRow>> rows = db_->Query(
      "SELECT frames, bytes FROM checkpoints WHERE run_id = ?1 ORDER BY frames DESC LIMIT 1",
      {run_id});
  if (!rows.ok()) return rows.status();
  if (rows->empty())
    return Status::NotFound("run " + std::to_string(run_id) + " has no checkpoint");
  if (frames != nullptr) *frames = AsInt(rows->front()[0]);
  return AsBlob(rows->front()[1]);
}

Status RunStore::PutModel(int64_t run_id, const std::string& header_json,
                          const std::vector<uint8_t>& bytes) {
  json header;
  ENGINE_RETURN_IF_ERROR(ParseObject(header_json, "header_json", &header));
  if (bytes.empty()) return Status::InvalidArgument("bytes", "a model cannot be empty");
  return db_->Transaction([&](Db* tx) -> Status {
    ENGINE_RETURN_IF_ERROR(RequireRun(tx, run_id));
    return tx
        ->Run(
            "INSERT OR REPLACE INTO models (run_id, header, bytes, created_at) "
            "VALUES (?1, ?2, ?3, ?4)",
            {run_id, header_json, bytes, NowIso8601()})
        .status();
  });
}

StatusOr<std::vector<uint8_t>> RunStore::GetModel(int64_t run_id) {
  StatusOr<std::vector<DbRow>> rows =
      db_->Query("SELECT bytes FROM models WHERE run_id = ?1", {run_id});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return Status::NotFound("run " + std::to_string(run_id) + " has no model");
  return AsBlob(rows->front()[0]);
}

// ---------------------------------------------------------------------------------------------
// The jobs topic

StatusOr<int64_t> RunStore::AppendJobEvent(int64_t job_id, int64_t run_id, const std::string& type,
                                           const std::string& data_json) {
  if (type.empty()) return Status::InvalidArgument("type", "must not be empty");
  json data;
  ENGINE_RETURN_IF_ERROR(ParseObject(data_json, "data_json", &data));
  StatusOr<std::vector<DbRow>> rows = db_->Query(
      "INSERT INTO job_events (job_id, run_id, type, t, data) VALUES (?1, ?2, ?3, ?4, ?5) "
      "RETURNING seq",
      {job_id > 0 ? DbValue(job_id) : DbValue(nullptr),
       run_id > 0 ? DbValue(run_id) : DbValue(nullptr), type, UnixNow(), data_json});
  if (!rows.ok()) return rows.status();
  return AsInt(rows->at(0)[0]);
}

StatusOr<std::vector<StoredEvent>> RunStore::JobEventsSince(int64_t since_seq, int limit) {
  StatusOr<std::vector<DbRow>> rows =
      db_->Query("SELECT seq, type, t, data FROM job_events WHERE seq > ?1 ORDER BY seq LIMIT ?2",
                 {since_seq, int64_t{Clamp(limit, 1, 10000)}});
  if (!rows.ok()) return rows.status();
  return EventsFromRows(*rows);
}

}  // namespace server
