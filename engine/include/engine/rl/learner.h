// Learner: the online and target networks with their optimiser and one learning step.
//   IQN: N taus ~ U[0,1] for the current quantiles, N' for the target, quantile Huber loss,
//        target by TargetRule, terminal transitions masked.
//   DQN: Huber (kappa = 1) TD loss against r + gamma max_a Q'(s', a).
// Both: global-norm clipping, Adam, soft target update after every step. Buffers are sized on
// the first step; later steps do not allocate. Not thread-safe (Eigen may use several threads
// inside one product).
#pragma once

#include <memory>

#include "engine/nn/optim.h"
#include "engine/rl/pilot.h"
#include "engine/rl/replay.h"
#include "engine/rl/train_config.h"

namespace engine {

struct Model;

struct LearnStats {
  float loss = 0.0f;
  float grad_norm = 0.0f;  // before clipping
};

class Learner {
 public:
  virtual ~Learner() = default;
  virtual LearnStats Learn(const ReplayBatch& batch, Rng* rng) = 0;
  virtual ParamList OnlineParams() = 0;
  virtual ParamList TargetParams() = 0;
  virtual Adam& optimizer() = 0;
  // How the learn threads split the passes (benchmarks read it, tests force uneven splits).
  virtual CoreBalance& balance() = 0;
  // A pilot acting with the online network (valid while the learner lives).
  virtual Pilot MakePilot(const PilotConfig& config) const = 0;
  // Copies the online network into `model` (algo, spec and weights).
  virtual void ExportWeights(Model* model) const = 0;
};

// Online net initialised from `init_rng` (PyTorch default), target = online.
std::unique_ptr<Learner> MakeLearner(const TrainConfig& config, Rng* init_rng);

// FLOPs of one IQN learning step (online forward + backward + target forward), for benchmarks.
double IqnLearnStepFlops(const TrainConfig& config);

}  // namespace engine
