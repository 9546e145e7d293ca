// Helpers shared by run_store.cc and run_store_events.cc; not part of the store's interface.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/status.h"
#include "server/store/db.h"
#include "server/store/run_store.h"

namespace server {
namespace store_internal {

int Clamp(int value, int lo, int hi);
double UnixNow();  // seconds since the epoch
// `text` parsed as a JSON object, or InvalidArgument naming `field`.
engine::Status ParseObject(const std::string& text, const std::string& field, nlohmann::json* out);
// NotFound unless the run exists.
engine::Status RequireRun(Db* db, int64_t run_id);
// Rows of (seq, type, t, data).
std::vector<StoredEvent> EventsFromRows(const std::vector<DbRow>& rows);

}  // namespace store_internal
}  // namespace server
