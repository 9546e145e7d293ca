#include "engine/rl/obs_history.h"

#include <algorithm>
#include <cassert>

namespace engine {

ObservationHistory::ObservationHistory(int length)
    : length_(length), values_(static_cast<size_t>(length) * kObsDim, 0.0f) {
  assert(length >= 1 && length <= kMaxObsHistory);
}

void ObservationHistory::Reset(const Observation& first) {
  for (int slot = 0; slot < length_; ++slot)
    std::copy(first.begin(), first.end(), values_.begin() + slot * kObsDim);
}

void ObservationHistory::Push(const Observation& obs) {
  // Shift every slot one step older (copy_backward: the ranges overlap), then write the newest.
  std::copy_backward(values_.begin(), values_.end() - kObsDim, values_.end());
  std::copy(obs.begin(), obs.end(), values_.begin());
}

}  // namespace engine
