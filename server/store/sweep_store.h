// SweepStore: sweeps in SQLite, each a request (kind, executor, base config, grid) and its points
// in the grid's product order, each point's grid values and the run it launched. The store keeps
// what the API planned (server/api/sweep_spec.h); it judges no config.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/status.h"
#include "server/store/db.h"

namespace server {

struct SweepPointRecord {
  int64_t idx = 0;
  std::string values_json;        // {"seed": 2, "env.far_start": true}
  std::optional<int64_t> run_id;  // none until launched, or after its run was deleted
};

struct SweepRecord {
  int64_t id = 0;
  std::string name;
  std::string kind;      // train | eval
  std::string executor;  // local | slurm
  std::string base_json, grid_json;
  std::string created_at;  // ISO 8601 UTC
  std::vector<SweepPointRecord> points;
};

class SweepStore {
 public:
  explicit SweepStore(Db* db) : db_(db) {}

  // Every call returns NotFound for an unknown sweep, InvalidArgument naming the field for bad
  // input, and the Db's errors otherwise.

  // A new sweep with its points (their idx 0..n-1 in order, no runs yet), in one transaction.
  engine::StatusOr<int64_t> Create(const SweepRecord& sweep);
  // Links point idx to the run it launched.
  engine::Status SetPointRun(int64_t sweep_id, int64_t idx, int64_t run_id);
  engine::StatusOr<SweepRecord> Get(int64_t id);
  // Newest first, each with its points; limit clamped to [1, 500].
  engine::StatusOr<std::vector<SweepRecord>> List(int limit);
  // The sweep and its points; its runs stay (they are runs like any other).
  engine::Status Delete(int64_t id);

 private:
  Db* db_;
};

}  // namespace server
