// ReplayBuffer: a fixed-capacity ring of transitions, structure of arrays, allocated once.
// Sampling is uniform with replacement from the trainer's Rng. Not thread-safe.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/blob.h"
#include "engine/env/nav_env.h"
#include "engine/nn/tensor.h"
#include "engine/rng.h"

namespace engine {

struct ReplayBatch {
  Matrix states;       // (B x obs_dim)
  Matrix next_states;  // (B x obs_dim)
  std::vector<int> actions;
  std::vector<float> rewards;
  std::vector<float> not_done;  // 0 for terminal transitions: the bootstrap is masked
  std::vector<float> discount;  // gamma^m of an m-step transition (gamma for one step)
  std::vector<float> alpha;     // the CVaR alpha the transition's episode acted with
};

class ReplayBuffer {
 public:
  explicit ReplayBuffer(int capacity, int obs_dim = kObsDim);
  // `discount` multiplies the bootstrap of a transition that is not `done`: gamma^m for m steps.
  // `alpha` is the CVaR alpha its episode acted with (TargetRule::kCvarAlpha bootstraps with it).
  void Add(const float* obs, int action, float reward, const float* next_obs, bool done,
           float discount, float alpha = 1.0f);
  // REQUIRES: size() > 0. Fills `batch` (resized on first use only).
  void Sample(int batch_size, Rng* rng, ReplayBatch* batch) const;

  int size() const { return size_; }
  int capacity() const { return capacity_; }
  void Serialize(ByteWriter* out) const;
  bool Deserialize(ByteReader* in);  // false when the stored shape does not match

 private:
  int capacity_;
  int obs_dim_;
  int size_ = 0;
  int next_ = 0;
  std::vector<float> obs_, next_obs_, rewards_, not_done_, discount_, alpha_;
  std::vector<int32_t> actions_;
};

}  // namespace engine
