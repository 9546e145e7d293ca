// Model files: a trained policy with a versioned JSON header (architecture, hyperparameters,
// training config, seed, frames, build revision) and its weights, closed by a CRC-32.
// Layout (little-endian): "ARTIQNMD" | u32 format version | u32 header length | header JSON |
// u64 payload length | payload (u64 float count, float32 weights in Params() order) |
// u32 CRC-32 of all previous bytes.
// A truncated, corrupt or foreign file is refused with a message saying which check failed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/nn/dqn_net.h"
#include "engine/nn/iqn_net.h"
#include "engine/rl/pilot.h"
#include "engine/rl/train_config.h"
#include "engine/status.h"

namespace engine {

inline constexpr uint32_t kModelFormatVersion = 1;

// EWAF settings chosen for one model on held-out environments (`artiqn tune-ewaf --apply`). They
// replace the variant's published eta and b as that model's ART-IQN default: eta acts on the
// model's own RTV scale, so a good value belongs to the model, not to the code.
struct TunedEwaf {
  float eta = 0.0f;
  float b = 0.0f;
  std::string chosen_on;  // the suites, episodes and scores it was chosen and checked on
};

// How a model was picked from its run when it is not the run's last network: the held-out check
// (TrainConfig::heldout_*) with the best mean success over its n_obs (`artiqn train --best-out`).
// Table II's suite plays no part in the choice.
struct ModelSelection {
  double heldout_success = 0.0;  // mean over HeldoutNObs() of the check it won
  uint64_t heldout_seed = 0;
  int heldout_episodes = 0;
  int64_t final_frames = 0;  // the run's frame budget (info.frames says where it was taken)
};

struct ModelInfo {
  Algo algo = Algo::kIqn;
  NetSpec net;
  std::string preset = "paper";
  uint64_t seed = 0;
  int64_t frames = 0;  // environment frames it was trained for
  int64_t episodes = 0;
  double wall_time_s = 0.0;
  std::string build_rev;
  std::string created_utc;        // ISO 8601
  std::string train_config_json;  // the full TrainConfig as JSON (config_json.h)
  // Decision defaults the model was trained with (the pilot may override them).
  int k_policy = 64;
  int rtv_levels = 16;
  std::optional<TunedEwaf> tuned_ewaf;      // absent: the EWAF variant's published eta and b
  std::optional<ModelSelection> selection;  // absent: the run's last network
};

struct Model {
  ModelInfo info;
  IqnNet iqn;  // used when info.algo == kIqn
  DqnNet dqn;  // used when info.algo == kDqn
  ParamList Params();
};

std::vector<uint8_t> SerializeModel(Model* model);
StatusOr<Model> ParseModel(const std::vector<uint8_t>& bytes);
Status SaveModel(Model* model, const std::string& path);
StatusOr<Model> LoadModel(const std::string& path);
// The decision settings a model was trained for: K and RTV levels from its header; RTV
// formula and EWAF variant by preset (the reference preset uses the reference's tcv and its
// windowed forecaster with step size 2, the paper preset Algorithm 1 with eta = 0.5), and the
// model's tuned eta and b when it has them.
PilotConfig DefaultPilotConfig(const ModelInfo& info);
// InvalidArgument naming "eta" or "b" when a tuned EWAF setting is out of range.
Status ValidateTunedEwaf(float eta, float b);
// The environment a model was trained in (from its training config), or the paper preset.
EnvConfig TrainingEnvConfig(const ModelInfo& info);

// The header as JSON text (for `artiqn` listings, the server and the dashboard).
std::string ModelHeaderJson(const ModelInfo& info, int indent = -1);  // -1: one line

// Reads the container's header without checking weights (fast listing). Still verifies magic,
// version and CRC.
StatusOr<ModelInfo> ReadModelInfo(const std::vector<uint8_t>& bytes);

// The shared container used by models and checkpoints: magic (8 chars), header JSON, payload,
// CRC. ParseContainer checks magic, version, sizes and CRC.
std::vector<uint8_t> BuildContainer(const char magic[8], const std::string& header_json,
                                    const std::vector<uint8_t>& payload);
struct Container {
  std::string header_json;
  std::vector<uint8_t> payload;
};
StatusOr<Container> ParseContainer(const char magic[8], const std::string& what,
                                   const std::vector<uint8_t>& bytes);

}  // namespace engine
