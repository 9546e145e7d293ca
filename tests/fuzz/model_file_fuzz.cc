// The model file reader (engine/rl/model.h): files under models/, uploads and stored runs'
// weights, and the pilot every reader of a model builds from it. Two input forms:
//  - a model file as it is (starts with the magic "ARTIQNMD"), tried once as given and once
//    with its last four bytes set to the right CRC-32: a random change almost never passes the
//    checksum, and only the second try reaches the header JSON and the weights;
//  - anything else is "header JSON \0 payload", wrapped by BuildContainer with the right lengths
//    and checksum, so mutations of the header's text are not lost to its length field.
// A model that parses must drive a pilot for a decision and write out and parse back to the
// same bytes.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "engine/blob.h"
#include "engine/env/nav_env.h"
#include "engine/rl/model.h"
#include "engine/rl/pilot.h"
#include "engine/rng.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

constexpr char kMagic[8] = {'A', 'R', 'T', 'I', 'Q', 'N', 'M', 'D'};

void Decide(engine::Model* model) {
  const engine::PilotConfig config = engine::DefaultPilotConfig(model->info);
  engine::Pilot pilot = model->info.algo == engine::Algo::kIqn ? engine::Pilot(&model->iqn, config)
                                                               : engine::Pilot(&model->dqn, config);
  engine::Rng rng(1);
  engine::Observation obs{};
  (void)pilot.Decide(obs, &rng);
}

void ParseOne(const std::vector<uint8_t>& bytes) {
  engine::StatusOr<engine::ModelInfo> info = engine::ReadModelInfo(bytes);
  if (info.ok()) {
    (void)engine::DefaultPilotConfig(*info);
    (void)engine::TrainingEnvConfig(*info);
    (void)engine::ModelHeaderJson(*info);
  }
  engine::StatusOr<engine::Model> model = engine::ParseModel(bytes);
  if (!model.ok()) return;
  FUZZ_CHECK(info.ok(), "a model that parses has a readable header");
  Decide(&*model);
  const std::vector<uint8_t> written = engine::SerializeModel(&*model);
  engine::StatusOr<engine::Model> again = engine::ParseModel(written);
  FUZZ_CHECK(again.ok(), again.status().ToString().c_str());
  FUZZ_CHECK(engine::SerializeModel(&*again) == written, "model round trip");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size >= sizeof(kMagic) && std::memcmp(data, kMagic, sizeof(kMagic)) == 0) {
    std::vector<uint8_t> bytes(data, data + size);
    ParseOne(bytes);
    if (bytes.size() >= 4) {
      const uint32_t crc = engine::Crc32(bytes.data(), bytes.size() - 4);
      for (int i = 0; i < 4; ++i)
        bytes[bytes.size() - 4 + i] = static_cast<uint8_t>(crc >> (8 * i));
      ParseOne(bytes);
    }
    return 0;
  }
  const uint8_t* nul = std::find(data, data + size, uint8_t{0});
  const std::string header(reinterpret_cast<const char*>(data), static_cast<size_t>(nul - data));
  const std::vector<uint8_t> payload(nul == data + size ? nul : nul + 1, data + size);
  ParseOne(engine::BuildContainer(kMagic, header, payload));
  return 0;
}
