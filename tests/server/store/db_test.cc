#include "server/store/db.h"

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/store/store_test_util.h"

namespace server {
namespace {

using engine::Status;
using engine::StatusCode;
using engine::StatusOr;
using testing_util::TempDir;

std::unique_ptr<Db> MustOpen(const std::string& path) {
  StatusOr<std::unique_ptr<Db>> db = Db::Open(path);
  EXPECT_TRUE(db.ok()) << db.status().ToString();
  return db.ok() ? std::move(*db) : nullptr;
}

TEST(Db, FileDatabaseIsInWalModeWithForeignKeys) {
  TempDir dir;
  std::unique_ptr<Db> db = MustOpen(dir.File("wal.db"));
  ASSERT_NE(db, nullptr);
  StatusOr<std::vector<DbRow>> mode = db->Query("PRAGMA journal_mode");
  ASSERT_OK(mode.status());
  EXPECT_EQ(AsText(mode->at(0)[0]), "wal");
  StatusOr<std::vector<DbRow>> fk = db->Query("PRAGMA foreign_keys");
  ASSERT_OK(fk.status());
  EXPECT_EQ(AsInt(fk->at(0)[0]), 1);
  StatusOr<std::vector<DbRow>> sync = db->Query("PRAGMA synchronous");
  ASSERT_OK(sync.status());
  EXPECT_EQ(AsInt(sync->at(0)[0]), 1);  // NORMAL
  StatusOr<std::vector<DbRow>> busy = db->Query("PRAGMA busy_timeout");
  ASSERT_OK(busy.status());
  EXPECT_EQ(AsInt(busy->at(0)[0]), 5000);
  EXPECT_TRUE(std::filesystem::exists(dir.File("wal.db")));
}

TEST(Db, OpenInMissingFolderIsIoError) {
  TempDir dir;
  StatusOr<std::unique_ptr<Db>> db = Db::Open(dir.File("no/such/folder/x.db"));
  ASSERT_FALSE(db.ok());
  EXPECT_EQ(db.status().code(), StatusCode::kIoError) << db.status().ToString();
}

TEST(Db, OpenNonDatabaseFileFails) {
  TempDir dir;
  {
    std::FILE* f = std::fopen(dir.File("junk.db").c_str(), "wb");
    ASSERT_NE(f, nullptr);
    const std::string junk(4096, 'x');
    std::fwrite(junk.data(), 1, junk.size(), f);
    std::fclose(f);
  }
  StatusOr<std::unique_ptr<Db>> db = Db::Open(dir.File("junk.db"));
  EXPECT_FALSE(db.ok());
}

TEST(Db, BindsAndReadsEveryValueType) {
  std::unique_ptr<Db> db = MustOpen(":memory:");
  ASSERT_NE(db, nullptr);
  ASSERT_OK(db->Exec("CREATE TABLE v (a, b, c, d, e, f)"));
  const std::string text_with_nul("a\0b'\"", 5);
  const std::vector<uint8_t> blob = {0, 1, 2, 255};
  StatusOr<int64_t> changed = db->Run(
      "INSERT INTO v VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
      {nullptr, int64_t{-9007199254740993}, 0.125, text_with_nul, blob, std::vector<uint8_t>{}});
  ASSERT_OK(changed.status());
  EXPECT_EQ(*changed, 1);
  StatusOr<std::vector<DbRow>> rows = db->Query("SELECT a, b, c, d, e, f, typeof(f) FROM v");
  ASSERT_OK(rows.status());
  ASSERT_EQ(rows->size(), 1u);
  const DbRow& r = rows->front();
  EXPECT_TRUE(IsNull(r[0]));
  EXPECT_EQ(AsInt(r[1]), -9007199254740993);
  EXPECT_EQ(AsDouble(r[2]), 0.125);
  EXPECT_EQ(AsText(r[3]), text_with_nul);
  EXPECT_EQ(AsBlob(r[4]), blob);
  EXPECT_TRUE(AsBlob(r[5]).empty());
  EXPECT_EQ(AsText(r[6]), "blob");  // an empty blob stays a blob, not NULL
  // Wrong types give the fallback.
  EXPECT_EQ(AsInt(r[3], 7), 7);
  EXPECT_EQ(AsDouble(r[0], 1.5), 1.5);
  EXPECT_EQ(AsText(r[1]), "");
}

TEST(Db, CachedStatementsRebindEachCall) {
  std::unique_ptr<Db> db = MustOpen(":memory:");
  ASSERT_NE(db, nullptr);
  ASSERT_OK(db->Exec("CREATE TABLE t (k INTEGER PRIMARY KEY, v TEXT)"));
  for (int64_t k = 1; k <= 50; ++k) {
    ASSERT_OK(
        db->Run("INSERT INTO t (k, v) VALUES (?1, ?2)", {k, "v" + std::to_string(k)}).status());
  }
  StatusOr<std::vector<DbRow>> rows = db->Query("SELECT v FROM t WHERE k = ?1", {int64_t{42}});
  ASSERT_OK(rows.status());
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ(AsText(rows->at(0)[0]), "v42");
  rows = db->Query("SELECT v FROM t WHERE k = ?1", {int64_t{7}});
  ASSERT_OK(rows.status());
  EXPECT_EQ(AsText(rows->at(0)[0]), "v7");
}

TEST(Db, RefusesScriptsAndWrongParameterCounts) {
  std::unique_ptr<Db> db = MustOpen(":memory:");
  ASSERT_NE(db, nullptr);
  ASSERT_OK(db->Exec("CREATE TABLE t (x)"));
  EXPECT_FALSE(db->Query("SELECT 1; DROP TABLE t").ok());
  EXPECT_FALSE(db->Run("INSERT INTO t VALUES (?1)", {}).ok());
  EXPECT_FALSE(db->Run("INSERT INTO t VALUES (?1)", {int64_t{1}, int64_t{2}}).ok());
  StatusOr<std::vector<DbRow>> syntax = db->Query("SELEKT 1");
  ASSERT_FALSE(syntax.ok());
  EXPECT_NE(syntax.status().message().find("syntax"), std::string::npos)
      << syntax.status().ToString();
  EXPECT_OK(db->Query("SELECT COUNT(*) FROM t").status());  // the table survived
}

TEST(Db, ConstraintViolationsMapToCallerErrors) {
  std::unique_ptr<Db> db = MustOpen(":memory:");
  ASSERT_NE(db, nullptr);
  ASSERT_OK(
      db->Exec("CREATE TABLE p (id INTEGER PRIMARY KEY, v INTEGER NOT NULL CHECK (v > 0));"
               "CREATE TABLE c (p INTEGER REFERENCES p(id));"));
  ASSERT_OK(db->Run("INSERT INTO p VALUES (1, 1)").status());
  EXPECT_EQ(db->Run("INSERT INTO p VALUES (2, 0)").status().code(),
            StatusCode::kInvalidArgument);  // CHECK
  EXPECT_EQ(db->Run("INSERT INTO p VALUES (3, NULL)").status().code(),
            StatusCode::kInvalidArgument);  // NOT NULL
  EXPECT_EQ(db->Run("INSERT INTO p VALUES (1, 5)").status().code(),
            StatusCode::kFailedPrecondition);  // primary key
  EXPECT_EQ(db->Run("INSERT INTO c VALUES (99)").status().code(),
            StatusCode::kFailedPrecondition);  // foreign key
}

TEST(Db, TransactionCommitsOrRollsBack) {
  std::unique_ptr<Db> db = MustOpen(":memory:");
  ASSERT_NE(db, nullptr);
  ASSERT_OK(db->Exec("CREATE TABLE t (x INTEGER)"));
  ASSERT_OK(db->Transaction([](Db* tx) { return tx->Run("INSERT INTO t VALUES (1)").status(); }));
  Status failed = db->Transaction([](Db* tx) -> Status {
    ENGINE_RETURN_IF_ERROR(tx->Run("INSERT INTO t VALUES (2)").status());
    return Status::Internal("boom");
  });
  EXPECT_EQ(failed.code(), StatusCode::kInternal);
  Status thrown = db->Transaction([](Db* tx) -> Status {
    ENGINE_RETURN_IF_ERROR(tx->Run("INSERT INTO t VALUES (3)").status());
    throw std::runtime_error("thrown");
  });
  EXPECT_EQ(thrown.code(), StatusCode::kInternal);
  StatusOr<std::vector<DbRow>> rows = db->Query("SELECT x FROM t ORDER BY x");
  ASSERT_OK(rows.status());
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ(AsInt(rows->at(0)[0]), 1);
  // The Db is usable again after both failures.
  EXPECT_OK(db->Transaction([](Db* tx) { return tx->Run("INSERT INTO t VALUES (4)").status(); }));
}

TEST(Db, ReadTransactionSeesOneSnapshotAndTakesNoWriteLock) {
  TempDir dir;
  std::unique_ptr<Db> db = MustOpen(dir.File("read.db"));
  std::unique_ptr<Db> writer = MustOpen(dir.File("read.db"));
  ASSERT_NE(db, nullptr);
  ASSERT_NE(writer, nullptr);
  ASSERT_OK(db->Exec("CREATE TABLE t (x INTEGER)"));
  ASSERT_OK(db->Run("INSERT INTO t VALUES (1)").status());
  int64_t first = -1, second = -1;
  Status status = db->ReadTransaction([&](Db* tx) -> Status {
    first = AsInt(tx->Query("SELECT COUNT(*) FROM t")->at(0)[0]);
    // Another connection commits meanwhile: it is not blocked (no write lock held here), and
    // this transaction keeps seeing its snapshot.
    ENGINE_RETURN_IF_ERROR(writer->Run("INSERT INTO t VALUES (2)").status());
    second = AsInt(tx->Query("SELECT COUNT(*) FROM t")->at(0)[0]);
    return Status::Ok();
  });
  ASSERT_OK(status);
  EXPECT_EQ(first, 1);
  EXPECT_EQ(second, 1);
  EXPECT_EQ(AsInt(db->Query("SELECT COUNT(*) FROM t")->at(0)[0]), 2);  // the snapshot ended
  // A failing body reports its error and leaves the Db usable.
  EXPECT_EQ(db->ReadTransaction([](Db*) { return Status::Internal("boom"); }).code(),
            StatusCode::kInternal);
  EXPECT_OK(db->Run("INSERT INTO t VALUES (3)").status());
}

TEST(Db, NestedTransactionRunsInsideTheOuterOne) {
  TempDir dir;
  std::unique_ptr<Db> db = MustOpen(dir.File("nested.db"));
  ASSERT_NE(db, nullptr);
  ASSERT_OK(db->Exec("CREATE TABLE t (x INTEGER)"));
  Status status = db->Transaction([](Db* tx) -> Status {
    ENGINE_RETURN_IF_ERROR(tx->Run("INSERT INTO t VALUES (1)").status());
    ENGINE_RETURN_IF_ERROR(tx->Transaction([](Db* inner) {  // no nested BEGIN: no error
      return inner->Run("INSERT INTO t VALUES (2)").status();
    }));
    return Status::FailedPrecondition("undo both");
  });
  EXPECT_EQ(status.code(), StatusCode::kFailedPrecondition);
  StatusOr<std::vector<DbRow>> rows = db->Query("SELECT COUNT(*) FROM t");
  ASSERT_OK(rows.status());
  EXPECT_EQ(AsInt(rows->at(0)[0]), 0);
}

TEST(Db, BulkTransactionSuspendsForeignKeysOnlyWhileItRuns) {
  std::unique_ptr<Db> db = MustOpen(":memory:");
  ASSERT_NE(db, nullptr);
  ASSERT_OK(
      db->Exec("CREATE TABLE p (id INTEGER PRIMARY KEY);"
               "CREATE TABLE c (p INTEGER REFERENCES p(id));"));
  auto foreign_keys = [&db]() {
    StatusOr<std::vector<DbRow>> rows = db->Query("PRAGMA foreign_keys");
    return rows.ok() ? AsInt(rows->at(0)[0]) : -1;
  };
  int64_t inside = -1;
  ASSERT_OK(db->BulkTransaction([&](Db* tx) {
    inside = foreign_keys();
    return tx->Run("INSERT INTO c VALUES (1)").status();  // unchecked here
  }));
  EXPECT_EQ(inside, 0);
  EXPECT_EQ(foreign_keys(), 1);
  EXPECT_EQ(db->BulkTransaction([](Db*) { return Status::Internal("x"); }).code(),
            StatusCode::kInternal);
  EXPECT_EQ(foreign_keys(), 1);  // restored after a failure too
  EXPECT_EQ(db->Run("INSERT INTO c VALUES (2)").status().code(), StatusCode::kFailedPrecondition);
  // Nested in a plain transaction the checks stay on.
  ASSERT_OK(db->Transaction([&](Db* tx) {
    return tx->BulkTransaction([&](Db*) {
      inside = foreign_keys();
      return Status::Ok();
    });
  }));
  EXPECT_EQ(inside, 1);
}

TEST(Db, WritesAreVisibleToASecondConnection) {
  TempDir dir;
  std::unique_ptr<Db> writer = MustOpen(dir.File("shared.db"));
  std::unique_ptr<Db> reader = MustOpen(dir.File("shared.db"));
  ASSERT_NE(writer, nullptr);
  ASSERT_NE(reader, nullptr);
  ASSERT_OK(writer->Exec("CREATE TABLE t (x INTEGER)"));
  ASSERT_OK(writer->Run("INSERT INTO t VALUES (5)").status());
  StatusOr<std::vector<DbRow>> rows = reader->Query("SELECT x FROM t");
  ASSERT_OK(rows.status());
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ(AsInt(rows->at(0)[0]), 5);
}

}  // namespace
}  // namespace server
