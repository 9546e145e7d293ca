// The training checkpoint reader (engine::Trainer::Resume): `artiqn train --resume FILE` and the
// server's resume of an interrupted run. Same two input forms as model_file_fuzz: a checkpoint
// as it is (magic "ARTIQNCK"; tried as given and with its CRC-32 repaired), or "header JSON \0
// payload" wrapped into a valid container. A checkpoint that resumes must checkpoint again and
// resume from that.
//
// The header's train_config sizes the trainer before any payload byte is read (a 10^7-slot
// replay buffer and 8192-wide nets are valid configs), so inputs whose config would build a big
// trainer are skipped: they only measure the allocator, and the payload reader is what is
// fuzzed here.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/blob.h"
#include "engine/rl/config_json.h"
#include "engine/rl/model.h"
#include "engine/rl/trainer.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

constexpr char kMagic[8] = {'A', 'R', 'T', 'I', 'Q', 'N', 'C', 'K'};

bool SmallTrainer(const std::vector<uint8_t>& bytes) {
  engine::StatusOr<engine::Container> c = engine::ParseContainer(kMagic, "checkpoint", bytes);
  if (!c.ok()) return true;  // refused before any trainer is built
  const nlohmann::json header = nlohmann::json::parse(c->header_json, nullptr, false);
  if (!header.is_object() || !header.contains("train_config")) return true;
  engine::StatusOr<engine::TrainConfig> config =
      engine::TrainConfigFromJson(header["train_config"].dump());
  if (!config.ok()) return true;
  return config->net.hidden <= 64 && config->net.n_cos <= 64 && config->replay_capacity <= 4096 &&
         config->batch_size <= 256 && config->n_taus <= 64 && config->n_target_taus <= 64 &&
         config->k_policy <= 64;
}

void ResumeOne(const std::vector<uint8_t>& bytes) {
  if (!SmallTrainer(bytes)) return;
  engine::StatusOr<std::unique_ptr<engine::Trainer>> trainer = engine::Trainer::Resume(bytes);
  if (!trainer.ok()) return;
  const std::vector<uint8_t> again = (*trainer)->Checkpoint();
  engine::StatusOr<std::unique_ptr<engine::Trainer>> resumed = engine::Trainer::Resume(again);
  FUZZ_CHECK(resumed.ok(), resumed.status().ToString().c_str());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size >= sizeof(kMagic) && std::memcmp(data, kMagic, sizeof(kMagic)) == 0) {
    std::vector<uint8_t> bytes(data, data + size);
    ResumeOne(bytes);
    if (bytes.size() >= 4) {
      const uint32_t crc = engine::Crc32(bytes.data(), bytes.size() - 4);
      for (int i = 0; i < 4; ++i)
        bytes[bytes.size() - 4 + i] = static_cast<uint8_t>(crc >> (8 * i));
      ResumeOne(bytes);
    }
    return 0;
  }
  const uint8_t* nul = std::find(data, data + size, uint8_t{0});
  const std::string header(reinterpret_cast<const char*>(data), static_cast<size_t>(nul - data));
  const std::vector<uint8_t> payload(nul == data + size ? nul : nul + 1, data + size);
  ResumeOne(engine::BuildContainer(kMagic, header, payload));
  return 0;
}
