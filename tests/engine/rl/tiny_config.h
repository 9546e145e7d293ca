// Small configurations so rl tests run in seconds: a narrow net, few taus, short runs; an
// untrained narrow model and a pilot with few CVaR samples for evaluator-level tests.
#pragma once

#include "engine/rl/model.h"
#include "engine/rl/pilot.h"
#include "engine/rl/train_config.h"
#include "engine/rng.h"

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

// An untrained IQN or DQN of width 16 (8 cosines), initialised from `seed`.
inline Model TinyModel(Algo algo, uint64_t seed) {
  NetSpec spec;
  spec.hidden = 16;
  spec.n_cos = 8;
  Model m;
  m.info.algo = algo;
  m.info.net = spec;
  Rng rng(seed);
  if (algo == Algo::kIqn) {
    m.iqn = IqnNet(spec);
    m.iqn.Init(&rng);
  } else {
    m.dqn = DqnNet(spec);
    m.dqn.Init(&rng);
  }
  return m;
}

inline PilotConfig SmallPilot() {
  PilotConfig pc;
  pc.k_policy = 8;
  return pc;
}

}  // namespace engine
