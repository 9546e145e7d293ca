// ServerApp's sweeps: a planned sweep (server/api/sweep_spec.h) stored, then launched point by
// point through the same Launch as a single job.
#include "server/app/server_app.h"

namespace server {

using nlohmann::json;

engine::StatusOr<int64_t> ServerApp::LaunchSweep(const SweepPlan& plan) {
  SweepRecord record;
  record.name = plan.name;
  record.kind = plan.kind;
  record.executor = plan.executor;
  record.base_json = plan.base.dump();
  record.grid_json = plan.grid.dump();
  for (const SweepPoint& p : plan.points) record.points.push_back({0, p.values.dump(), {}});
  engine::StatusOr<int64_t> sweep_id = sweeps_->Create(record);
  if (!sweep_id.ok()) return sweep_id.status();

  std::vector<int64_t> launched_jobs;
  for (size_t i = 0; i < plan.points.size(); ++i) {
    engine::StatusOr<std::pair<int64_t, int64_t>> ids = Launch(plan.points[i].request);
    if (!ids.ok()) {
      for (int64_t job : launched_jobs) (void)Cancel(job);
      (void)sweeps_->Delete(*sweep_id);
      const engine::Status& s = ids.status();
      if (s.code() != engine::StatusCode::kInvalidArgument) return s;
      return engine::Status::InvalidArgument(
          SweepField(s.field(), s.message(), plan.grid, plan.points[i].values),
          "point " + std::to_string(i) + " " + plan.points[i].values.dump() + ": " + s.message());
    }
    launched_jobs.push_back(ids->first);
    ENGINE_RETURN_IF_ERROR(sweeps_->SetPointRun(*sweep_id, static_cast<int64_t>(i), ids->second));
  }
  return sweep_id;
}

engine::StatusOr<int> ServerApp::CancelSweep(int64_t sweep_id) {
  engine::StatusOr<SweepRecord> sweep = sweeps_->Get(sweep_id);
  if (!sweep.ok()) return sweep.status();
  int cancelled = 0;
  for (const SweepPointRecord& p : sweep->points) {
    if (!p.run_id) continue;
    engine::StatusOr<JobRecord> job = store_->LatestJob(*p.run_id);
    if (job.ok() && Cancel(job->id).ok()) ++cancelled;  // Cancel refuses finished jobs
  }
  return cancelled;
}

}  // namespace server
