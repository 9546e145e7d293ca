// The limits openapi.json publishes are the limits the readers enforce: for every numeric field
// of every job config in the served document, its published bound is accepted and one step past
// it is refused naming that field; every published enum value is accepted and any other refused;
// every object refuses a key it does not publish.
#include <cmath>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "engine/rl/config_json.h"
#include "engine/rl/eval_spec.h"
#include "lab/flight/flight_config.h"
#include "server/api/job_spec.h"
#include "server/api/openapi_doc.h"

namespace server {
namespace {

using nlohmann::json;
// Reads a config holding `doc`; returns the refusal's field ("" when accepted) and its message.
using Reader = std::function<engine::Status(const json& doc)>;

json Schemas() { return json::parse(OpenApiJson())["components"]["schemas"]; }

// {"env": {"dt_s": v}} for the path {"env", "dt_s"}.
json Nest(const std::vector<std::string>& path, const json& value) {
  json doc = value;
  for (auto it = path.rbegin(); it != path.rend(); ++it) doc = json{{*it, doc}};
  return doc;
}

std::string Dotted(const std::vector<std::string>& path, const std::string& prefix) {
  std::string s = prefix;
  for (size_t i = 0; i < path.size(); ++i) s += (i ? "." : "") + path[i];
  return s;
}

struct Counts {
  int bounds = 0, enums = 0, objects = 0;
};

// Walks `schema`'s properties; `skip` lists keys whose reader is not this one (model refs).
void CheckObject(const json& schema, const std::vector<std::string>& path, const Reader& read,
                 const std::string& prefix, Counts* counts) {
  ASSERT_EQ(schema.value("additionalProperties", true), false) << Dotted(path, prefix);
  ++counts->objects;
  {
    std::vector<std::string> unknown = path;
    unknown.push_back("no_such_field");
    const engine::Status s = read(Nest(unknown, 1));
    EXPECT_EQ(s.field(), Dotted(unknown, prefix)) << s.ToString();
  }
  for (const auto& [key, prop] : schema["properties"].items()) {
    std::vector<std::string> at = path;
    at.push_back(key);
    const std::string field = Dotted(at, prefix);
    if (prop.value("type", "") == "object" && prop.contains("properties")) {
      CheckObject(prop, at, read, prefix, counts);
      continue;
    }
    if (prop.contains("enum") && prop.value("type", "") == "string") {
      for (const json& value : prop["enum"]) {
        const engine::Status s = read(Nest(at, value));
        EXPECT_NE(s.field(), field) << field << " = " << value << ": " << s.ToString();
      }
      EXPECT_EQ(read(Nest(at, "not-a-published-value")).field(), field);
      ++counts->enums;
    }
    if (prop.value("type", "") == "boolean") {
      EXPECT_NE(read(Nest(at, true)).field(), field);
      EXPECT_EQ(read(Nest(at, "yes")).field(), field);
    }
    const bool integral = prop.value("type", "") == "integer";
    if ((integral || prop.value("type", "") == "number") && prop.contains("maximum")) {
      const double lo = prop["minimum"].get<double>(), hi = prop["maximum"].get<double>();
      const bool lo_open = prop.value("exclusiveMinimum", false);
      const double step = integral ? 1.0 : std::max(1e-6, std::abs(hi) * 1e-3);
      auto value = [integral](double v) {
        return integral ? json(static_cast<int64_t>(v)) : json(v);
      };
      // At the bound: no range refusal of this field (a cross-field rule may still speak).
      for (double bound : {hi, lo_open ? lo + step : lo}) {
        const engine::Status s = read(Nest(at, value(bound)));
        EXPECT_FALSE(s.field() == field && s.message().find(", got ") != std::string::npos)
            << field << " = " << bound << ": " << s.ToString();
      }
      // Integers step in integers: 2^53 + 1 is no double.
      const json above = integral ? json(prop["maximum"].get<int64_t>() + 1) : json(hi + step);
      const json below = integral ? json(prop["minimum"].get<int64_t>() - (lo_open ? 0 : 1))
                                  : json(lo_open ? lo : lo - step);
      EXPECT_EQ(read(Nest(at, above)).field(), field) << field << " = " << above;
      EXPECT_EQ(read(Nest(at, below)).field(), field) << field << " = " << below;
      ++counts->bounds;
    }
  }
}

TEST(ConfigSchema, TrainConfigLimitsAreTheReadersLimits) {
  const Reader read = [](const json& doc) {
    return engine::TrainConfigFromJson(doc.dump()).status();
  };
  Counts counts;
  CheckObject(Schemas()["TrainConfig"], {}, read, "", &counts);
  EXPECT_GE(counts.bounds, 60);  // every TrainConfig, EnvConfig, NetSpec and Adam number
  EXPECT_GE(counts.enums, 8);
  EXPECT_EQ(counts.objects, 4);  // the config, env, net, adam
}

TEST(ConfigSchema, EvalConfigLimitsAreTheReadersLimits) {
  const Reader read = [](const json& doc) {
    return engine::EvalSpecFromJson(doc.dump(), "config.").status();
  };
  json schema = Schemas()["EvalConfig"];
  // The job's own keys (models, suite, rules) are read by ParseJobRequest, checked below.
  for (const char* key : {"iqn", "dqn", "suite", "thresholds", "scenario"})
    schema["properties"].erase(key);
  Counts counts;
  CheckObject(schema, {}, read, "config.", &counts);
  EXPECT_EQ(counts.bounds, 4);  // episodes, seed, eta, threads
  const json& n_obs = schema["properties"]["n_obs"];
  json too_many = json::array();
  for (int i = 0; i <= n_obs["maxItems"].get<int>(); ++i) too_many.push_back(2);
  EXPECT_EQ(read({{"n_obs", too_many}}).field(), "config.n_obs");
  EXPECT_EQ(read({{"n_obs", {2, n_obs["items"]["maximum"].get<int>() + 1}}}).field(),
            "config.n_obs[1]");
  EXPECT_TRUE(read({{"n_obs", {n_obs["items"]["maximum"].get<int>()}}}).ok());
}

TEST(ConfigSchema, EvalJobKeysAreTheApisLimits) {
  const json eval = Schemas()["EvalConfig"]["properties"];
  auto job = [](const json& config) {
    json body = {{"kind", "eval"}, {"config", config}};
    body["config"]["iqn"] = "models/x.model";
    return ParseJobRequest(body.dump()).status();
  };
  json rules = json::array();
  for (int i = 0; i <= eval["thresholds"]["maxItems"].get<int>(); ++i)
    rules.push_back({{"agent", "ART-IQN"}, {"n_obs", 2}, {"metric", "success_rate"}, {"min", 0}});
  EXPECT_EQ(job({{"n_obs", {2}}, {"thresholds", rules}}).field(), "config.thresholds");
  for (const json& metric : eval["thresholds"]["items"]["properties"]["metric"]["enum"]) {
    json rule = {{"agent", "ART-IQN"}, {"n_obs", 2}, {"metric", metric}, {"min", 0}};
    EXPECT_TRUE(job({{"n_obs", {2}}, {"thresholds", {rule}}}).ok()) << metric;
  }
  EXPECT_EQ(job({{"suite", "table3"}}).field(), "config.suite");
  const std::string pattern = eval["iqn"]["oneOf"][1]["pattern"];
  EXPECT_EQ(pattern, kModelFilePattern);
}

TEST(ConfigSchema, FlightConfigLimitsAreTheReadersLimits) {
  const Reader read = [](const json& doc) {
    return flight::ParseFlightJobConfig(doc, "config.").status();
  };
  json schema = Schemas()["FlightConfig"];
  for (const char* key : {"model", "scenario_name"}) schema["properties"].erase(key);
  schema.erase("required");
  Counts counts;
  CheckObject(schema, {}, read, "config.", &counts);
  EXPECT_GE(counts.bounds, 13);  // seed, alpha, eta, height, steps, lease, scale, 6 sim knobs
  EXPECT_EQ(counts.objects, 2);  // the config and sim
}

TEST(ConfigSchema, StatusesAndKindsArePublished) {
  const json schemas = Schemas();
  EXPECT_EQ(schemas["RunStatus"]["enum"],
            json({"queued", "running", "succeeded", "failed", "cancelled", "interrupted"}));
  EXPECT_EQ(schemas["RunStatus"]["x-terminal"],
            json({"succeeded", "failed", "cancelled", "interrupted"}));
  EXPECT_EQ(schemas["RunKind"]["enum"], json({"train", "eval", "flight"}));
  EXPECT_EQ(schemas["JobRequest"]["properties"]["name"]["maxLength"], kMaxJobNameChars);
  EXPECT_EQ(schemas["JobRequest"]["properties"]["config"]["oneOf"].size(), 3u);
}

}  // namespace
}  // namespace server
