#include "engine/rl/replay.h"

#include <algorithm>

namespace engine {

ReplayBuffer::ReplayBuffer(int capacity, int obs_dim)
    : capacity_(capacity),
      obs_dim_(obs_dim),
      obs_(static_cast<size_t>(capacity) * obs_dim),
      next_obs_(static_cast<size_t>(capacity) * obs_dim),
      rewards_(capacity),
      not_done_(capacity),
      discount_(capacity),
      alpha_(capacity),
      actions_(capacity) {}

void ReplayBuffer::Add(const float* obs, int action, float reward, const float* next_obs, bool done,
                       float discount, float alpha) {
  const size_t base = static_cast<size_t>(next_) * obs_dim_;
  std::copy(obs, obs + obs_dim_, obs_.begin() + static_cast<std::ptrdiff_t>(base));
  std::copy(next_obs, next_obs + obs_dim_, next_obs_.begin() + static_cast<std::ptrdiff_t>(base));
  actions_[next_] = action;
  rewards_[next_] = reward;
  not_done_[next_] = done ? 0.0f : 1.0f;
  discount_[next_] = discount;
  alpha_[next_] = alpha;
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
}

void ReplayBuffer::Sample(int batch_size, Rng* rng, ReplayBatch* batch) const {
  EnsureShape(&batch->states, batch_size, obs_dim_);
  EnsureShape(&batch->next_states, batch_size, obs_dim_);
  batch->actions.resize(batch_size);
  batch->rewards.resize(batch_size);
  batch->not_done.resize(batch_size);
  batch->discount.resize(batch_size);
  batch->alpha.resize(batch_size);
  for (int b = 0; b < batch_size; ++b) {
    const int i = static_cast<int>(rng->UniformInt(0, size_ - 1));
    const size_t base = static_cast<size_t>(i) * obs_dim_;
    for (int d = 0; d < obs_dim_; ++d) {
      batch->states(b, d) = obs_[base + d];
      batch->next_states(b, d) = next_obs_[base + d];
    }
    batch->actions[b] = actions_[i];
    batch->rewards[b] = rewards_[i];
    batch->not_done[b] = not_done_[i];
    batch->discount[b] = discount_[i];
    batch->alpha[b] = alpha_[i];
  }
}

void ReplayBuffer::Serialize(ByteWriter* out) const {
  out->U32(static_cast<uint32_t>(capacity_));
  out->U32(static_cast<uint32_t>(obs_dim_));
  out->U32(static_cast<uint32_t>(size_));
  out->U32(static_cast<uint32_t>(next_));
  // Only the filled part: a young run's checkpoint stays small.
  const size_t n = static_cast<size_t>(size_);
  out->Floats(obs_.data(), n * obs_dim_);
  out->Floats(next_obs_.data(), n * obs_dim_);
  out->Floats(rewards_.data(), n);
  out->Floats(not_done_.data(), n);
  out->Floats(discount_.data(), n);
  out->Floats(alpha_.data(), n);
  out->U64(n);
  out->Raw(actions_.data(), n * sizeof(int32_t));
}

bool ReplayBuffer::Deserialize(ByteReader* in) {
  const int capacity = static_cast<int>(in->U32());
  const int obs_dim = static_cast<int>(in->U32());
  const int size = static_cast<int>(in->U32());
  const int next = static_cast<int>(in->U32());
  if (!in->ok() || capacity != capacity_ || obs_dim != obs_dim_ || size < 0 || size > capacity ||
      next < 0 || next >= capacity)
    return false;
  const size_t n = static_cast<size_t>(size);
  if (!in->Floats(obs_.data(), n * obs_dim_) || !in->Floats(next_obs_.data(), n * obs_dim_) ||
      !in->Floats(rewards_.data(), n) || !in->Floats(not_done_.data(), n) ||
      !in->Floats(discount_.data(), n) || !in->Floats(alpha_.data(), n))
    return false;
  if (in->U64() != n || !in->Raw(actions_.data(), n * sizeof(int32_t))) return false;
  for (size_t i = 0; i < n; ++i)
    if (actions_[i] < 0 || actions_[i] >= 1 << 16 || !(alpha_[i] > 0.0f && alpha_[i] <= 1.0f))
      return false;
  size_ = size;
  next_ = next;
  return true;
}

}  // namespace engine
