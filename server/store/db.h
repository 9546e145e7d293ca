// Db: the only door to SQLite (the only file that includes sqlite3.h is db.cc). One connection,
// WAL mode, foreign keys on, a busy timeout; every call is serialised by the Db's own mutex, so a
// Db may be shared by threads. Errors come back as engine::Status with SQLite's message.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <variant>
#include <vector>

#include "engine/status.h"

struct sqlite3;
struct sqlite3_stmt;

namespace server {

// A bound parameter or a column value.
using DbValue = std::variant<std::nullptr_t, int64_t, double, std::string, std::vector<uint8_t>>;
using DbRow = std::vector<DbValue>;

class Db {
 public:
  // Opens (creating if needed) the database at `path` (":memory:" for tests) with
  // journal_mode=WAL (a file that cannot use WAL is refused: IoError), foreign_keys=ON,
  // busy_timeout=5000 ms and synchronous=NORMAL. IoError when the file cannot be opened,
  // Corrupt when it is not a database.
  static engine::StatusOr<std::unique_ptr<Db>> Open(const std::string& path);
  ~Db();
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;

  // Runs one or more statements without results (schema, pragmas).
  engine::Status Exec(const std::string& sql);
  // Runs one statement with `params` bound to ?1, ?2, ...; returns its rows. The statement is
  // prepared once per SQL text and cached, so hot paths should use fixed texts with bound values
  // (never user input pasted into SQL). Several statements: InvalidArgument; a parameter count
  // that does not match: Internal. Errors: CHECK / NOT NULL failures are InvalidArgument, UNIQUE /
  // PRIMARY KEY / FOREIGN KEY failures FailedPrecondition, I/O and locking IoError, a damaged
  // file Corrupt, anything else (syntax, missing table) Internal; messages are SQLite's.
  engine::StatusOr<std::vector<DbRow>> Query(const std::string& sql,
                                             const std::vector<DbValue>& params = {});
  // As Query for statements without rows; returns the number of changed rows.
  engine::StatusOr<int64_t> Run(const std::string& sql, const std::vector<DbValue>& params = {});
  // Runs `body` inside BEGIN IMMEDIATE ... COMMIT; rolls back if it returns an error (or throws:
  // the exception becomes Internal). The Db's mutex is held throughout, so the body sees a
  // consistent database. A Transaction inside a transaction just runs its body (no nested BEGIN,
  // no savepoint): its error rolls back only when the outermost body returns it.
  engine::Status Transaction(const std::function<engine::Status(Db*)>& body);
  // As Transaction, with foreign-key enforcement off until it ends. For bulk inserts whose parent
  // rows the body has checked itself inside the transaction (so they cannot vanish before the
  // COMMIT): SQLite then skips a parent lookup per row, and a statement inserting many rows needs
  // no statement journal. Inside another transaction it is just Transaction.
  engine::Status BulkTransaction(const std::function<engine::Status(Db*)>& body);
  // Runs `body` as one read transaction (BEGIN DEFERRED: no write lock, a consistent snapshot),
  // under the Db's mutex. For several reads that must describe the same moment (a page and its
  // total). Inside another transaction it just runs the body.
  engine::Status ReadTransaction(const std::function<engine::Status(Db*)>& body);
  int64_t LastInsertId();
  const std::string& path() const { return path_; }

 private:
  Db(sqlite3* handle, std::string path);
  engine::StatusOr<std::vector<DbRow>> QueryLocked(const std::string& sql,
                                                   const std::vector<DbValue>& params,
                                                   int64_t* changes);
  // The cached prepared statement for `sql` (prepared on first use; reset after every use).
  engine::StatusOr<sqlite3_stmt*> PrepareLocked(const std::string& sql);
  engine::Status RollbackLocked();

  sqlite3* handle_;
  std::string path_;
  std::recursive_mutex mutex_;
  bool in_transaction_ = false;                                // GUARDED_BY(mutex_)
  std::unordered_map<std::string, sqlite3_stmt*> statements_;  // GUARDED_BY(mutex_)
};

// Helpers to read typed values out of a row (wrong type -> the fallback; AsDouble also converts
// an integer).
int64_t AsInt(const DbValue& v, int64_t fallback = 0);
double AsDouble(const DbValue& v, double fallback = 0.0);
std::string AsText(const DbValue& v);
std::vector<uint8_t> AsBlob(const DbValue& v);
bool IsNull(const DbValue& v);

}  // namespace server
