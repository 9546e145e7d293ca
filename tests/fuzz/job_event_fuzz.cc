// Job event lines (server/jobs/job_event.h): every line a child writes on stdout is read here
// once, where it enters the server. An accepted line must read back to the same type and row
// from its own data (what the store and the WebSocket receive), and its row must be the one its
// type feeds.
#include <cstddef>
#include <cstdint>
#include <variant>

#include "server/jobs/job_event.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using server::job_protocol::EventType;
  engine::StatusOr<server::JobEvent> event = server::ParseJobEvent(fuzz::Text(data, size));
  if (!event.ok()) {
    FUZZ_CHECK(!event.status().field().empty(), "a refusal names its field");
    return 0;
  }
  const std::string stored =
      event->data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  engine::StatusOr<server::JobEvent> again = server::ParseJobEvent(stored);
  FUZZ_CHECK(again.ok(), "the stored text of an accepted event reads again");
  FUZZ_CHECK(again->type == event->type && again->type_name == event->type_name, "the same type");
  FUZZ_CHECK(again->row.index() == event->row.index(), "the same kind of row");
  const bool feeds_table = !std::holds_alternative<std::monostate>(event->row);
  const EventType t = event->type;
  const bool table_type = t == EventType::kEpisode || t == EventType::kEvalEpisode ||
                          t == EventType::kHeldout || t == EventType::kTrajectory ||
                          t == EventType::kEvalRow;
  FUZZ_CHECK(feeds_table == table_type, "a row exactly for the types that feed a table");
  if (const auto* e = std::get_if<server::EvalEpisodeRow>(&event->row)) {
    FUZZ_CHECK(!e->columns.agent.empty() && e->columns.n_obs.has_value(),
               "an evaluation episode is keyed by agent and n_obs");
  }
  return 0;
}
