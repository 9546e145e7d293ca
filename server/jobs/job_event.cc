#include "server/jobs/job_event.h"

#include <cstdint>
#include <limits>
#include <optional>
#include <utility>

namespace server {
namespace {

using engine::Status;
using engine::StatusOr;
using job_protocol::EventType;
using nlohmann::json;

// Typed reads of an event's fields. The first problem is kept as an InvalidArgument naming
// data.<key>; reads after it still return, so a row's fields read in one go.
class Fields {
 public:
  explicit Fields(const json& data) : data_(data) {}

  std::optional<int64_t> Integer(const char* key, bool required) {
    const json* v = Find(key, required);
    if (v == nullptr) return std::nullopt;
    if (v->is_number_unsigned()) {
      if (v->get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
        return Fail(key, "is out of range");
      }
      return static_cast<int64_t>(v->get<uint64_t>());
    }
    if (!v->is_number_integer()) return Fail(key, "must be an integer");
    return v->get<int64_t>();
  }
  std::optional<double> Number(const char* key, bool required) {
    const json* v = Find(key, required);
    if (v == nullptr) return std::nullopt;
    if (!v->is_number()) return Fail(key, "must be a number");
    return v->get<double>();
  }
  // Required text must not be empty.
  std::optional<std::string> Text(const char* key, bool required) {
    const json* v = Find(key, required);
    if (v == nullptr) return std::nullopt;
    if (!v->is_string()) return Fail(key, "must be a string");
    if (required && v->get_ref<const std::string&>().empty()) {
      return Fail(key, "must not be empty");
    }
    return v->get<std::string>();
  }
  void RequireArray(const char* key) {
    const json* v = Find(key, true);
    if (v != nullptr && !v->is_array()) Fail(key, "must be an array");
  }
  const Status& status() const { return status_; }

 private:
  const json* Find(const char* key, bool required) {
    const auto it = data_.find(key);
    if (it == data_.end() || it->is_null()) {
      if (required) Fail(key, "is required");
      return nullptr;
    }
    return &*it;
  }
  std::nullopt_t Fail(const char* key, const char* message) {
    if (status_.ok()) status_ = Status::InvalidArgument(std::string("data.") + key, message);
    return std::nullopt;
  }

  const json& data_;
  Status status_;
};

EpisodeColumns ReadEpisodeColumns(Fields* f, bool evaluation) {
  EpisodeColumns c;
  // An evaluation episode is keyed by (agent, n_obs, episode), a training one by its number.
  std::optional<std::string> agent = f->Text("agent", evaluation);
  c.n_obs = f->Integer("n_obs", evaluation);
  c.episode = f->Integer("episode", true).value_or(0);
  c.agent = agent.value_or("");
  c.episode_return = f->Number("return", false);
  c.outcome = f->Text("outcome", false);
  c.steps = f->Integer("steps", false);
  c.nav_time_s = f->Number("nav_time_s", false);
  c.mean_alpha = f->Number("mean_alpha", false);
  return c;
}

// A training episode's curves: every top-level number but the episode (its step).
std::vector<MetricValue> TrainingCurves(const json& data) {
  std::vector<MetricValue> values;
  for (const auto& [key, value] : data.items()) {
    if (value.is_number() && key != "episode") values.push_back({key, value.get<double>()});
  }
  return values;
}

// A held-out check's flat rates (success_nN, collision_nN, timeout_nN) beside the training
// curves, as heldout_<key> at the episode after which it ran.
std::vector<MetricValue> HeldoutRates(const json& data) {
  std::vector<MetricValue> values;
  for (const auto& [key, value] : data.items()) {
    const bool rate = key.rfind("success_n", 0) == 0 || key.rfind("collision_n", 0) == 0 ||
                      key.rfind("timeout_n", 0) == 0;
    if (rate && value.is_number()) values.push_back({"heldout_" + key, value.get<double>()});
  }
  return values;
}

StatusOr<EventRow> ReadRow(EventType type, const json& data) {
  Fields f(data);
  EventRow row;
  switch (type) {
    case EventType::kEpisode:
      row = TrainEpisodeRow{ReadEpisodeColumns(&f, false), TrainingCurves(data)};
      break;
    case EventType::kEvalEpisode:
      row = EvalEpisodeRow{ReadEpisodeColumns(&f, true)};
      break;
    case EventType::kHeldout:
      row = MetricPointsRow{f.Integer("episode", true).value_or(0), HeldoutRates(data)};
      break;
    case EventType::kTrajectory: {
      TrajectoryRow t;
      t.episode = f.Integer("episode", true).value_or(0);
      f.RequireArray("steps");
      if (data.contains("agent")) {  // an evaluation's: keyed like its episode
        t.agent = f.Text("agent", true);
        t.n_obs = f.Integer("n_obs", true).value_or(0);
      }
      row = std::move(t);
      break;
    }
    case EventType::kEvalRow: {
      EvalTableRow r;
      r.agent = f.Text("agent", true).value_or("");
      r.n_obs = f.Integer("n_obs", true).value_or(0);
      row = std::move(r);
      break;
    }
    default:
      break;
  }
  if (!f.status().ok()) return f.status();
  return row;
}

}  // namespace

StatusOr<JobEvent> ReadJobEvent(json object) {
  if (!object.is_object()) return Status::InvalidArgument("line", "must be a JSON object");
  const auto type = object.find("type");
  if (type == object.end() || !type->is_string() || type->get_ref<const std::string&>().empty()) {
    return Status::InvalidArgument("type", "must be a non-empty string");
  }
  JobEvent event;
  event.type_name = type->get<std::string>();
  event.type = job_protocol::ParseEventType(event.type_name);
  StatusOr<EventRow> row = ReadRow(event.type, object);
  if (!row.ok()) return row.status();
  event.row = std::move(*row);
  event.data = std::move(object);
  return event;
}

StatusOr<JobEvent> ParseJobEvent(std::string_view line) {
  json object = json::parse(line.begin(), line.end(), nullptr, /*allow_exceptions=*/false);
  if (object.is_discarded()) return Status::InvalidArgument("line", "is not valid JSON");
  return ReadJobEvent(std::move(object));
}

}  // namespace server
