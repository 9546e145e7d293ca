// Schema migrations: numbered files NNNN_name.sql in the migrations/ folder, applied in order at
// start-up, each inside its own transaction, the version recorded in PRAGMA user_version and in
// the schema_migrations table. Shipped files are never edited, only followed by new ones.
#pragma once

#include <string>
#include <vector>

#include "engine/status.h"
#include "server/store/db.h"

namespace server {

struct Migration {
  int version = 0;   // NNNN
  std::string name;  // the file name
  std::string sql;
};

// Reads and orders the migration files of `dir`. InvalidArgument on a gap or a duplicate number.
engine::StatusOr<std::vector<Migration>> LoadMigrations(const std::string& dir);
// Applies every migration newer than the database's version. Returns the version reached.
// A database newer than the files is refused (FailedPrecondition): never run old code on it.
engine::StatusOr<int> Migrate(Db* db, const std::vector<Migration>& migrations);
engine::StatusOr<int> SchemaVersion(Db* db);

}  // namespace server
