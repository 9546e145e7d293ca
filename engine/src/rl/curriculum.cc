#include "engine/rl/curriculum.h"

#include <cmath>

namespace engine {

Curriculum::Curriculum(float success_threshold, int window)
    : threshold_(success_threshold), window_(window) {}

void Curriculum::Record(bool success) {
  ++episodes_;
  if (success) ++successes_;
  if (window_ > 0) {
    recent_.push_back(success ? 1 : 0);
    if (static_cast<int>(recent_.size()) > window_) recent_.pop_front();
  }
  // A windowed rate only counts once the window is full: 1 success in 1 episode is no evidence.
  const bool enough = window_ == 0 || static_cast<int>(recent_.size()) >= window_;
  // The threshold is a float (0.8f > 0.8); compare with a margin so 4 of 5 counts as 0.8.
  if (stage_ == 1 && enough && success_rate() >= static_cast<double>(threshold_) - 1e-6) stage_ = 2;
}

double Curriculum::success_rate() const {
  if (window_ == 0)
    return episodes_ == 0 ? 0.0 : static_cast<double>(successes_) / static_cast<double>(episodes_);
  if (recent_.empty()) return 0.0;
  int sum = 0;
  for (uint8_t s : recent_) sum += s;
  return static_cast<double>(sum) / static_cast<double>(recent_.size());
}

void Curriculum::Serialize(ByteWriter* out) const {
  out->U32(static_cast<uint32_t>(stage_));
  out->I64(episodes_);
  out->I64(successes_);
  out->U32(static_cast<uint32_t>(recent_.size()));
  for (uint8_t s : recent_) out->U8(s);
}

bool Curriculum::Deserialize(ByteReader* in) {
  const uint32_t stage = in->U32();
  const int64_t episodes = in->I64();
  const int64_t successes = in->I64();
  const uint32_t n = in->U32();
  if (!in->ok() || (stage != 1 && stage != 2) || successes > episodes || successes < 0 ||
      n > static_cast<uint32_t>(window_))
    return false;
  std::deque<uint8_t> recent;
  for (uint32_t i = 0; i < n; ++i) recent.push_back(in->U8());
  if (!in->ok()) return false;
  stage_ = static_cast<int>(stage);
  episodes_ = episodes;
  successes_ = successes;
  recent_ = std::move(recent);
  return true;
}

StartCurriculum::StartCurriculum(int window, float success, float step)
    : window_(window), success_(success), step_(step) {}

void StartCurriculum::Record(bool success) {
  if (level_ >= 1.0f) return;
  ++episodes_;
  if (success) ++successes_;
  if (episodes_ < window_) return;
  // As in Curriculum: a margin so that 70 of 100 counts as 0.7f.
  if (static_cast<double>(successes_) / episodes_ >= static_cast<double>(success_) - 1e-6) {
    ++moves_;
    level_ = std::fmin(1.0f, static_cast<float>(moves_) * step_);
  }
  // Judged over whole windows, moved or not: a level is never judged on a half-old window.
  episodes_ = 0;
  successes_ = 0;
}

void StartCurriculum::Serialize(ByteWriter* out) const {
  out->U32(static_cast<uint32_t>(moves_));
  out->U32(static_cast<uint32_t>(episodes_));
  out->U32(static_cast<uint32_t>(successes_));
}

bool StartCurriculum::Deserialize(ByteReader* in) {
  const uint32_t moves = in->U32();
  const uint32_t episodes = in->U32();
  const uint32_t successes = in->U32();
  if (!in->ok() || successes > episodes || episodes >= static_cast<uint32_t>(window_) ||
      moves > 1000000)
    return false;
  moves_ = static_cast<int>(moves);
  level_ = std::fmin(1.0f, static_cast<float>(moves_) * step_);
  episodes_ = static_cast<int>(episodes);
  successes_ = static_cast<int>(successes);
  return true;
}

}  // namespace engine
