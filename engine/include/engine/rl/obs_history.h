// ObservationHistory: the agent's input with memory. It holds the current observation and the
// previous length - 1 ones, newest first, kObsDim floats each; length 1 is the paper's input.
// At an episode's first step every slot holds that first observation (the drone has been
// there), so the input means the same from the first step on and no slot is ever undefined.
//
// Why: the lasers are rays from the drone's centre, so a corner beside the ray is invisible
// once the ray has passed it (docs/reproduction.md, "What the diagnostics show"). The previous
// readings say where that corner was.
#pragma once

#include <vector>

#include "engine/env/nav_env.h"

namespace engine {

inline constexpr int kMaxObsHistory = 8;

class ObservationHistory {
 public:
  explicit ObservationHistory(int length);

  void Reset(const Observation& first);  // start of an episode: every slot = first
  void Push(const Observation& obs);     // the next step: the oldest slot drops out

  const float* data() const { return values_.data(); }
  int length() const { return length_; }
  int dim() const { return length_ * kObsDim; }

 private:
  int length_;
  std::vector<float> values_;  // slot i (i steps ago) at [i * kObsDim, (i + 1) * kObsDim)
};

}  // namespace engine
