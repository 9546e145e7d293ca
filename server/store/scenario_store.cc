#include "server/store/scenario_store.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "server/store/run_store.h"

namespace server {

using engine::Status;
using engine::StatusOr;

namespace {

constexpr const char* kColumns = "id, name, map_json, created_at, updated_at";

ScenarioRecord FromRow(const DbRow& r) {
  return {AsInt(r[0]), AsText(r[1]), AsText(r[2]), AsText(r[3]), AsText(r[4])};
}

bool AlphaNumeric(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
}

bool NameChar(char c) { return AlphaNumeric(c) || c == '.' || c == '_' || c == '-'; }

Status ValidateMap(const std::string& map_json) {
  if (map_json.size() > kMaxScenarioMapBytes)
    return Status::InvalidArgument(
        "map", "is larger than " + std::to_string(kMaxScenarioMapBytes / 1024) + " KiB");
  const nlohmann::json doc = nlohmann::json::parse(map_json, nullptr, false);
  if (doc.is_discarded() || !doc.is_object())
    return Status::InvalidArgument("map", "must be a JSON object");
  return Status::Ok();
}

Status NotFoundName(const std::string& name) {
  return Status::NotFound("no scenario named \"" + name + "\"");
}

Status Taken(const std::string& name) {
  return Status::FailedPrecondition("a scenario named \"" + name + "\" already exists");
}

}  // namespace

Status ValidateScenarioName(const std::string& name, const std::string& field) {
  if (name.empty() || static_cast<int>(name.size()) > kMaxScenarioNameChars)
    return Status::InvalidArgument(
        field, "must be 1 to " + std::to_string(kMaxScenarioNameChars) + " characters");
  if (!AlphaNumeric(name.front()) || !std::all_of(name.begin(), name.end(), NameChar))
    return Status::InvalidArgument(
        field, "must start with a letter or digit and hold only letters, digits and . _ -");
  for (const char* builtin :
       {"representative", "ushape", "training", "room1", "room2", "room3", "map"}) {
    if (name == builtin)
      return Status::InvalidArgument(field, "\"" + name + "\" is a built-in scenario's name");
  }
  return Status::Ok();
}

StatusOr<ScenarioRecord> ScenarioStore::Create(const std::string& name,
                                               const std::string& map_json) {
  ENGINE_RETURN_IF_ERROR(ValidateScenarioName(name, "name"));
  ENGINE_RETURN_IF_ERROR(ValidateMap(map_json));
  ScenarioRecord record;
  Status status = db_->Transaction([&](Db* tx) -> Status {
    StatusOr<std::vector<DbRow>> existing =
        tx->Query("SELECT 1 FROM scenarios WHERE name = ?1", {name});
    if (!existing.ok()) return existing.status();
    if (!existing->empty()) return Taken(name);
    const std::string now = NowIso8601();
    StatusOr<std::vector<DbRow>> rows =
        tx->Query(std::string("INSERT INTO scenarios (name, map_json, created_at, updated_at) "
                              "VALUES (?1, ?2, ?3, ?3) RETURNING ") +
                      kColumns,
                  {name, map_json, now});
    if (!rows.ok()) return rows.status();
    record = FromRow(rows->front());
    return Status::Ok();
  });
  if (!status.ok()) return status;
  return record;
}

StatusOr<ScenarioRecord> ScenarioStore::Get(const std::string& name) {
  StatusOr<std::vector<DbRow>> rows =
      db_->Query(std::string("SELECT ") + kColumns + " FROM scenarios WHERE name = ?1", {name});
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return NotFoundName(name);
  return FromRow(rows->front());
}

StatusOr<std::vector<ScenarioRecord>> ScenarioStore::List() {
  StatusOr<std::vector<DbRow>> rows =
      db_->Query(std::string("SELECT ") + kColumns + " FROM scenarios ORDER BY name", {});
  if (!rows.ok()) return rows.status();
  std::vector<ScenarioRecord> out;
  out.reserve(rows->size());
  for (const DbRow& r : *rows) out.push_back(FromRow(r));
  return out;
}

StatusOr<ScenarioRecord> ScenarioStore::Update(const std::string& name,
                                               const std::optional<std::string>& new_name,
                                               const std::optional<std::string>& map_json) {
  if (new_name) ENGINE_RETURN_IF_ERROR(ValidateScenarioName(*new_name, "name"));
  if (map_json) ENGINE_RETURN_IF_ERROR(ValidateMap(*map_json));
  ScenarioRecord record;
  Status status = db_->Transaction([&](Db* tx) -> Status {
    StatusOr<std::vector<DbRow>> existing =
        tx->Query("SELECT 1 FROM scenarios WHERE name = ?1", {name});
    if (!existing.ok()) return existing.status();
    if (existing->empty()) return NotFoundName(name);
    if (new_name && *new_name != name) {
      StatusOr<std::vector<DbRow>> taken =
          tx->Query("SELECT 1 FROM scenarios WHERE name = ?1", {*new_name});
      if (!taken.ok()) return taken.status();
      if (!taken->empty()) return Taken(*new_name);
    }
    const std::string now = NowIso8601();
    StatusOr<std::vector<DbRow>> rows = tx->Query(
        std::string("UPDATE scenarios SET name = ?1, map_json = COALESCE(?2, map_json), "
                    "updated_at = ?3 WHERE name = ?4 RETURNING ") +
            kColumns,
        {new_name ? *new_name : name, map_json ? DbValue(*map_json) : DbValue(nullptr), now, name});
    if (!rows.ok()) return rows.status();
    record = FromRow(rows->front());
    return Status::Ok();
  });
  if (!status.ok()) return status;
  return record;
}

Status ScenarioStore::Delete(const std::string& name) {
  StatusOr<int64_t> changed = db_->Run("DELETE FROM scenarios WHERE name = ?1", {name});
  if (!changed.ok()) return changed.status();
  if (*changed == 0) return NotFoundName(name);
  return Status::Ok();
}

}  // namespace server
