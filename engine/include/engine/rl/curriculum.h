// Curriculum: the obstacle curriculum and the far-start curriculum, each switched on its own
// success rate.
//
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

// StartCurriculum: the far-start level in [0, 1] (0 near the goal, 1 the evaluation start). Each
// time `window` episodes have been recorded since the last move and at least `success` of them
// reached the goal, the level moves out by `step` (capped at 1) and the count starts again, so
// every level is judged on episodes flown at that level only.
class StartCurriculum {
 public:
  StartCurriculum(int window, float success, float step);
  void Record(bool success);
  float level() const { return level_; }
  int moves() const { return moves_; }

  void Serialize(ByteWriter* out) const;
  bool Deserialize(ByteReader* in);

 private:
  int window_;
  float success_;
  float step_;
  int moves_ = 0;  // level = min(1, moves * step), computed, not summed, so no drift
  float level_ = 0.0f;
  int episodes_ = 0;   // since the last move
  int successes_ = 0;  // of those
};

}  // namespace engine
