#include "server/store/sweep_store.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "server/store/run_store.h"
#include "server/store/run_store_internal.h"

namespace server {

using engine::Status;
using engine::StatusOr;

namespace {

Status NotFoundSweep(int64_t id) { return Status::NotFound("no sweep " + std::to_string(id)); }

// The points of a sweep, in idx order.
StatusOr<std::vector<SweepPointRecord>> PointsOf(Db* db, int64_t sweep_id) {
  StatusOr<std::vector<DbRow>> rows = db->Query(
      "SELECT idx, values_json, run_id FROM sweep_points WHERE sweep_id = ?1 ORDER BY idx",
      {sweep_id});
  if (!rows.ok()) return rows.status();
  std::vector<SweepPointRecord> points;
  points.reserve(rows->size());
  for (const DbRow& r : *rows) {
    SweepPointRecord p;
    p.idx = AsInt(r[0]);
    p.values_json = AsText(r[1]);
    if (!IsNull(r[2])) p.run_id = AsInt(r[2]);
    points.push_back(std::move(p));
  }
  return points;
}

constexpr const char* kColumns = "id, name, kind, executor, base_json, grid_json, created_at";

SweepRecord FromRow(const DbRow& r) {
  SweepRecord s;
  s.id = AsInt(r[0]);
  s.name = AsText(r[1]);
  s.kind = AsText(r[2]);
  s.executor = AsText(r[3]);
  s.base_json = AsText(r[4]);
  s.grid_json = AsText(r[5]);
  s.created_at = AsText(r[6]);
  return s;
}

}  // namespace

StatusOr<int64_t> SweepStore::Create(const SweepRecord& sweep) {
  if (sweep.name.empty()) return Status::InvalidArgument("name", "must not be empty");
  if (sweep.kind != "train" && sweep.kind != "eval") {
    return Status::InvalidArgument("kind", "must be train or eval");
  }
  if (sweep.executor != "local" && sweep.executor != "slurm") {
    return Status::InvalidArgument("executor", "must be local or slurm");
  }
  nlohmann::json doc;
  ENGINE_RETURN_IF_ERROR(store_internal::ParseObject(sweep.base_json, "base", &doc));
  ENGINE_RETURN_IF_ERROR(store_internal::ParseObject(sweep.grid_json, "grid", &doc));
  if (sweep.points.empty()) return Status::InvalidArgument("points", "must not be empty");
  for (size_t i = 0; i < sweep.points.size(); ++i) {
    ENGINE_RETURN_IF_ERROR(store_internal::ParseObject(
        sweep.points[i].values_json, "points[" + std::to_string(i) + "].values", &doc));
  }
  int64_t id = 0;
  const Status written = db_->Transaction([&](Db* tx) -> Status {
    StatusOr<int64_t> inserted = tx->Run(
        "INSERT INTO sweeps (name, kind, executor, base_json, grid_json, created_at) "
        "VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
        {sweep.name, sweep.kind, sweep.executor, sweep.base_json, sweep.grid_json, NowIso8601()});
    if (!inserted.ok()) return inserted.status();
    id = tx->LastInsertId();
    for (size_t i = 0; i < sweep.points.size(); ++i) {
      ENGINE_RETURN_IF_ERROR(
          tx->Run("INSERT INTO sweep_points (sweep_id, idx, values_json) VALUES (?1, ?2, ?3)",
                  {id, static_cast<int64_t>(i), sweep.points[i].values_json})
              .status());
    }
    return Status::Ok();
  });
  if (!written.ok()) return written;
  return id;
}

Status SweepStore::SetPointRun(int64_t sweep_id, int64_t idx, int64_t run_id) {
  return db_->Transaction([&](Db* tx) -> Status {
    StatusOr<std::vector<DbRow>> point =
        tx->Query("SELECT 1 FROM sweep_points WHERE sweep_id = ?1 AND idx = ?2", {sweep_id, idx});
    if (!point.ok()) return point.status();
    if (point->empty()) {
      return Status::NotFound("no point " + std::to_string(idx) + " in sweep " +
                              std::to_string(sweep_id));
    }
    StatusOr<std::vector<DbRow>> run = tx->Query("SELECT 1 FROM runs WHERE id = ?1", {run_id});
    if (!run.ok()) return run.status();
    if (run->empty()) return Status::InvalidArgument("run_id", "no run " + std::to_string(run_id));
    return tx
        ->Run("UPDATE sweep_points SET run_id = ?3 WHERE sweep_id = ?1 AND idx = ?2",
              {sweep_id, idx, run_id})
        .status();
  });
}

StatusOr<SweepRecord> SweepStore::Get(int64_t id) {
  SweepRecord sweep;
  const Status read = db_->ReadTransaction([&](Db* tx) -> Status {
    StatusOr<std::vector<DbRow>> rows =
        tx->Query(std::string("SELECT ") + kColumns + " FROM sweeps WHERE id = ?1", {id});
    if (!rows.ok()) return rows.status();
    if (rows->empty()) return NotFoundSweep(id);
    sweep = FromRow(rows->front());
    StatusOr<std::vector<SweepPointRecord>> points = PointsOf(tx, id);
    if (!points.ok()) return points.status();
    sweep.points = std::move(points.value());
    return Status::Ok();
  });
  if (!read.ok()) return read;
  return sweep;
}

StatusOr<std::vector<SweepRecord>> SweepStore::List(int limit) {
  std::vector<SweepRecord> sweeps;
  const Status read = db_->ReadTransaction([&](Db* tx) -> Status {
    StatusOr<std::vector<DbRow>> rows =
        tx->Query(std::string("SELECT ") + kColumns + " FROM sweeps ORDER BY id DESC LIMIT ?1",
                  {int64_t{std::clamp(limit, 1, 500)}});
    if (!rows.ok()) return rows.status();
    for (const DbRow& r : *rows) {
      SweepRecord s = FromRow(r);
      StatusOr<std::vector<SweepPointRecord>> points = PointsOf(tx, s.id);
      if (!points.ok()) return points.status();
      s.points = std::move(points.value());
      sweeps.push_back(std::move(s));
    }
    return Status::Ok();
  });
  if (!read.ok()) return read;
  return sweeps;
}

Status SweepStore::Delete(int64_t id) {
  return db_->Transaction([&](Db* tx) -> Status {
    StatusOr<int64_t> changed = tx->Run("DELETE FROM sweeps WHERE id = ?1", {id});
    if (!changed.ok()) return changed.status();
    if (*changed == 0) return NotFoundSweep(id);
    return Status::Ok();
  });
}

}  // namespace server
