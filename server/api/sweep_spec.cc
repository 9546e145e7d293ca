#include "server/api/sweep_spec.h"

#include <cstdint>
#include <set>
#include <utility>

namespace server {
namespace {

using engine::Status;
using engine::StatusOr;
using nlohmann::json;

Status Bad(const std::string& field, const std::string& message) {
  return Status::InvalidArgument(field, message);
}

// A key is a dotted path of config keys: lower-case words, as the configs spell them.
bool IsKeyPath(const std::string& key) {
  if (key.empty() || key.front() == '.' || key.back() == '.') return false;
  for (size_t i = 0; i < key.size(); ++i) {
    const char c = key[i];
    const bool word = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
    if (!word && !(c == '.' && key[i - 1] != '.')) return false;
  }
  return true;
}

Status ReadGrid(const json& grid, size_t max_points, size_t* points) {
  if (!grid.is_object() || grid.empty()) {
    return Bad("grid", "must be an object of at least one key, each a list of values");
  }
  *points = 1;
  for (const auto& [key, values] : grid.items()) {
    const std::string field = "grid." + key;
    if (!IsKeyPath(key))
      return Bad(field, "must be a config key or a dotted path (env.safety_margin_m)");
    if (!values.is_array() || values.empty()) return Bad(field, "must be a non-empty list");
    std::set<std::string> seen;
    for (size_t i = 0; i < values.size(); ++i) {
      if (!seen.insert(values[i].dump()).second) {
        return Bad(field + "[" + std::to_string(i) + "]", "repeats an earlier value");
      }
    }
    // Checked before multiplying on, so the product never overflows.
    if (values.size() > max_points / *points) {
      return Bad("grid", "has more than " + std::to_string(max_points) +
                             " points, the most this server runs in one sweep");
    }
    *points *= values.size();
  }
  return Status::Ok();
}

std::string PointName(const std::string& sweep_name, const json& values) {
  std::string name = sweep_name;
  for (const auto& [key, v] : values.items()) {
    name += " " + key + "=" + (v.is_string() ? v.get<std::string>() : v.dump());
  }
  if (name.size() > kMaxJobNameChars) name.resize(kMaxJobNameChars);
  return name;
}

// The point at the mixed-radix index `at` (one digit per grid key, in key order).
StatusOr<SweepPoint> MakePoint(const SweepPlan& plan, const std::vector<size_t>& at) {
  SweepPoint point;
  point.values = json::object();
  json config = plan.base;
  size_t axis = 0;
  for (const auto& [key, values] : plan.grid.items()) {
    const json& value = values[at[axis++]];
    ENGINE_RETURN_IF_ERROR(SetAtPath(key, value, &config));
    point.values[key] = value;
  }
  json body = {{"kind", plan.kind},
               {"name", PointName(plan.name, point.values)},
               {"config", config},
               {"executor", plan.executor}};
  if (!plan.resources.is_null()) body["resources"] = plan.resources;
  StatusOr<JobRequest> request = ParseJobRequest(body.dump());
  if (!request.ok()) {
    const Status& s = request.status();
    return Bad(SweepField(s.field(), s.message(), plan.grid, point.values), s.message());
  }
  point.request = std::move(request.value());
  return point;
}

}  // namespace

std::string SweepField(const std::string& job_field, const std::string& message, const json& grid,
                       const json& values) {
  if (job_field.rfind("config.", 0) != 0) return job_field;
  const std::string config_field = job_field.substr(7);
  for (const auto& [key, axis] : grid.items()) {
    const bool hit = config_field == key || config_field.rfind(key + ".", 0) == 0 ||
                     config_field.rfind(key + "[", 0) == 0;
    if (!hit) continue;
    if (message == "unknown field") return "grid." + key;
    for (size_t i = 0; i < axis.size(); ++i) {
      if (axis[i] == values.value(key, json()))
        return "grid." + key + "[" + std::to_string(i) + "]";
    }
    return "grid." + key;
  }
  return "base." + config_field;
}

Status SetAtPath(const std::string& key, const json& value, json* config) {
  json* at = config;
  size_t start = 0;
  for (size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.', start)) {
    const std::string step = key.substr(start, dot - start);
    json& next = (*at)[step];
    if (next.is_null()) next = json::object();
    if (!next.is_object()) {
      return Bad("grid." + key, "base." + key.substr(0, dot) + " is not an object");
    }
    at = &next;
    start = dot + 1;
  }
  (*at)[key.substr(start)] = value;
  return Status::Ok();
}

StatusOr<SweepPlan> PlanSweep(const std::string& body, size_t max_points) {
  const json doc = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return Bad("body", "is not valid JSON");
  if (!doc.is_object()) return Bad("body", "must be a JSON object");
  SweepPlan plan;
  plan.executor = "local";
  plan.base = json::object();
  for (const auto& [key, v] : doc.items()) {
    if (key == "kind") {
      if (!v.is_string() || (v != "train" && v != "eval")) {
        return Bad("kind", "must be \"train\" or \"eval\"");
      }
      plan.kind = v.get<std::string>();
    } else if (key == "name") {
      if (!v.is_string() || v.get<std::string>().empty() ||
          v.get<std::string>().size() > kMaxSweepNameChars) {
        return Bad("name", "must be a string of 1 to " + std::to_string(kMaxSweepNameChars) +
                               " characters");
      }
      plan.name = v.get<std::string>();
    } else if (key == "base") {
      if (!v.is_object()) return Bad("base", "must be a config object");
      plan.base = v;
    } else if (key == "grid") {
      plan.grid = v;
    } else if (key == "executor") {
      if (!v.is_string() || (v != "local" && v != "slurm")) {
        return Bad("executor", "must be \"local\" or \"slurm\"");
      }
      plan.executor = v.get<std::string>();
    } else if (key == "resources") {
      plan.resources = v;
    } else {
      return key.empty() ? Bad("body", "has an empty key") : Bad(key, "unknown field");
    }
  }
  if (plan.kind.empty()) return Bad("kind", "is required");
  if (plan.name.empty()) plan.name = plan.kind + " sweep";
  ENGINE_RETURN_IF_ERROR(CheckExecutor(plan.kind, plan.executor, plan.resources));
  size_t points = 0;
  ENGINE_RETURN_IF_ERROR(ReadGrid(plan.grid, max_points, &points));

  std::vector<size_t> sizes;
  for (const auto& [key, values] : plan.grid.items()) sizes.push_back(values.size());
  std::vector<size_t> at(sizes.size(), 0);
  plan.points.reserve(points);
  for (size_t p = 0; p < points; ++p) {
    StatusOr<SweepPoint> point = MakePoint(plan, at);
    if (!point.ok()) return point.status();
    plan.points.push_back(std::move(point.value()));
    for (size_t axis = at.size(); axis-- > 0;) {  // the next index: the last key varies fastest
      if (++at[axis] < sizes[axis]) break;
      at[axis] = 0;
    }
  }
  return plan;
}

}  // namespace server
