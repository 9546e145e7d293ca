// JobEvent: one line of a job's stdout, read once where it enters the server: its type, its data
// as written, and the typed rows it adds to the store's tables (server/store/event_rows.h), so
// nothing downstream parses the line again.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "engine/status.h"
#include "server/jobs/job_protocol.h"
#include "server/store/event_rows.h"

namespace server {

struct JobEvent {
  job_protocol::EventType type = job_protocol::EventType::kUnknown;
  std::string type_name;  // as written: an unknown type keeps its own name
  nlohmann::json data;    // the line's object, "type" included
  EventRow row;           // std::monostate for the types that feed no table
};

// InvalidArgument naming what is wrong: "line" (not a JSON object), "type" (missing, not a
// string or empty), or "data.<key>" (a field the store's rows need: missing, of the wrong type
// or out of range). A null field counts as missing.
engine::StatusOr<JobEvent> ParseJobEvent(std::string_view line);
// The same, for an object already parsed.
engine::StatusOr<JobEvent> ReadJobEvent(nlohmann::json object);

}  // namespace server
