// Test helpers for the store: a temporary folder removed afterwards, a migrated database in it,
// and Status assertions.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <stdlib.h>

#include "store/db.h"
#include "store/migrate.h"

#define ASSERT_OK(expr)                                    \
  do {                                                     \
    const ::engine::Status assert_ok_ = (expr);            \
    ASSERT_TRUE(assert_ok_.ok()) << assert_ok_.ToString(); \
  } while (0)
#define EXPECT_OK(expr)                                    \
  do {                                                     \
    const ::engine::Status expect_ok_ = (expr);            \
    EXPECT_TRUE(expect_ok_.ok()) << expect_ok_.ToString(); \
  } while (0)

namespace server {
namespace testing_util {

inline std::string SourceMigrationsDir() { return std::string(ARTIQN_SOURCE_DIR) + "/migrations"; }

class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "artiqn-store-XXXXXX").string();
    if (mkdtemp(pattern.data()) != nullptr) path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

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
