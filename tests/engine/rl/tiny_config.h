// Small configurations so rl tests run in seconds: a narrow net, few taus, short runs.
#pragma once

#include "engine/rl/train_config.h"

namespace engine {

inline TrainConfig TinyTrainConfig(uint64_t seed = 1) {
  TrainConfig c = TrainPresetPaper();
  c.seed = seed;
  c.net.hidden = 32;
  c.net.n_cos = 8;
  c.frames = 800;
  c.batch_size = 8;
  c.replay_capacity = 2000;
  c.n_taus = 4;
  c.n_target_taus = 4;
  c.k_policy = 8;
  c.checkpoint_every_frames = 300;
  c.threads = 1;
  return c;
}

}  // namespace engine
