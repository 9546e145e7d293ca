// The training config readers (engine/rl/config_json.h): TrainConfigFromJson, the overlay
// ApplyTrainConfigJson and EnvConfigFromJson, on the bytes of a config file, a job's config or a
// model header's train_config. A config that reads must write out and read back to itself.
#include <cstddef>
#include <cstdint>
#include <string>

#include "engine/rl/config_json.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = fuzz::Text(data, size);

  engine::StatusOr<engine::TrainConfig> config = engine::TrainConfigFromJson(text);
  if (config.ok()) {
    const std::string written = engine::TrainConfigToJson(*config);
    engine::StatusOr<engine::TrainConfig> again = engine::TrainConfigFromJson(written);
    FUZZ_CHECK(again.ok(), again.status().ToString().c_str());
    FUZZ_CHECK(engine::TrainConfigToJson(*again) == written, written.c_str());
  }

  engine::TrainConfig base;
  (void)engine::ApplyTrainConfigJson(text, &base);

  engine::StatusOr<engine::EnvConfig> env = engine::EnvConfigFromJson(text);
  if (env.ok()) {
    const std::string written = engine::EnvConfigToJson(*env);
    engine::StatusOr<engine::EnvConfig> again = engine::EnvConfigFromJson(written);
    FUZZ_CHECK(again.ok(), again.status().ToString().c_str());
    FUZZ_CHECK(engine::EnvConfigToJson(*again) == written, written.c_str());
  }
  return 0;
}
