#include "lab/flight/flight_config.h"

#include <algorithm>
#include <cmath>
#include <regex>

#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "engine/json/field_table.h"
#include "engine/rl/eval_spec.h"
#include "engine/rl/risk.h"
#include "engine/rng.h"

namespace flight {
namespace {

using engine::Status;
using engine::json_fields::ApplyFields;
using engine::json_fields::Bool;
using engine::json_fields::BoolAt;
using engine::json_fields::Enum;
using engine::json_fields::Field;
using engine::json_fields::Number;
using engine::json_fields::NumberAt;
using engine::json_fields::ObjectSchema;
using engine::json_fields::WriteFields;
using nlohmann::json;

Status Bad(const std::string& field, const std::string& message) {
  return Status::InvalidArgument(field, message);
}

Status ParseDrone(const std::string& uri, const std::string& field) {
  if (uri == "sim") return Status::Ok();
  static const std::regex kUdp(R"(^udp://[A-Za-z0-9.\-]{1,253}:[0-9]{1,5}$)");
  static const std::regex kRadio(
      R"(^radio://[0-9A-Za-z]{1,32}(/[0-9]{1,3}(/(250K|1M|2M)(/[0-9A-Fa-f]{1,10})?)?)?(\?.*)?$)");
  if (std::regex_match(uri, kUdp)) {
    const int port = std::stoi(uri.substr(uri.rfind(':') + 1));
    if (port < 1 || port > 65535) return Bad(field, "port must be in [1, 65535]");
    return Status::Ok();
  }
  if (std::regex_match(uri, kRadio)) return Status::Ok();
  return Bad(field, "must be \"sim\", \"udp://HOST:PORT\" or \"radio://0/80/2M/E7E7E7E7E7\"");
}

using Fields = std::vector<Field<FlightJobConfig>>;

// The simulated drone's knobs (hw::SimDroneConfig), under "sim".
const std::vector<Field<hw::SimDroneConfig>>& SimFields() {
  using hw::SimDroneConfig;
  static const std::vector<Field<SimDroneConfig>> kFields = {
      Number("latency_s", &SimDroneConfig::command_latency_s, 0, hw::kSimMaxLatency_s),
      Number("tau_s", &SimDroneConfig::velocity_tau_s, 0, hw::kSimMaxVelocityTau_s),
      Number("range_noise_sd_m", &SimDroneConfig::range_noise_sd_m, 0, hw::kSimMaxNoiseSd_m),
      Number("range_dropout", &SimDroneConfig::range_dropout_prob, 0, 1),
      Number("position_noise_sd_m", &SimDroneConfig::position_noise_sd_m, 0, hw::kSimMaxNoiseSd_m),
      Number("battery_v", &SimDroneConfig::battery_v, 0, hw::kSimMaxBattery_v),
  };
  return kFields;
}

Field<FlightJobConfig> DroneField() {
  Field<FlightJobConfig> f;
  f.name = "drone";
  f.schema = {
      {"type", "string"},
      {"pattern", "^(sim|udp://[A-Za-z0-9.-]{1,253}:[0-9]{1,5}|radio://.+)$"},
      {"description", "sim, udp://HOST:PORT (port 1 to 65535) or radio://0/80/2M/E7E7E7E7E7"}};
  f.read = [](const json& v, FlightJobConfig* c, const std::string& path) -> Status {
    if (!v.is_string()) return Bad(path, "must be a string");
    ENGINE_RETURN_IF_ERROR(ParseDrone(v.get<std::string>(), path));
    c->drone = v.get<std::string>();
    return Status::Ok();
  };
  f.write = [](const FlightJobConfig& c, json* out) { (*out)["drone"] = c.drone; };
  return f;
}

Field<FlightJobConfig> MapField() {
  Field<FlightJobConfig> f;
  f.name = "map";
  f.schema = {{"type", "object"}, {"description", "the engine's map JSON, with scenario \"map\""}};
  f.read = [](const json& v, FlightJobConfig* c, const std::string& path) -> Status {
    if (!v.is_object()) return Bad(path, "must be a map object");
    c->map_json = v.dump();
    return Status::Ok();
  };
  f.write = [](const FlightJobConfig& c, json* out) {
    if (!c.map_json.empty()) (*out)["map"] = json::parse(c.map_json);
  };
  return f;
}

Field<FlightJobConfig> SimField() {
  Field<FlightJobConfig> f;
  f.name = "sim";
  f.schema = ObjectSchema(SimFields());
  f.read = [](const json& v, FlightJobConfig* c, const std::string& path) -> Status {
    if (!v.is_object()) return Bad(path, "must be an object");
    return ApplyFields(v, SimFields(), path + ".", &c->sim);
  };
  f.write = [](const FlightJobConfig& c, json* out) {
    (*out)["sim"] = WriteFields(c.sim, SimFields());
  };
  return f;
}

const Fields& FlightFields() {
  using C = FlightJobConfig;
  static const Fields kFields = {
      DroneField(),
      Enum("scenario", &C::scenario,
           std::vector<std::pair<std::string, std::string>>{{"representative", "representative"},
                                                            {"ushape", "ushape"},
                                                            {"training", "training"},
                                                            {"room1", "room1"},
                                                            {"room2", "room2"},
                                                            {"room3", "room3"},
                                                            {"map", "map"}}),
      MapField(),
      Number("seed", &C::seed, 0, static_cast<double>(engine::kMaxJsonSeed)),
      Bool("art", &C::art),
      Number("alpha", &C::alpha, kMinFlightAlpha, 1),
      Number("eta", &C::eta, 0, engine::kEwafEtaMax, /*lo_open=*/true,
             [](const C& c) { return c.eta >= 0.0f; }),
      NumberAt<C, float>(
          "height_m", [](auto& c) -> auto& { return c.session.height_m; }, 0.2, 2),
      NumberAt<C, int>(
          "max_steps", [](auto& c) -> auto& { return c.session.limits.max_steps; }, 1, 100000),
      NumberAt<C, float>(
          "lease_s", [](auto& c) -> auto& { return c.session.limits.lease_s; }, 0, 60),
      NumberAt<C, double>(
          "time_scale", [](auto& c) -> auto& { return c.session.time_scale; }, hw::kSimMinTimeScale,
          hw::kSimMaxTimeScale),
      BoolAt<C>(
          "require_decks", [](auto& c) -> auto& { return c.session.require_decks; }),
      SimField(),
  };
  return kFields;
}

}  // namespace

nlohmann::json FlightJobConfigSchema() {
  json schema = ObjectSchema(FlightFields());
  schema["properties"]["lease_s"]["description"] = "0 (no lease) or in [0.2, 60]";
  schema["properties"]["time_scale"]["description"] = "sim only: a real drone flies in real time";
  return schema;
}

engine::StatusOr<FlightJobConfig> ParseFlightJobConfig(const json& config,
                                                       const std::string& prefix) {
  if (!config.is_object()) return Bad(prefix.empty() ? "config" : prefix, "must be an object");
  FlightJobConfig c;
  const std::string& p = prefix;
  ENGINE_RETURN_IF_ERROR(ApplyFields(config, FlightFields(), p, &c));
  if (c.session.limits.lease_s > 0 && c.session.limits.lease_s < 0.2f)
    return Bad(p + "lease_s", "must be 0 (no lease) or in [0.2, 60]");
  if (c.scenario == "map" && c.map_json.empty())
    return Bad(p + "map", "is required with scenario \"map\"");
  if (c.scenario != "map" && !c.map_json.empty())
    return Bad(p + "map", "is only used with scenario \"map\"");
  if (c.drone != "sim" && c.session.time_scale != 1.0)
    return Bad(p + "time_scale", "a real drone flies in real time (time_scale 1)");
  c.sim.time_scale = c.session.time_scale;
  c.sim.seed = c.seed;
  engine::StatusOr<engine::World> world = FlightWorld(c);
  if (!world.ok()) {
    const Status& s = world.status();
    return Bad(
        p + (c.scenario == "map" ? "map" + (s.field().empty() ? "" : "." + s.field()) : "scenario"),
        s.message());
  }
  return c;
}

const std::vector<std::string>& FlightScenarioNames() {
  static const std::vector<std::string> kNames =
      FlightJobConfigSchema()["properties"]["scenario"]["enum"].get<std::vector<std::string>>();
  return kNames;
}

bool IsFlightScenarioName(const std::string& name) {
  const std::vector<std::string>& names = FlightScenarioNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

engine::StatusOr<engine::World> FlightWorld(const FlightJobConfig& c) {
  const engine::EnvConfig env = engine::PresetPaper();
  engine::Rng rng(c.seed);
  engine::ScenarioSpec spec;
  if (c.scenario == "representative") {
    spec.kind = engine::ScenarioKind::kRepresentative;
  } else if (c.scenario == "ushape") {
    spec.kind = engine::ScenarioKind::kUShape;
  } else if (c.scenario == "training") {
    spec.kind = engine::ScenarioKind::kTraining;
    spec.stage = 2;
  } else if (c.scenario.rfind("room", 0) == 0) {
    spec.kind = engine::ScenarioKind::kRoom;
    spec.room = c.scenario.back() - '0';
  } else {
    spec.kind = engine::ScenarioKind::kMap;
    spec.map_json = c.map_json;
  }
  return engine::MakeWorld(env, spec, &rng);
}

}  // namespace flight
