#include "lab/flight/flight_config.h"

#include <cmath>
#include <regex>

#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "engine/rng.h"

namespace flight {
namespace {

using engine::Status;
using nlohmann::json;

Status Bad(const std::string& field, const std::string& message) {
  return Status::InvalidArgument(field, message);
}

// A finite number in [lo, hi] into *out.
Status Number(const json& v, const std::string& field, double lo, double hi, float* out) {
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    return Bad(field, "must be a finite number");
  const double x = v.get<double>();
  if (x < lo || x > hi) {
    char buf[96];
    std::snprintf(buf, sizeof(buf), "must be in [%g, %g]", lo, hi);
    return Bad(field, buf);
  }
  *out = static_cast<float>(x);
  return Status::Ok();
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

Status ParseSim(const json& sim, const std::string& p, hw::SimDroneConfig* out) {
  if (!sim.is_object()) return Bad(p, "must be an object");
  for (const auto& [key, v] : sim.items()) {
    std::string field = p;
    field += '.';
    field += key;
    if (key == "latency_s") {
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0, 1, &out->command_latency_s));
    } else if (key == "tau_s") {
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0, 2, &out->velocity_tau_s));
    } else if (key == "range_noise_sd_m") {
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0, 1, &out->range_noise_sd_m));
    } else if (key == "range_dropout") {
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0, 1, &out->range_dropout_prob));
    } else if (key == "position_noise_sd_m") {
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0, 1, &out->position_noise_sd_m));
    } else if (key == "battery_v") {
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0, 5, &out->battery_v));
    } else {
      return Bad(field, "unknown field");
    }
  }
  return Status::Ok();
}

}  // namespace

engine::StatusOr<FlightJobConfig> ParseFlightJobConfig(const json& config,
                                                       const std::string& prefix) {
  if (!config.is_object()) return Bad(prefix.empty() ? "config" : prefix, "must be an object");
  FlightJobConfig c;
  const std::string& p = prefix;
  for (const auto& [key, v] : config.items()) {
    const std::string field = p + key;
    if (key == "drone") {
      if (!v.is_string()) return Bad(field, "must be a string");
      c.drone = v.get<std::string>();
      ENGINE_RETURN_IF_ERROR(ParseDrone(c.drone, field));
    } else if (key == "scenario") {
      if (!v.is_string() || !IsFlightScenarioName(v.get<std::string>()))
        return Bad(field, "must be representative, ushape, training, room1, room2, room3 or map");
      c.scenario = v.get<std::string>();
    } else if (key == "map") {
      if (!v.is_object()) return Bad(field, "must be a map object");
      c.map_json = v.dump();
    } else if (key == "seed") {
      if (!v.is_number_integer() || v.get<int64_t>() < 0 || v.get<int64_t>() > (int64_t{1} << 53))
        return Bad(field, "must be an integer in [0, 2^53]");
      c.seed = v.get<uint64_t>();
    } else if (key == "art") {
      if (!v.is_boolean()) return Bad(field, "must be true or false");
      c.art = v.get<bool>();
    } else if (key == "alpha") {
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0.01, 1, &c.alpha));
    } else if (key == "eta") {
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0, 100, &c.eta));
    } else if (key == "height_m") {
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0.2, 2, &c.session.height_m));
    } else if (key == "max_steps") {
      if (!v.is_number_integer() || v.get<int64_t>() < 1 || v.get<int64_t>() > 100000)
        return Bad(field, "must be an integer in [1, 100000]");
      c.session.limits.max_steps = v.get<int>();
    } else if (key == "lease_s") {
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0, 60, &c.session.limits.lease_s));
      if (c.session.limits.lease_s > 0 && c.session.limits.lease_s < 0.2f)
        return Bad(field, "must be 0 (no lease) or in [0.2, 60]");
    } else if (key == "time_scale") {
      float scale = 1.0f;
      ENGINE_RETURN_IF_ERROR(Number(v, field, 0.1, 20, &scale));
      c.session.time_scale = scale;
    } else if (key == "require_decks") {
      if (!v.is_boolean()) return Bad(field, "must be true or false");
      c.session.require_decks = v.get<bool>();
    } else if (key == "sim") {
      ENGINE_RETURN_IF_ERROR(ParseSim(v, field, &c.sim));
    } else {
      return Bad(field, "unknown field");
    }
  }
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

bool IsFlightScenarioName(const std::string& name) {
  static const char* kScenarios[] = {"representative", "ushape", "training", "room1",
                                     "room2",          "room3",  "map"};
  return std::find(std::begin(kScenarios), std::end(kScenarios), name) != std::end(kScenarios);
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
