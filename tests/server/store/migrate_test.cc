#include "server/store/migrate.h"

#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/store/store_test_util.h"

namespace server {
namespace {

using engine::StatusCode;
using engine::StatusOr;
using testing_util::SourceMigrationsDir;
using testing_util::TempDir;

constexpr const char* kInit =
    "CREATE TABLE schema_migrations (version INTEGER PRIMARY KEY, name TEXT NOT NULL, "
    "applied_at TEXT NOT NULL);\n"
    "CREATE TABLE things (id INTEGER PRIMARY KEY, name TEXT NOT NULL);\n";
constexpr const char* kAddColumn = "ALTER TABLE things ADD COLUMN colour TEXT;\n";

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

std::unique_ptr<Db> MustOpen(const std::string& path) {
  StatusOr<std::unique_ptr<Db>> db = Db::Open(path);
  EXPECT_TRUE(db.ok()) << db.status().ToString();
  return db.ok() ? std::move(*db) : nullptr;
}

std::vector<Migration> MustLoad(const std::string& dir) {
  StatusOr<std::vector<Migration>> migrations = LoadMigrations(dir);
  EXPECT_TRUE(migrations.ok()) << migrations.status().ToString();
  return migrations.ok() ? *migrations : std::vector<Migration>{};
}

int64_t CountRows(Db* db, const std::string& table) {
  StatusOr<std::vector<DbRow>> rows = db->Query("SELECT COUNT(*) FROM " + table);
  EXPECT_TRUE(rows.ok()) << rows.status().ToString();
  return rows.ok() ? AsInt(rows->at(0)[0]) : -1;
}

bool HasColumn(Db* db, const std::string& table, const std::string& column) {
  StatusOr<std::vector<DbRow>> rows =
      db->Query("SELECT 1 FROM pragma_table_info(?1) WHERE name = ?2", {table, column});
  return rows.ok() && !rows->empty();
}

TEST(Migrate, EmptyFileReachesLatestVersionAndSecondRunIsNoOp) {
  TempDir dir;
  std::unique_ptr<Db> db = MustOpen(dir.File("fresh.db"));
  ASSERT_NE(db, nullptr);
  const std::vector<Migration> migrations = MustLoad(SourceMigrationsDir());
  ASSERT_FALSE(migrations.empty());
  const int latest = migrations.back().version;
  StatusOr<int> version = Migrate(db.get(), migrations);
  ASSERT_OK(version.status());
  EXPECT_EQ(*version, latest);
  StatusOr<int> stored = SchemaVersion(db.get());
  ASSERT_OK(stored.status());
  EXPECT_EQ(*stored, latest);
  EXPECT_EQ(CountRows(db.get(), "schema_migrations"), latest);
  EXPECT_EQ(CountRows(db.get(), "runs"), 0);

  version = Migrate(db.get(), migrations);
  ASSERT_OK(version.status());
  EXPECT_EQ(*version, latest);
  EXPECT_EQ(CountRows(db.get(), "schema_migrations"), latest);  // nothing applied twice

  // Reopening the file sees the same version.
  db.reset();
  db = MustOpen(dir.File("fresh.db"));
  ASSERT_NE(db, nullptr);
  version = Migrate(db.get(), migrations);
  ASSERT_OK(version.status());
  EXPECT_EQ(*version, latest);
}

TEST(Migrate, OlderDatabaseMovesToTheNewestFile) {
  // The project's real 0001, then a 0002 that only this test knows.
  const std::vector<Migration> shipped = MustLoad(SourceMigrationsDir());
  ASSERT_FALSE(shipped.empty());
  TempDir dir;
  const std::string v1 = dir.File("v1"), v2 = dir.File("v2");
  std::filesystem::create_directory(v1);
  std::filesystem::create_directory(v2);
  WriteFile(v1 + "/0001_init.sql", shipped[0].sql);
  WriteFile(v2 + "/0001_init.sql", shipped[0].sql);
  WriteFile(v2 + "/0002_add_colour.sql", "ALTER TABLE runs ADD COLUMN colour TEXT;\n");
  WriteFile(v2 + "/README.md", "not a migration");

  std::unique_ptr<Db> db = MustOpen(dir.File("app.db"));
  ASSERT_NE(db, nullptr);
  StatusOr<int> version = Migrate(db.get(), MustLoad(v1));
  ASSERT_OK(version.status());
  EXPECT_EQ(*version, 1);
  ASSERT_OK(db->Run("INSERT INTO runs (kind, name, status, config_json, created_at) "
                    "VALUES ('train', 'kept', 'queued', '{}', 'now')")
                .status());
  EXPECT_FALSE(HasColumn(db.get(), "runs", "colour"));

  const std::vector<Migration> newer = MustLoad(v2);
  ASSERT_EQ(newer.size(), 2u);
  EXPECT_EQ(newer[1].name, "0002_add_colour.sql");
  version = Migrate(db.get(), newer);
  ASSERT_OK(version.status());
  EXPECT_EQ(*version, 2);
  EXPECT_TRUE(HasColumn(db.get(), "runs", "colour"));
  EXPECT_EQ(CountRows(db.get(), "runs"), 1);  // data survives
  StatusOr<std::vector<DbRow>> applied =
      db->Query("SELECT version, name FROM schema_migrations ORDER BY version");
  ASSERT_OK(applied.status());
  ASSERT_EQ(applied->size(), 2u);
  EXPECT_EQ(AsText(applied->at(1)[1]), "0002_add_colour.sql");
}

TEST(Migrate, GapsDuplicatesAndBadNamesAreRefusedNamingTheFile) {
  struct Case {
    std::vector<std::string> files;
    std::string blamed;
  };
  const std::vector<Case> cases = {
      {{"0001_init.sql", "0003_later.sql"}, "0003_later.sql"},
      {{"0001_init.sql", "0001_again.sql"}, "0001_init.sql"},  // sorted by name: "again" first
      {{"0002_second.sql"}, "0002_second.sql"},                // must start at 1
      {{"0001_init.sql", "2_short.sql"}, "2_short.sql"},
      {{"0000_zero.sql", "0001_init.sql"}, "0000_zero.sql"},
  };
  for (const Case& c : cases) {
    TempDir dir;
    for (const std::string& f : c.files) WriteFile(dir.File(f), kInit);
    StatusOr<std::vector<Migration>> loaded = LoadMigrations(dir.path());
    ASSERT_FALSE(loaded.ok()) << c.files.back();
    EXPECT_EQ(loaded.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(loaded.status().ToString().find(c.blamed), std::string::npos)
        << loaded.status().ToString();
  }
  TempDir empty;
  EXPECT_EQ(LoadMigrations(empty.path()).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadMigrations(empty.File("missing")).status().code(), StatusCode::kNotFound);
}

TEST(Migrate, DatabaseNewerThanTheBuildIsRefused) {
  TempDir dir;
  WriteFile(dir.File("0001_init.sql"), kInit);
  std::unique_ptr<Db> db = MustOpen(dir.File("future.db"));
  ASSERT_NE(db, nullptr);
  ASSERT_OK(db->Exec("PRAGMA user_version = 7"));
  StatusOr<int> version = Migrate(db.get(), MustLoad(dir.path()));
  ASSERT_FALSE(version.ok());
  EXPECT_EQ(version.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(version.status().message(), "database schema version 7 is newer than this build (1)");
  StatusOr<int> stored = SchemaVersion(db.get());
  ASSERT_OK(stored.status());
  EXPECT_EQ(*stored, 7);  // untouched
}

TEST(Migrate, FailingMigrationRollsBackToThePreviousVersion) {
  TempDir dir;
  WriteFile(dir.File("0001_init.sql"), kInit);
  // The first statement would work; the second fails: neither may remain.
  WriteFile(dir.File("0002_broken.sql"),
            "ALTER TABLE things ADD COLUMN colour TEXT;\nCREATE TABLEX oops (x);\n");
  std::unique_ptr<Db> db = MustOpen(dir.File("broken.db"));
  ASSERT_NE(db, nullptr);
  StatusOr<int> version = Migrate(db.get(), MustLoad(dir.path()));
  ASSERT_FALSE(version.ok());
  EXPECT_NE(version.status().ToString().find("0002_broken.sql"), std::string::npos)
      << version.status().ToString();
  StatusOr<int> stored = SchemaVersion(db.get());
  ASSERT_OK(stored.status());
  EXPECT_EQ(*stored, 1);
  EXPECT_FALSE(HasColumn(db.get(), "things", "colour"));
  EXPECT_EQ(CountRows(db.get(), "schema_migrations"), 1);
  // The database stays usable.
  EXPECT_OK(db->Run("INSERT INTO things (name) VALUES ('x')").status());
}

TEST(Migrate, HandBuiltListsMustBeOrdered) {
  std::unique_ptr<Db> db = MustOpen(":memory:");
  ASSERT_NE(db, nullptr);
  const std::vector<Migration> out_of_order = {{2, "0002_b.sql", kAddColumn},
                                               {1, "0001_a.sql", kInit}};
  EXPECT_EQ(Migrate(db.get(), out_of_order).status().code(), StatusCode::kInvalidArgument);
  StatusOr<int> stored = SchemaVersion(db.get());
  ASSERT_OK(stored.status());
  EXPECT_EQ(*stored, 0);
}

}  // namespace
}  // namespace server
