#include "server/store/db.h"

#include <cctype>
#include <exception>
#include <utility>

#include <sqlite3.h>

namespace server {

using engine::Status;
using engine::StatusOr;

namespace {

// Statements kept prepared at most; past this the cache is emptied (our SQL is a fixed set of
// texts, so only callers building many distinct texts ever reach it).
constexpr size_t kMaxCachedStatements = 256;

// SQLite's result code and message as a Status: constraint failures are the caller's (bad input
// or the wrong moment), I/O and locking are the system's, corruption is Corrupt, the rest
// (syntax errors, misuse) are bugs.
Status SqliteStatus(int rc, const std::string& message) {
  switch (rc) {
    case SQLITE_CONSTRAINT_CHECK:
    case SQLITE_CONSTRAINT_NOTNULL:
    case SQLITE_CONSTRAINT_DATATYPE:
      return Status::InvalidArgument("", "constraint failed: " + message);
    case SQLITE_CONSTRAINT_FOREIGNKEY:
    case SQLITE_CONSTRAINT_PRIMARYKEY:
    case SQLITE_CONSTRAINT_UNIQUE:
      return Status::FailedPrecondition("constraint failed: " + message);
    default:
      break;
  }
  switch (rc & 0xff) {
    case SQLITE_CONSTRAINT:
      return Status::InvalidArgument("", "constraint failed: " + message);
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return Status::Corrupt(message);
    case SQLITE_IOERR:
    case SQLITE_FULL:
    case SQLITE_CANTOPEN:
    case SQLITE_READONLY:
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
    case SQLITE_PERM:
    case SQLITE_PROTOCOL:
      return Status::IoError(message);
    default:
      return Status::Internal(message);
  }
}

Status HandleStatus(sqlite3* handle, int rc, const std::string& context) {
  std::string message = context;
  if (!message.empty()) message += ": ";
  message += handle != nullptr ? sqlite3_errmsg(handle) : sqlite3_errstr(rc);
  return SqliteStatus(handle != nullptr ? sqlite3_extended_errcode(handle) : rc, message);
}

bool OnlySpace(const char* text) {
  for (; *text != '\0'; ++text) {
    if (!std::isspace(static_cast<unsigned char>(*text))) return false;
  }
  return true;
}

int Bind(sqlite3_stmt* stmt, int index, const DbValue& value) {
  // SQLITE_STATIC: the values outlive the statement's use (bindings are cleared before return).
  switch (value.index()) {
    case 0:
      return sqlite3_bind_null(stmt, index);
    case 1:
      return sqlite3_bind_int64(stmt, index, std::get<int64_t>(value));
    case 2:
      return sqlite3_bind_double(stmt, index, std::get<double>(value));
    case 3: {
      const std::string& text = std::get<std::string>(value);
      return sqlite3_bind_text64(stmt, index, text.data(), text.size(), SQLITE_STATIC, SQLITE_UTF8);
    }
    default: {
      const std::vector<uint8_t>& blob = std::get<std::vector<uint8_t>>(value);
      // An empty vector may have no data pointer, which SQLite would store as NULL.
      if (blob.empty()) return sqlite3_bind_zeroblob(stmt, index, 0);
      return sqlite3_bind_blob64(stmt, index, blob.data(), blob.size(), SQLITE_STATIC);
    }
  }
}

DbValue Column(sqlite3_stmt* stmt, int i) {
  switch (sqlite3_column_type(stmt, i)) {
    case SQLITE_INTEGER:
      return static_cast<int64_t>(sqlite3_column_int64(stmt, i));
    case SQLITE_FLOAT:
      return sqlite3_column_double(stmt, i);
    case SQLITE_TEXT: {
      const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt, i));
      return std::string(text, static_cast<size_t>(sqlite3_column_bytes(stmt, i)));
    }
    case SQLITE_BLOB: {
      const auto* data = static_cast<const uint8_t*>(sqlite3_column_blob(stmt, i));
      const int size = sqlite3_column_bytes(stmt, i);
      return std::vector<uint8_t>(data, data + size);
    }
    default:
      return nullptr;
  }
}

// Resets a cached statement on every way out of QueryLocked, so it is ready for the next use
// and holds no pointer into the caller's parameters.
class StatementReset {
 public:
  explicit StatementReset(sqlite3_stmt* stmt) : stmt_(stmt) {}
  ~StatementReset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  StatementReset(const StatementReset&) = delete;
  StatementReset& operator=(const StatementReset&) = delete;

 private:
  sqlite3_stmt* stmt_;
};

}  // namespace

StatusOr<std::unique_ptr<Db>> Db::Open(const std::string& path) {
  sqlite3* handle = nullptr;
  // NOMUTEX: the Db's own mutex serialises every use of the connection.
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(path.c_str(), &handle, flags, nullptr);
  if (rc != SQLITE_OK) {
    Status status = HandleStatus(handle, rc, "open " + path);
    sqlite3_close_v2(handle);  // a failed open may still allocate a handle; null is harmless
    return Status::IoError(status.message());
  }
  sqlite3_extended_result_codes(handle, 1);
  std::unique_ptr<Db> db(new Db(handle, path));

  // journal_mode answers with the mode it ended in: "memory" for in-memory databases, "wal" for
  // files unless the file system cannot do WAL (then we refuse: readers would block the writer).
  StatusOr<std::vector<DbRow>> mode = db->Query("PRAGMA journal_mode=WAL");
  if (!mode.ok()) return mode.status();
  const std::string got = mode->empty() || mode->front().empty() ? "" : AsText(mode->front()[0]);
  const char* file = sqlite3_db_filename(handle, "main");
  const bool in_memory = file == nullptr || file[0] == '\0';
  if (!in_memory && got != "wal") {
    return Status::IoError("open " + path + ": journal_mode is '" + got + "', WAL is required");
  }
  ENGINE_RETURN_IF_ERROR(db->Exec("PRAGMA foreign_keys=ON; PRAGMA synchronous=NORMAL;"));
  const int busy_rc = sqlite3_busy_timeout(handle, 5000);
  if (busy_rc != SQLITE_OK) return HandleStatus(handle, busy_rc, "busy_timeout");
  StatusOr<std::vector<DbRow>> fk = db->Query("PRAGMA foreign_keys");
  if (!fk.ok()) return fk.status();
  if (fk->empty() || AsInt(fk->front()[0]) != 1) {
    return Status::Internal("open " + path + ": this SQLite cannot enforce foreign keys");
  }
  return db;
}

Db::Db(sqlite3* handle, std::string path) : handle_(handle), path_(std::move(path)) {}

Db::~Db() {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  for (auto& entry : statements_) sqlite3_finalize(entry.second);
  statements_.clear();
  sqlite3_close_v2(handle_);
}

Status Db::Exec(const std::string& sql) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  char* error = nullptr;
  const int rc = sqlite3_exec(handle_, sql.c_str(), nullptr, nullptr, &error);
  if (rc == SQLITE_OK) return Status::Ok();
  const std::string message = error != nullptr ? error : sqlite3_errstr(rc);
  sqlite3_free(error);
  return SqliteStatus(sqlite3_extended_errcode(handle_), message);
}

StatusOr<sqlite3_stmt*> Db::PrepareLocked(const std::string& sql) {
  auto it = statements_.find(sql);
  if (it != statements_.end()) return it->second;
  if (statements_.size() >= kMaxCachedStatements) {
    // No statement is in use between calls (each is reset before its call returns).
    for (auto& entry : statements_) sqlite3_finalize(entry.second);
    statements_.clear();
  }
  sqlite3_stmt* stmt = nullptr;
  const char* tail = nullptr;
  const int rc = sqlite3_prepare_v3(handle_, sql.c_str(), static_cast<int>(sql.size() + 1),
                                    SQLITE_PREPARE_PERSISTENT, &stmt, &tail);
  if (rc != SQLITE_OK) return HandleStatus(handle_, rc, "prepare");
  if (stmt == nullptr) return Status::InvalidArgument("sql", "no statement in '" + sql + "'");
  if (tail != nullptr && !OnlySpace(tail)) {
    sqlite3_finalize(stmt);
    return Status::InvalidArgument("sql", "one statement at a time (use Exec for scripts)");
  }
  statements_.emplace(sql, stmt);
  return stmt;
}

StatusOr<std::vector<DbRow>> Db::QueryLocked(const std::string& sql,
                                             const std::vector<DbValue>& params, int64_t* changes) {
  StatusOr<sqlite3_stmt*> prepared = PrepareLocked(sql);
  if (!prepared.ok()) return prepared.status();
  sqlite3_stmt* stmt = *prepared;
  StatementReset reset(stmt);
  const int expected = sqlite3_bind_parameter_count(stmt);
  if (static_cast<size_t>(expected) != params.size()) {
    return Status::Internal("statement wants " + std::to_string(expected) + " parameters, got " +
                            std::to_string(params.size()) + ": " + sql);
  }
  for (size_t i = 0; i < params.size(); ++i) {
    const int rc = Bind(stmt, static_cast<int>(i + 1), params[i]);
    if (rc != SQLITE_OK) return HandleStatus(handle_, rc, "bind");
  }
  std::vector<DbRow> rows;
  const int columns = sqlite3_column_count(stmt);
  for (;;) {
    const int rc = sqlite3_step(stmt);
    if (rc == SQLITE_DONE) break;
    if (rc != SQLITE_ROW) return HandleStatus(handle_, rc, "");
    DbRow row;
    row.reserve(static_cast<size_t>(columns));
    for (int c = 0; c < columns; ++c) row.push_back(Column(stmt, c));
    rows.push_back(std::move(row));
  }
  if (changes != nullptr) *changes = sqlite3_changes64(handle_);
  return rows;
}

StatusOr<std::vector<DbRow>> Db::Query(const std::string& sql, const std::vector<DbValue>& params) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  return QueryLocked(sql, params, nullptr);
}

StatusOr<int64_t> Db::Run(const std::string& sql, const std::vector<DbValue>& params) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  int64_t changes = 0;
  StatusOr<std::vector<DbRow>> rows = QueryLocked(sql, params, &changes);
  if (!rows.ok()) return rows.status();
  return changes;
}

Status Db::RollbackLocked() {
  // Some errors (disk full, I/O) make SQLite roll back on its own; a ROLLBACK then would fail.
  if (sqlite3_get_autocommit(handle_) != 0) return Status::Ok();
  return Exec("ROLLBACK");
}

Status Db::Transaction(const std::function<Status(Db*)>& body) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (in_transaction_) return body(this);
  ENGINE_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
  in_transaction_ = true;
  Status status;
  try {
    status = body(this);
  } catch (const std::exception& e) {
    status = Status::Internal(std::string("exception in transaction: ") + e.what());
  } catch (...) {
    status = Status::Internal("unknown exception in transaction");
  }
  if (status.ok()) {
    status = Exec("COMMIT");
    if (status.ok()) {
      in_transaction_ = false;
      return status;
    }
  }
  RollbackLocked();  // the body's (or COMMIT's) error is the one worth reporting
  in_transaction_ = false;
  return status;
}

Status Db::ReadTransaction(const std::function<Status(Db*)>& body) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (in_transaction_) return body(this);
  ENGINE_RETURN_IF_ERROR(Exec("BEGIN DEFERRED"));
  in_transaction_ = true;
  Status status;
  try {
    status = body(this);
  } catch (const std::exception& e) {
    status = Status::Internal(std::string("exception in read transaction: ") + e.what());
  }
  // Nothing was written: ending it cannot lose data, only release the snapshot.
  const Status ended = Exec("COMMIT");
  if (!ended.ok()) RollbackLocked();
  in_transaction_ = false;
  return status.ok() ? ended : status;
}

Status Db::BulkTransaction(const std::function<Status(Db*)>& body) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (in_transaction_) return body(this);  // the pragma is a no-op inside a transaction
  ENGINE_RETURN_IF_ERROR(Exec("PRAGMA foreign_keys=OFF"));
  Status status = Transaction(body);
  Status restored = Exec("PRAGMA foreign_keys=ON");
  return status.ok() ? restored : status;
}

int64_t Db::LastInsertId() {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  return sqlite3_last_insert_rowid(handle_);
}

int64_t AsInt(const DbValue& v, int64_t fallback) {
  if (const auto* i = std::get_if<int64_t>(&v)) return *i;
  return fallback;
}

double AsDouble(const DbValue& v, double fallback) {
  if (const auto* d = std::get_if<double>(&v)) return *d;
  if (const auto* i = std::get_if<int64_t>(&v)) return static_cast<double>(*i);
  return fallback;
}

std::string AsText(const DbValue& v) {
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  return {};
}

std::vector<uint8_t> AsBlob(const DbValue& v) {
  if (const auto* b = std::get_if<std::vector<uint8_t>>(&v)) return *b;
  return {};
}

bool IsNull(const DbValue& v) { return std::holds_alternative<std::nullptr_t>(v); }

}  // namespace server
