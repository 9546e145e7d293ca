// What the store keeps of jobs that run elsewhere: their executor, external id, token digest
// and how many of their lines were taken (so a batch sent twice is stored once).
#include "server/store/run_store.h"

namespace server {

using engine::Status;
using engine::StatusOr;

namespace {

Status ChangedOne(const StatusOr<int64_t>& changed, int64_t job_id) {
  if (!changed.ok()) return changed.status();
  if (*changed == 0) return Status::NotFound("job " + std::to_string(job_id) + " not found");
  return Status::Ok();
}

bool IsHexDigest(const std::string& text) {
  if (text.size() != 64) return false;
  for (char c : text)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

}  // namespace

Status RunStore::SetJobExecutor(int64_t job_id, const std::string& executor,
                                const std::string& token_sha256) {
  if (executor != "local" && executor != "slurm")
    return Status::InvalidArgument("executor", "must be local or slurm");
  if (!token_sha256.empty() && !IsHexDigest(token_sha256))
    return Status::InvalidArgument("token_sha256", "must be 64 lower-case hex digits");
  StatusOr<JobRecord> job = GetJob(job_id);
  if (!job.ok()) return job.status();
  if (job->status != "queued")
    return Status::FailedPrecondition("job " + std::to_string(job_id) + " is " + job->status +
                                      ", not queued");
  return ChangedOne(
      db_->Run("UPDATE jobs SET executor = ?2, token_sha256 = ?3 WHERE id = ?1",
               {job_id, executor, token_sha256.empty() ? DbValue(nullptr) : DbValue(token_sha256)}),
      job_id);
}

Status RunStore::SetJobExternalId(int64_t job_id, const std::string& external_id) {
  if (external_id.empty()) return Status::InvalidArgument("external_id", "must not be empty");
  return ChangedOne(
      db_->Run("UPDATE jobs SET external_id = ?2 WHERE id = ?1", {job_id, external_id}), job_id);
}

Status RunStore::AdvanceLinesReceived(int64_t job_id, int64_t count) {
  if (count < 0) return Status::InvalidArgument("count", "must be >= 0");
  StatusOr<int64_t> changed = db_->Run(
      "UPDATE jobs SET lines_received = MAX(lines_received, ?2) WHERE id = ?1", {job_id, count});
  return ChangedOne(changed, job_id);
}

StatusOr<std::string> RunStore::JobTokenSha256(int64_t job_id) {
  StatusOr<std::vector<DbRow>> rows =
      db_->Query("SELECT token_sha256 FROM jobs WHERE id = ?1", {job_id});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return Status::NotFound("job " + std::to_string(job_id) + " not found");
  return AsText(rows->front()[0]);
}

}  // namespace server
