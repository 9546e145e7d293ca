#include "env_core.h"

#include <string>
#include <thread>

#include "engine/rng.h"

namespace artiqn_py {

using engine::Status;

EnvCore::EnvCore(EnvSpec spec, uint64_t seed) : spec_(std::move(spec)), env_(spec_.config, seed) {}

engine::StatusOr<engine::Observation> EnvCore::Reset(std::optional<uint64_t> seed, int stage) {
  if (seed) env_.set_rng_state(engine::Rng(*seed).state());
  if (stage != 1 && stage != 2) return Status::InvalidArgument("stage", "must be 1 or 2");
  engine::ScenarioSpec scenario = spec_.scenario;
  scenario.stage = stage;
  engine::StatusOr<engine::Observation> obs = env_.Reset(scenario);
  if (!obs.ok()) return obs.status();
  running_ = true;
  clearance_m_ = engine::ClearanceAt(env_.world(), env_.position());
  return obs;
}

engine::StatusOr<engine::StepResult> EnvCore::Step(int64_t action) {
  if (!running_)
    return Status::FailedPrecondition("step: the episode has ended (or never began); call reset()");
  if (action < 0 || action >= engine::kNumActions)
    return Status::InvalidArgument(
        "action", "must be an integer in [0, " + std::to_string(engine::kNumActions) + ")");
  engine::StepResult r = env_.Step(static_cast<int>(action));
  running_ = !r.done();
  clearance_m_ = r.clearance_m;
  return r;
}

VectorEnvCore::VectorEnvCore(EnvSpec spec, int num_envs, uint64_t seed, int threads)
    : ended_(static_cast<size_t>(num_envs), 0), threads_(threads) {
  envs_.reserve(static_cast<size_t>(num_envs));
  for (int i = 0; i < num_envs; ++i) envs_.emplace_back(spec, seed + static_cast<uint64_t>(i));
}

Status VectorEnvCore::Reset(const uint64_t* seeds, int stage, float* obs) {
  if (stage != 1 && stage != 2) return Status::InvalidArgument("stage", "must be 1 or 2");
  stage_ = stage;
  for (size_t i = 0; i < envs_.size(); ++i) {
    std::optional<uint64_t> seed;
    if (seeds != nullptr) seed = seeds[i];
    engine::StatusOr<engine::Observation> o = envs_[i].Reset(seed, stage);
    if (!o.ok()) return o.status();
    std::copy(o->begin(), o->end(), obs + i * engine::kObsDim);
    ended_[i] = 0;
  }
  return Status::Ok();
}

void VectorEnvCore::StepRange(int begin, int end, const int64_t* actions, float* obs,
                              double* rewards, bool* terminated, bool* truncated,
                              int8_t* outcomes) {
  for (int i = begin; i < end; ++i) {
    EnvCore& env = envs_[static_cast<size_t>(i)];
    float* o = obs + static_cast<size_t>(i) * engine::kObsDim;
    if (ended_[static_cast<size_t>(i)]) {
      // Actions were checked by the caller; the scenario made a world at the last reset, so it
      // makes one again.
      engine::StatusOr<engine::Observation> first = env.Reset(std::nullopt, stage_);
      std::copy(first->begin(), first->end(), o);
      rewards[i] = 0.0;
      terminated[i] = truncated[i] = false;
      outcomes[i] = static_cast<int8_t>(engine::Outcome::kRunning);
      ended_[static_cast<size_t>(i)] = 0;
      continue;
    }
    const engine::StepResult r = *env.Step(actions[i]);
    std::copy(r.obs.begin(), r.obs.end(), o);
    rewards[i] = static_cast<double>(r.reward);
    terminated[i] = r.outcome == engine::Outcome::kGoal || r.outcome == engine::Outcome::kCollision;
    truncated[i] = r.outcome == engine::Outcome::kTimeout;
    outcomes[i] = static_cast<int8_t>(r.outcome);
    ended_[static_cast<size_t>(i)] = r.done() ? 1 : 0;
  }
}

Status VectorEnvCore::Step(const int64_t* actions, float* obs, double* rewards, bool* terminated,
                           bool* truncated, int8_t* outcomes) {
  const int n = num_envs();
  for (int i = 0; i < n; ++i) {
    if (!ended_[static_cast<size_t>(i)] && !envs_[static_cast<size_t>(i)].running())
      return Status::FailedPrecondition("step: call reset() first");
    if (actions[i] < 0 || actions[i] >= engine::kNumActions)
      return Status::InvalidArgument(
          "actions[" + std::to_string(i) + "]",
          "must be an integer in [0, " + std::to_string(engine::kNumActions) + ")");
  }
  // Two threads pay off only when each has enough environments to outweigh starting it.
  const int threads = n >= 256 ? std::min(threads_, 2) : 1;
  if (threads == 1) {
    StepRange(0, n, actions, obs, rewards, terminated, truncated, outcomes);
  } else {
    const int half = n / 2;
    std::thread other(
        [&] { StepRange(half, n, actions, obs, rewards, terminated, truncated, outcomes); });
    StepRange(0, half, actions, obs, rewards, terminated, truncated, outcomes);
    other.join();
  }
  return Status::Ok();
}

}  // namespace artiqn_py
