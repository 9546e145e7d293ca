// Curriculum: stage 1 (few obstacles) until the success rate reaches a threshold, then stage 2
// for good (paper III-E). The rate is over the last `window` episodes, or cumulative over all
// episodes when window is 0 (the reference code's rule).
#pragma once

#include <cstdint>
#include <deque>

#include "engine/blob.h"

namespace engine {

class Curriculum {
 public:
  Curriculum(float success_threshold, int window);
  void Record(bool success);
  int stage() const { return stage_; }
  double success_rate() const;
  int64_t episodes() const { return episodes_; }
  int64_t successes() const { return successes_; }

  void Serialize(ByteWriter* out) const;
  bool Deserialize(ByteReader* in);

 private:
  float threshold_;
  int window_;
  int stage_ = 1;
  int64_t episodes_ = 0;
  int64_t successes_ = 0;
  std::deque<uint8_t> recent_;  // last `window_` outcomes, 1 = goal
};

}  // namespace engine
