// ScenarioStore: the scenario library, named map documents (the engine's map JSON) in SQLite.
// The store checks names and that a map is a JSON object; what a map means (inside the walls,
// start and goal clear) is the engine's to judge, before a map reaches the store.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/status.h"
#include "server/store/db.h"

namespace server {

struct ScenarioRecord {
  int64_t id = 0;
  std::string name;
  std::string map_json;                // a JSON object, as the engine's ParseMapJson reads it
  std::string created_at, updated_at;  // ISO 8601 UTC
};

// Names are 1..kMaxScenarioNameChars of [A-Za-z0-9._-], starting with a letter or digit (they
// appear in URLs and on command lines), and never a built-in scenario's name (representative,
// ushape, training, room1..3, map), so `--scenario NAME` means one thing.
constexpr int kMaxScenarioNameChars = 64;
constexpr size_t kMaxScenarioMapBytes = 256 * 1024;
// OK, or InvalidArgument naming `field` and the reason.
engine::Status ValidateScenarioName(const std::string& name, const std::string& field);

class ScenarioStore {
 public:
  explicit ScenarioStore(Db* db) : db_(db) {}

  // Every call returns NotFound for an unknown name, InvalidArgument naming the field ("name",
  // "map") for bad input, FailedPrecondition when a new name is taken, and the Db's errors.
  engine::StatusOr<ScenarioRecord> Create(const std::string& name, const std::string& map_json);
  engine::StatusOr<ScenarioRecord> Get(const std::string& name);
  engine::StatusOr<std::vector<ScenarioRecord>> List();  // by name
  // Renames and/or replaces the map in one transaction; returns the record as it now is.
  engine::StatusOr<ScenarioRecord> Update(const std::string& name,
                                          const std::optional<std::string>& new_name,
                                          const std::optional<std::string>& map_json);
  engine::Status Delete(const std::string& name);

 private:
  Db* db_;
};

}  // namespace server
