// JSON form of TrainConfig (and its EnvConfig): the keys are the struct's field names, the
// same names the CLI flags and the server's job configs use. Parsing is strict: an unknown key,
// a wrong type or an out-of-range value is InvalidArgument naming the field ("env.dt_s").
// {"preset": "reference", ...} starts from that preset; the other keys override it.
#pragma once

#include <string>

#include "engine/rl/train_config.h"
#include "engine/status.h"

namespace engine {

StatusOr<TrainConfig> TrainConfigFromJson(const std::string& json_text);
// Applies the keys of `json_text` (an object) on top of `base`; "preset" is not allowed here.
Status ApplyTrainConfigJson(const std::string& json_text, TrainConfig* base);
std::string TrainConfigToJson(const TrainConfig& config);
// JSON Schema (OpenAPI 3.0) of TrainConfigFromJson's input, from the reader's own field tables:
// every key with its type and limits, env / net / adam as nested objects.
std::string TrainConfigJsonSchema();

// The shortest decimal that reads back as the same float, so 0.1f is written as 0.1 rather than
// 0.10000000149011612: how every float parameter appears in the project's JSON.
double ShortestDecimal(float value);

StatusOr<EnvConfig> EnvConfigFromJson(const std::string& json_text);
std::string EnvConfigToJson(const EnvConfig& config);

}  // namespace engine
