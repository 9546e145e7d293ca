#include "server/store/migrate.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "server/store/run_store.h"

namespace server {

using engine::Status;
using engine::StatusOr;

namespace {

// "NNNN_name.sql" -> NNNN; -1 when the name has another shape.
int VersionOf(const std::string& file) {
  const std::string suffix = ".sql";
  if (file.size() < 4 + 1 + 1 + suffix.size()) return -1;  // NNNN_x.sql at least
  if (file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0) return -1;
  for (int i = 0; i < 4; ++i) {
    if (!std::isdigit(static_cast<unsigned char>(file[static_cast<size_t>(i)]))) return -1;
  }
  if (file[4] != '_') return -1;
  return std::stoi(file.substr(0, 4));
}

std::string Version4(int version) {
  std::string digits = std::to_string(version);
  return std::string(digits.size() < 4 ? 4 - digits.size() : 0, '0') + digits;
}

// Versions must be exactly 1, 2, ..., n in this order.
Status CheckSequence(const std::vector<Migration>& migrations) {
  for (size_t i = 0; i < migrations.size(); ++i) {
    const int expected = static_cast<int>(i) + 1;
    const Migration& m = migrations[i];
    if (m.version == expected) continue;
    if (i > 0 && m.version == migrations[i - 1].version) {
      return Status::InvalidArgument(m.name, "duplicate migration version " + Version4(m.version) +
                                                 " (also " + migrations[i - 1].name + ")");
    }
    return Status::InvalidArgument(
        m.name, "migration versions must run 1..n without gaps: expected " + Version4(expected) +
                    ", found " + Version4(m.version));
  }
  return Status::Ok();
}

}  // namespace

StatusOr<std::vector<Migration>> LoadMigrations(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    return Status::NotFound("migrations folder " + dir + " not found");
  std::vector<Migration> migrations;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const std::string file = it->path().filename().string();
    if (it->path().extension() != ".sql") continue;  // READMEs and editor files are not ours
    const int version = VersionOf(file);
    if (version < 0) {
      return Status::InvalidArgument(file, "migration files are named NNNN_name.sql (4 digits)");
    }
    std::ifstream in(it->path(), std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in && !in.eof()) return Status::IoError("cannot read " + it->path().string());
    migrations.push_back({version, file, text.str()});
  }
  if (ec) return Status::IoError("cannot list " + dir + ": " + ec.message());
  if (migrations.empty()) {
    return Status::InvalidArgument(dir, "no NNNN_name.sql migration files in this folder");
  }
  std::sort(migrations.begin(), migrations.end(), [](const Migration& a, const Migration& b) {
    return a.version != b.version ? a.version < b.version : a.name < b.name;
  });
  ENGINE_RETURN_IF_ERROR(CheckSequence(migrations));
  return migrations;
}

StatusOr<int> SchemaVersion(Db* db) {
  StatusOr<std::vector<DbRow>> rows = db->Query("PRAGMA user_version");
  if (!rows.ok()) return rows.status();
  if (rows->empty() || rows->front().empty()) return Status::Internal("no user_version");
  return static_cast<int>(AsInt(rows->front()[0]));
}

StatusOr<int> Migrate(Db* db, const std::vector<Migration>& migrations) {
  ENGINE_RETURN_IF_ERROR(CheckSequence(migrations));
  StatusOr<int> current = SchemaVersion(db);
  if (!current.ok()) return current.status();
  const int latest = static_cast<int>(migrations.size());
  if (*current > latest) {
    return Status::FailedPrecondition("database schema version " + std::to_string(*current) +
                                      " is newer than this build (" + std::to_string(latest) + ")");
  }
  for (const Migration& m : migrations) {
    if (m.version <= *current) continue;
    // The schema change, its record and the version move together or not at all. A migration
    // file must not contain BEGIN/COMMIT of its own.
    Status status = db->Transaction([&](Db* tx) -> Status {
      ENGINE_RETURN_IF_ERROR(tx->Exec(m.sql));
      StatusOr<int64_t> recorded =
          tx->Run("INSERT INTO schema_migrations (version, name, applied_at) VALUES (?1, ?2, ?3)",
                  {int64_t{m.version}, m.name, NowIso8601()});
      if (!recorded.ok()) return recorded.status();
      // A pragma takes no bound parameter; the version is our own integer, not input.
      return tx->Exec("PRAGMA user_version = " + std::to_string(m.version));
    });
    if (!status.ok()) {
      const std::string message = "migration " + m.name + ": " + status.message();
      switch (status.code()) {
        case engine::StatusCode::kInvalidArgument:
          return Status::InvalidArgument(m.name, status.message());
        case engine::StatusCode::kIoError:
          return Status::IoError(message);
        case engine::StatusCode::kCorrupt:
          return Status::Corrupt(message);
        case engine::StatusCode::kFailedPrecondition:
          return Status::FailedPrecondition(message);
        default:
          return Status::Internal(message);
      }
    }
    *current = m.version;
  }
  return *current;
}

}  // namespace server
