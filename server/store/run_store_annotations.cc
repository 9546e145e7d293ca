// Tags and notes on runs: what researchers write on them, kept beside the run's own record.
#include <algorithm>
#include <set>

#include "server/store/run_store.h"
#include "server/store/run_store_internal.h"

namespace server {

using engine::Status;
using engine::StatusOr;
using store_internal::RequireRun;

namespace {

bool AlphaNumeric(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
}

bool TagChar(char c) {
  return AlphaNumeric(c) || c == '.' || c == '_' || c == ':' || c == '+' || c == '-';
}

}  // namespace

Status ValidateRunAnnotation(const RunAnnotation& annotation) {
  if (annotation.tags) {
    const std::vector<std::string>& tags = *annotation.tags;
    if (static_cast<int>(tags.size()) > kMaxRunTags)
      return Status::InvalidArgument("tags", "at most " + std::to_string(kMaxRunTags) + " tags");
    for (size_t i = 0; i < tags.size(); ++i) {
      const std::string field = "tags[" + std::to_string(i) + "]";
      const std::string& tag = tags[i];
      if (tag.empty() || static_cast<int>(tag.size()) > kMaxTagChars)
        return Status::InvalidArgument(
            field, "must be 1 to " + std::to_string(kMaxTagChars) + " characters");
      if (!AlphaNumeric(tag.front()) || !std::all_of(tag.begin(), tag.end(), TagChar))
        return Status::InvalidArgument(
            field, "must start with a letter or digit and hold only letters, digits and . _ : + -");
    }
  }
  if (annotation.note) {
    const std::string& note = *annotation.note;
    if (static_cast<int>(note.size()) > kMaxNoteBytes)
      return Status::InvalidArgument("note", "at most " + std::to_string(kMaxNoteBytes) + " bytes");
    for (unsigned char c : note) {
      if ((c < 0x20 && c != '\n' && c != '\t') || c == 0x7f)
        return Status::InvalidArgument("note", "holds a control character");
    }
  }
  return Status::Ok();
}

Status RunStore::AnnotateRun(int64_t run_id, const RunAnnotation& annotation) {
  ENGINE_RETURN_IF_ERROR(ValidateRunAnnotation(annotation));
  const VersionBump bump{&version_};
  return db_->Transaction([&](Db* tx) -> Status {
    ENGINE_RETURN_IF_ERROR(RequireRun(tx, run_id));
    if (annotation.note) {
      StatusOr<int64_t> n =
          tx->Run("UPDATE runs SET note = ?1 WHERE id = ?2", {*annotation.note, run_id});
      if (!n.ok()) return n.status();
    }
    if (annotation.tags) {
      StatusOr<int64_t> cleared = tx->Run("DELETE FROM run_tags WHERE run_id = ?1", {run_id});
      if (!cleared.ok()) return cleared.status();
      const std::set<std::string> unique(annotation.tags->begin(), annotation.tags->end());
      for (const std::string& tag : unique) {
        StatusOr<int64_t> n =
            tx->Run("INSERT INTO run_tags (run_id, tag) VALUES (?1, ?2)", {run_id, tag});
        if (!n.ok()) return n.status();
      }
    }
    return Status::Ok();
  });
}

StatusOr<std::vector<std::pair<std::string, int64_t>>> RunStore::ListTags() {
  StatusOr<std::vector<DbRow>> rows =
      db_->Query("SELECT tag, COUNT(*) FROM run_tags GROUP BY tag ORDER BY tag", {});
  if (!rows.ok()) return rows.status();
  std::vector<std::pair<std::string, int64_t>> tags;
  tags.reserve(rows->size());
  for (const DbRow& r : *rows) tags.emplace_back(AsText(r[0]), AsInt(r[1]));
  return tags;
}

}  // namespace server
