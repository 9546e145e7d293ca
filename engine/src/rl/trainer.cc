#include "engine/rl/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "engine/blob.h"
#include "engine/rl/config_json.h"
#include "engine/version.h"
#include "rl/header_count.h"

namespace engine {
namespace {

using nlohmann::json;

constexpr char kCheckpointMagic[8] = {'A', 'R', 'T', 'I', 'Q', 'N', 'C', 'K'};

double NowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void WriteRng(const RngState& s, ByteWriter* w) {
  for (uint64_t word : s.s) w->U64(word);
  w->U8(s.has_spare_normal ? 1 : 0);
  w->F64(s.spare_normal);
}

RngState ReadRng(ByteReader* r) {
  RngState s;
  for (uint64_t& word : s.s) word = r->U64();
  s.has_spare_normal = r->U8() != 0;
  s.spare_normal = r->F64();
  return s;
}

void WriteParams(const ParamList& params, ByteWriter* w) {
  for (const ParamSpan& p : params) w->Floats(p.value, static_cast<size_t>(p.size));
}

bool ReadParams(const ParamList& params, ByteReader* r) {
  for (const ParamSpan& p : params)
    if (!r->Floats(p.value, static_cast<size_t>(p.size))) return false;
  return true;
}

PilotConfig ActingPilotConfig(const TrainConfig& config) {
  PilotConfig pc;
  pc.k_policy = config.k_policy;
  pc.rtv_levels = config.rtv_levels;
  pc.rtv_formula = config.rtv_formula;
  pc.with_rtv = false;  // acting during training needs only the action
  pc.v_max_mps = config.env.v_max_mps;
  pc.threads = config.threads;  // acting runs on the learn threads (see PlayEpisode)
  return pc;
}

}  // namespace

Trainer::Trainer(const TrainConfig& config)
    : config_(WithInputDim(config)),
      rng_(DeriveSeed(config.seed, 1)),
      env_(config.env, DeriveSeed(config.seed, 2)),
      replay_(config.replay_capacity, config_.net.obs_dim),
      curriculum_(config.curriculum_success, config.curriculum_window),
      start_curriculum_(config.far_start_window, config.far_start_success, config.far_start_step),
      n_step_(config.n_step, config.gamma, config_.net.obs_dim),
      history_(config.obs_history),
      input_(static_cast<size_t>(config_.net.obs_dim)),
      next_checkpoint_frames_(config.checkpoint_every_frames),
      next_heldout_frames_(config.heldout_every_frames) {
  Rng init_rng(DeriveSeed(config.seed, 3));
  learner_ = MakeLearner(config_, &init_rng);
  pilot_ = std::make_unique<Pilot>(learner_->MakePilot(ActingPilotConfig(config_)));
}

StatusOr<std::unique_ptr<Trainer>> Trainer::Create(const TrainConfig& config) {
  ENGINE_RETURN_IF_ERROR(config.Validate());
  return std::unique_ptr<Trainer>(new Trainer(config));
}

float Trainer::Epsilon() const {
  const double decay_frames =
      static_cast<double>(config_.epsilon_decay_fraction) * static_cast<double>(config_.frames);
  if (decay_frames <= 0.0 || static_cast<double>(frames_) >= decay_frames)
    return config_.epsilon_end;
  const double progress = static_cast<double>(frames_) / decay_frames;
  return config_.epsilon_start +
         (config_.epsilon_end - config_.epsilon_start) * static_cast<float>(progress);
}

Status Trainer::PlayEpisode(const TrainCallbacks& callbacks, double run_start_s,
                            int64_t run_start_frames) {
  ScenarioSpec spec;
  spec.kind = ScenarioKind::kTraining;
  spec.stage = curriculum_.stage();
  if (config_.far_start) spec.start_level = start_curriculum_.level();
  StatusOr<Observation> first = env_.Reset(spec);
  if (!first.ok()) return first.status();
  Observation obs = *first;
  history_.Reset(obs);
  // alpha ~ U(0, 1]: 1 - U[0, 1) never draws 0, which would collapse every tau to 0.
  const float alpha = config_.cvar_training ? 1.0f - rng_.Uniform01f() : 1.0f;
  pilot_->set_fixed_alpha(alpha);

  float episode_return = 0.0f;
  double loss_sum = 0.0;
  int learn_steps = 0;
  int steps = 0;
  StepResult step;
  while (true) {
    int action;
    if (rng_.Uniform01f() < Epsilon()) {
      action = static_cast<int>(rng_.UniformInt(0, kNumActions - 1));
    } else {
      // On the learn threads too: a 32-row decision split in two runs faster than on one thread.
      action = pilot_->DecideOnInput(history_.data(), &rng_).action;
    }
    step = env_.Step(action);
    // The input this step acted on, then the next one.
    std::copy(history_.data(), history_.data() + history_.dim(), input_.begin());
    history_.Push(step.obs);
    const bool terminal = step.outcome == Outcome::kGoal || step.outcome == Outcome::kCollision ||
                          (step.outcome == Outcome::kTimeout && !config_.bootstrap_on_timeout);
    const float stored_reward =
        config_.shaping_per_m > 0.0f
            ? ShapedReward(step.reward, config_.gamma, config_.shaping_per_m, obs[2], step.obs[2],
                           terminal)
            : step.reward;
    n_step_.Add(input_.data(), action, stored_reward, history_.data(), terminal, step.done(),
                &replay_, alpha);
    ++frames_;
    ++steps;
    episode_return += step.reward;
    obs = step.obs;
    if (replay_.size() >= config_.batch_size && frames_ % config_.learn_every_steps == 0) {
      replay_.Sample(config_.batch_size, &rng_, &batch_);
      const LearnStats stats = learner_->Learn(batch_, &rng_);
      if (!std::isfinite(stats.loss)) {
        ++nan_losses_;
        return Status::Internal("learning produced a non-finite loss at frame " +
                                std::to_string(frames_));
      }
      loss_sum += static_cast<double>(stats.loss);
      ++learn_steps;
    }
    if (step.done()) break;
    if (frames_ >= config_.frames) {  // budget spent mid-episode: not counted
      n_step_.Clear();
      return Status::Ok();
    }
  }

  curriculum_.Record(step.outcome == Outcome::kGoal);
  if (config_.far_start) start_curriculum_.Record(step.outcome == Outcome::kGoal);
  recent_outcomes_.push_back(static_cast<uint8_t>(step.outcome));
  if (recent_outcomes_.size() > kOutcomeWindow) recent_outcomes_.pop_front();
  if (callbacks.on_episode) {
    TrainEvent e;
    e.episode = curriculum_.episodes();
    e.frames = frames_;
    e.episode_return = episode_return;
    e.outcome = step.outcome;
    e.steps = steps;
    e.alpha = alpha;
    e.epsilon = Epsilon();
    e.loss = learn_steps > 0 ? static_cast<float>(loss_sum / learn_steps) : 0.0f;
    e.stage = curriculum_.stage();
    e.start_level = config_.far_start ? start_curriculum_.level() : -1.0f;
    e.success_rate = curriculum_.success_rate();
    int collisions = 0, timeouts = 0;
    for (uint8_t o : recent_outcomes_) {
      collisions += o == static_cast<uint8_t>(Outcome::kCollision) ? 1 : 0;
      timeouts += o == static_cast<uint8_t>(Outcome::kTimeout) ? 1 : 0;
    }
    const double n_recent = static_cast<double>(recent_outcomes_.size());
    e.collision_rate = collisions / n_recent;
    e.timeout_rate = timeouts / n_recent;
    e.elapsed_s = NowSeconds() - run_start_s;
    const double run_frames = static_cast<double>(frames_ - run_start_frames);
    e.frames_per_s = e.elapsed_s > 0 ? run_frames / e.elapsed_s : 0.0;
    e.eta_s =
        e.frames_per_s > 0 ? static_cast<double>(config_.frames - frames_) / e.frames_per_s : 0.0;
    callbacks.on_episode(e);
  }
  return Status::Ok();
}

double HeldoutScore(const HeldoutEvent& e) {
  if (e.rows.empty()) return 0.0;
  double sum = 0.0;
  for (const EvalRow& r : e.rows) sum += r.success_rate;
  return sum / static_cast<double>(e.rows.size());
}

StatusOr<HeldoutEvent> Trainer::HeldoutCheck() const {
  const double start_s = NowSeconds();
  const Model model = ExportModel();
  PilotConfig pc = ActingPilotConfig(config_);
  pc.alpha = 1.0f;
  const bool dqn = config_.algo == Algo::kDqn;
  const std::vector<AgentSpec> agents = {
      {dqn ? "DQN" : "IQN(1.0)", dqn ? AgentKind::kDqn : AgentKind::kIqnFixed, &model, pc}};
  EvalConfig ec;
  ec.env = config_.env;
  ec.n_obs = HeldoutNObs();
  ec.episodes = config_.heldout_episodes;
  ec.seed = config_.heldout_seed;
  ec.threads = config_.threads;
  StatusOr<EvalResult> result = RunEvaluation(ec, agents);
  if (!result.ok()) return result.status();
  HeldoutEvent e;
  e.frames = frames_;
  e.episode = curriculum_.episodes();
  e.agent = agents[0].name;
  e.rows = std::move(result->rows);
  e.seconds = NowSeconds() - start_s;
  return e;
}

double Trainer::wall_time_s() const {
  return wall_time_s_ + (run_start_s_ > 0.0 ? NowSeconds() - run_start_s_ : 0.0);
}

Status Trainer::Run(const TrainCallbacks& callbacks) {
  run_start_s_ = NowSeconds();
  const double start_s = run_start_s_;
  const int64_t start_frames = frames_;
  auto heldout = [&]() -> Status {
    if (!callbacks.on_heldout) return Status::Ok();
    StatusOr<HeldoutEvent> e = HeldoutCheck();
    if (!e.ok()) return e.status();
    last_heldout_frames_ = frames_;
    callbacks.on_heldout(*e);
    return Status::Ok();
  };
  auto finish = [&](Status status) {
    // A run that spent its budget ends with a check of what it ships, once it is at least one
    // period long (short test runs skip it).
    if (status.ok() && config_.heldout_every_frames > 0 &&
        frames_ >= config_.heldout_every_frames && frames_ != last_heldout_frames_) {
      const Status s = heldout();
      if (!s.ok()) status = s;
    }
    wall_time_s_ = wall_time_s();
    run_start_s_ = 0.0;
    // A numerical failure leaves no checkpoint: resuming it would only fail again. A periodic
    // checkpoint taken at this very frame already says everything.
    if (callbacks.on_checkpoint && status.code() != StatusCode::kInternal &&
        frames_ != last_checkpoint_frames_)
      callbacks.on_checkpoint(frames_, Checkpoint());
    return status;
  };
  while (frames_ < config_.frames &&
         (config_.max_episodes == 0 || curriculum_.episodes() < config_.max_episodes)) {
    Status status = PlayEpisode(callbacks, start_s, start_frames);
    if (!status.ok()) return finish(status);
    if (config_.heldout_every_frames > 0 && frames_ >= next_heldout_frames_ &&
        frames_ < config_.frames) {
      while (next_heldout_frames_ <= frames_) next_heldout_frames_ += config_.heldout_every_frames;
      const Status checked = heldout();
      if (!checked.ok()) return finish(checked);
    }
    if (frames_ >= next_checkpoint_frames_) {
      while (next_checkpoint_frames_ <= frames_)
        next_checkpoint_frames_ += config_.checkpoint_every_frames;
      if (callbacks.on_checkpoint && frames_ < config_.frames) {
        callbacks.on_checkpoint(frames_, Checkpoint());
        last_checkpoint_frames_ = frames_;
      }
    }
    if (callbacks.should_stop && callbacks.should_stop())
      return finish(Status::Cancelled("stopped on request at frame " + std::to_string(frames_)));
  }
  return finish(Status::Ok());
}

std::vector<uint8_t> Trainer::Checkpoint() const {
  json header;
  header["format"] = "artiqn-checkpoint";
  header["train_config"] = json::parse(TrainConfigToJson(config_));
  header["frames"] = frames_;
  header["episodes"] = curriculum_.episodes();
  header["stage"] = curriculum_.stage();
  header["next_checkpoint_frames"] = next_checkpoint_frames_;
  header["next_heldout_frames"] = next_heldout_frames_;
  header["wall_time_s"] = wall_time_s();
  header["nan_losses"] = nan_losses_;
  header["build_rev"] = BuildRevision();
  std::string recent;  // one digit per episode: the Outcome codes
  for (uint8_t o : recent_outcomes_) recent += static_cast<char>('0' + o);
  header["recent_outcomes"] = recent;

  ByteWriter w;
  WriteParams(learner_->OnlineParams(), &w);
  WriteParams(learner_->TargetParams(), &w);
  const Adam& adam = learner_->optimizer();
  w.I64(adam.step_count);
  for (size_t i = 0; i < adam.m.size(); ++i) {
    w.Floats(adam.m[i].data(), adam.m[i].size());
    w.Floats(adam.v[i].data(), adam.v[i].size());
  }
  replay_.Serialize(&w);
  WriteRng(rng_.state(), &w);
  WriteRng(env_.rng_state(), &w);
  curriculum_.Serialize(&w);
  start_curriculum_.Serialize(&w);
  return BuildContainer(kCheckpointMagic, header.dump(), w.bytes());
}

StatusOr<std::unique_ptr<Trainer>> Trainer::Resume(const std::vector<uint8_t>& checkpoint) {
  StatusOr<Container> c = ParseContainer(kCheckpointMagic, "checkpoint", checkpoint);
  if (!c.ok()) return c.status();
  const json header = json::parse(c->header_json, nullptr, false);
  if (header.is_discarded() || !header.contains("train_config"))
    return Status::Corrupt("checkpoint header is not valid");
  StatusOr<TrainConfig> config = TrainConfigFromJson(header["train_config"].dump());
  if (!config.ok()) return Status::Corrupt("checkpoint config: " + config.status().ToString());
  std::unique_ptr<Trainer> t(new Trainer(*config));
  constexpr uint64_t kInt64Max = std::numeric_limits<int64_t>::max();
  const std::string what = "checkpoint header: ";
  ENGINE_RETURN_IF_ERROR(ReadHeaderCount(header, what, "frames", true, 0, kInt64Max, &t->frames_));
  ENGINE_RETURN_IF_ERROR(ReadHeaderCount(header, what, "next_checkpoint_frames", true, 0, kInt64Max,
                                         &t->next_checkpoint_frames_));
  t->next_heldout_frames_ = t->config_.heldout_every_frames;  // absent in older checkpoints
  ENGINE_RETURN_IF_ERROR(ReadHeaderCount(header, what, "next_heldout_frames", false, 0, kInt64Max,
                                         &t->next_heldout_frames_));
  ENGINE_RETURN_IF_ERROR(
      ReadHeaderCount(header, what, "nan_losses", false, 0, kInt64Max, &t->nan_losses_));
  try {
    t->wall_time_s_ = header.at("wall_time_s").get<double>();
    for (char ch : header.value("recent_outcomes", std::string())) {  // absent in old checkpoints
      if (ch < '1' || ch > '3' || t->recent_outcomes_.size() >= kOutcomeWindow)
        return Status::Corrupt("checkpoint header: recent_outcomes is not valid");
      t->recent_outcomes_.push_back(static_cast<uint8_t>(ch - '0'));
    }
  } catch (const json::exception& e) {
    return Status::Corrupt(std::string("checkpoint header: ") + e.what());
  }
  ByteReader r(c->payload.data(), c->payload.size());
  bool ok =
      ReadParams(t->learner_->OnlineParams(), &r) && ReadParams(t->learner_->TargetParams(), &r);
  Adam& adam = t->learner_->optimizer();
  adam.step_count = r.I64();
  for (size_t i = 0; ok && i < adam.m.size(); ++i)
    ok = r.Floats(adam.m[i].data(), adam.m[i].size()) &&
         r.Floats(adam.v[i].data(), adam.v[i].size());
  ok = ok && t->replay_.Deserialize(&r);
  if (ok) {
    t->rng_.set_state(ReadRng(&r));
    t->env_.set_rng_state(ReadRng(&r));
    ok = t->curriculum_.Deserialize(&r) && t->start_curriculum_.Deserialize(&r);
  }
  if (!ok || !r.ok() || r.remaining() != 0)
    return Status::Corrupt("checkpoint payload does not match its config (truncated or foreign)");
  return t;
}

Model Trainer::ExportModel() const {
  Model model;
  learner_->ExportWeights(&model);
  model.info.preset = config_.preset;
  model.info.seed = config_.seed;
  model.info.frames = frames_;
  model.info.episodes = curriculum_.episodes();
  model.info.wall_time_s = wall_time_s();
  model.info.build_rev = BuildRevision();
  model.info.train_config_json = TrainConfigToJson(config_);
  model.info.k_policy = config_.k_policy;
  model.info.rtv_levels = config_.rtv_levels;
  return model;
}

}  // namespace engine
