// Trainer: the paper's training loop (Section III-E) with curriculum, epsilon-greedy acting under
// a per-episode CVaR alpha, one learning step per environment step, periodic checkpoints and an
// exact resume. Progress leaves through callbacks so the CLI prints it and the server stores it.
//
// Determinism: a run is a pure function of its TrainConfig (seed included; for the DQN also of
// the thread count, see docs/architecture.md). A checkpoint is taken at an episode boundary and
// holds everything that moves (weights, target, Adam moments, replay, epsilon position, curriculum,
// all RNG states), so a resumed run continues bit for bit as if it had never stopped. Run() sets
// Eigen's process-wide GEMM thread count to config.threads, for learning and acting.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <vector>

#include "engine/env/nav_env.h"
#include "engine/rl/curriculum.h"
#include "engine/rl/evaluator.h"
#include "engine/rl/learner.h"
#include "engine/rl/model.h"
#include "engine/rl/obs_history.h"
#include "engine/rl/pilot.h"
#include "engine/rl/replay.h"
#include "engine/rl/returns.h"
#include "engine/rl/train_config.h"

namespace engine {

struct TrainEvent {
  int64_t episode = 0;  // 1-based index of the episode that just ended
  int64_t frames = 0;   // environment steps so far
  float episode_return = 0.0f;
  Outcome outcome = Outcome::kRunning;
  int steps = 0;
  float alpha = 1.0f;         // the episode's CVaR alpha
  float epsilon = 1.0f;       // at the episode's end
  float loss = 0.0f;          // mean learning loss over the episode (0 before learning starts)
  int stage = 1;              // curriculum stage
  float start_level = -1.0f;  // far-start level in [0, 1]; -1 without the far-start curriculum
  double success_rate = 0.0;  // over the curriculum window (or cumulative)
  // Over the last kOutcomeWindow episodes (for plots; the curriculum uses success_rate).
  double collision_rate = 0.0, timeout_rate = 0.0;
  double frames_per_s = 0.0;  // since Run() started
  double elapsed_s = 0.0;
  double eta_s = 0.0;  // to the frame budget at the current speed
};

// The held-out check (TrainConfig::heldout_*): one row per n_obs of the greedy policy.
struct HeldoutEvent {
  int64_t frames = 0;
  int64_t episode = 0;  // the episode after which it ran
  std::string agent;    // "IQN(1.0)" or "DQN"
  std::vector<EvalRow> rows;
  double seconds = 0.0;  // wall time of the check
};
// The n_obs of every held-out check.
inline const std::vector<int>& HeldoutNObs() {
  static const std::vector<int> kNObs = {6, 12};
  return kNObs;
}

// The score model selection ranks held-out checks by: the mean success over their rows.
double HeldoutScore(const HeldoutEvent& e);

struct TrainCallbacks {
  std::function<void(const TrainEvent&)> on_episode;
  std::function<void(const HeldoutEvent&)> on_heldout;  // may be empty
  // Called with a checkpoint every checkpoint_every_frames (at the next episode end) and once at
  // the end of Run(). May be empty.
  std::function<void(int64_t frames, const std::vector<uint8_t>& checkpoint)> on_checkpoint;
  // Polled at every episode end; true stops the run there (after a final checkpoint).
  std::function<bool()> should_stop;
};

class Trainer {
 public:
  static StatusOr<std::unique_ptr<Trainer>> Create(const TrainConfig& config);
  // Restores a trainer from checkpoint bytes (its config comes from the checkpoint).
  static StatusOr<std::unique_ptr<Trainer>> Resume(const std::vector<uint8_t>& checkpoint);

  // Trains until the frame budget (or max_episodes) is spent or should_stop() says so.
  // Returns Cancelled when stopped early, Internal on a numerical failure (NaN loss).
  Status Run(const TrainCallbacks& callbacks);

  std::vector<uint8_t> Checkpoint() const;
  // The current online network as a model file, with the header filled in.
  Model ExportModel() const;

  const TrainConfig& config() const { return config_; }
  int64_t frames() const { return frames_; }
  int64_t episodes() const { return curriculum_.episodes(); }
  int stage() const { return curriculum_.stage(); }
  float Epsilon() const;       // at the current frame
  double wall_time_s() const;  // training time over all runs and resumes

 private:
  explicit Trainer(const TrainConfig& config);
  Status PlayEpisode(const TrainCallbacks& callbacks, double run_start_s, int64_t run_start_frames);
  // The held-out check of the current online network (see TrainConfig::heldout_every_frames).
  StatusOr<HeldoutEvent> HeldoutCheck() const;

  TrainConfig config_;
  Rng rng_;     // acting (epsilon, random actions, taus), replay sampling, per-episode alpha
  NavEnv env_;  // owns the environment Rng
  std::unique_ptr<Learner> learner_;
  std::unique_ptr<Pilot> pilot_;  // acts with the learner's online network
  ReplayBuffer replay_;
  ReplayBatch batch_;
  Curriculum curriculum_;
  StartCurriculum start_curriculum_;  // used only with config.far_start
  NStepAccumulator n_step_;
  ObservationHistory history_;  // the network input of the current step
  std::vector<float> input_;    // the previous step's input, for its transition
  static constexpr size_t kOutcomeWindow = 100;
  std::deque<uint8_t> recent_outcomes_;  // Outcome codes of the last kOutcomeWindow episodes
  int64_t frames_ = 0;
  int64_t next_checkpoint_frames_ = 0;
  int64_t next_heldout_frames_ = 0;
  int64_t last_heldout_frames_ = -1;
  int64_t last_checkpoint_frames_ = -1;  // frames of the last periodic checkpoint of this Run()
  double wall_time_s_ = 0.0;             // accumulated over finished runs
  double run_start_s_ = 0.0;             // > 0 while Run() is active
  int64_t nan_losses_ = 0;
};

}  // namespace engine
