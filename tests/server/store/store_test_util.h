// Test helpers for the store: a temporary folder removed afterwards, a migrated database in it,
// and Status assertions.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <stdlib.h>

#include "server/store/db.h"
#include "server/store/migrate.h"
#include "tests/testutil/status_asserts.h"
#include "tests/testutil/temp_dir.h"

namespace server {
namespace testing_util {

inline std::string SourceMigrationsDir() { return std::string(ARTIQN_SOURCE_DIR) + "/migrations"; }

using ::testutil::TempDir;

// A database file at `path` with the project's migrations applied (null on failure, reported).
inline std::unique_ptr<Db> OpenMigrated(const std::string& path) {
  engine::StatusOr<std::unique_ptr<Db>> db = Db::Open(path);
  EXPECT_TRUE(db.ok()) << db.status().ToString();
  if (!db.ok()) return nullptr;
  engine::StatusOr<std::vector<Migration>> migrations = LoadMigrations(SourceMigrationsDir());
  EXPECT_TRUE(migrations.ok()) << migrations.status().ToString();
  if (!migrations.ok()) return nullptr;
  engine::StatusOr<int> version = Migrate(db->get(), *migrations);
  EXPECT_TRUE(version.ok()) << version.status().ToString();
  if (!version.ok()) return nullptr;
  return std::move(*db);
}

}  // namespace testing_util
}  // namespace server
