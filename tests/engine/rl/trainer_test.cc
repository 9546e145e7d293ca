#include "engine/rl/trainer.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/engine/rl/tiny_config.h"

namespace engine {
namespace {

std::vector<float> Weights(const Trainer& t) {
  Model m = t.ExportModel();
  std::vector<float> out;
  for (const ParamSpan& p : m.Params()) out.insert(out.end(), p.value, p.value + p.size);
  return out;
}

struct RunLog {
  std::vector<TrainEvent> events;
  std::vector<std::pair<int64_t, std::vector<uint8_t>>> checkpoints;
};

RunLog RunToEnd(Trainer* t, std::vector<HeldoutEvent>* heldout = nullptr) {
  RunLog log;
  TrainCallbacks cb;
  if (heldout != nullptr)
    cb.on_heldout = [heldout](const HeldoutEvent& e) { heldout->push_back(e); };
  cb.on_episode = [&](const TrainEvent& e) { log.events.push_back(e); };
  cb.on_checkpoint = [&](int64_t f, const std::vector<uint8_t>& b) {
    log.checkpoints.push_back({f, b});
  };
  EXPECT_TRUE(t->Run(cb).ok());
  return log;
}

TEST(Trainer, SameSeedGivesIdenticalWeightsAndEvents) {
  for (Algo algo : {Algo::kIqn, Algo::kDqn}) {
    TrainConfig c = TinyTrainConfig(7);
    c.algo = algo;
    auto a = std::move(Trainer::Create(c).value());
    auto b = std::move(Trainer::Create(c).value());
    RunLog la = RunToEnd(a.get()), lb = RunToEnd(b.get());
    EXPECT_EQ(Weights(*a), Weights(*b));
    ASSERT_EQ(la.events.size(), lb.events.size());
    for (size_t i = 0; i < la.events.size(); ++i) {
      EXPECT_EQ(la.events[i].episode_return, lb.events[i].episode_return);
      EXPECT_EQ(la.events[i].loss, lb.events[i].loss);
    }
    c.seed = 8;
    auto other = std::move(Trainer::Create(c).value());
    RunToEnd(other.get());
    EXPECT_NE(Weights(*a), Weights(*other));
  }
}

// The reference preset's own shapes, so acting (32 rows) and learning (256 rows) both split over
// the two threads; epsilon starts low so most steps act through the network.
TEST(Trainer, IqnTrainingIsIdenticalOnOneAndTwoThreads) {
  auto train = [](int threads) {
    TrainConfig c = TrainPresetReference();
    c.seed = 5;
    c.frames = 120;
    c.epsilon_start = 0.2f;
    c.threads = threads;
    auto t = std::move(Trainer::Create(c).value());
    RunToEnd(t.get());
    return Weights(*t);
  };
  const std::vector<float> one = train(1), two = train(2);
  ASSERT_EQ(one.size(), two.size());
  size_t differing = 0;
  for (size_t i = 0; i < one.size(); ++i) differing += one[i] != two[i] ? 1 : 0;
  EXPECT_EQ(differing, 0u) << "of " << one.size() << " parameters";
}

TEST(Trainer, ResumeContinuesBitForBit) {
  TrainConfig c = TinyTrainConfig(11);
  auto straight = std::move(Trainer::Create(c).value());
  RunLog full = RunToEnd(straight.get());
  ASSERT_GE(full.checkpoints.size(), 2u);  // periodic ones plus the final one
  const auto& [frames_at, bytes] = full.checkpoints.front();
  ASSERT_LT(frames_at, c.frames);

  StatusOr<std::unique_ptr<Trainer>> resumed = Trainer::Resume(bytes);
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  EXPECT_EQ((*resumed)->frames(), frames_at);
  RunLog rest = RunToEnd(resumed->get());
  EXPECT_EQ(Weights(*straight), Weights(**resumed));
  EXPECT_EQ((*resumed)->frames(), straight->frames());
  EXPECT_EQ((*resumed)->episodes(), straight->episodes());
  // The resumed run's events are the tail of the straight run's.
  ASSERT_FALSE(rest.events.empty());
  const size_t offset = full.events.size() - rest.events.size();
  for (size_t i = 0; i < rest.events.size(); ++i) {
    EXPECT_EQ(rest.events[i].episode, full.events[offset + i].episode);
    EXPECT_EQ(rest.events[i].episode_return, full.events[offset + i].episode_return);
    EXPECT_EQ(rest.events[i].collision_rate, full.events[offset + i].collision_rate);
    EXPECT_EQ(rest.events[i].timeout_rate, full.events[offset + i].timeout_rate);
  }
}

// Every lever on at once (shaping, 3-step returns, far starts, timeouts bootstrapped, a memory of
// three observations): still a pure function of the seed, and a resume continues it bit for bit.
TEST(Trainer, LeversKeepTrainingsDeterministicAndResumable) {
  TrainConfig c = TinyTrainConfig(12);
  c.env = PresetReference();
  c.frames = 900;
  c.shaping_per_m = 1.0f;
  c.n_step = 3;
  c.far_start = true;
  c.far_start_window = 2;
  c.far_start_success = 0.0f;  // moves out every two episodes
  c.bootstrap_on_timeout = true;
  c.obs_history = 3;
  auto a = std::move(Trainer::Create(c).value());
  RunLog la = RunToEnd(a.get());
  auto b = std::move(Trainer::Create(c).value());
  RunToEnd(b.get());
  EXPECT_EQ(Weights(*a), Weights(*b));
  ASSERT_GE(la.events.size(), 4u);
  EXPECT_EQ(la.events[0].start_level, 0.0f);
  EXPECT_FLOAT_EQ(la.events[1].start_level, 0.1f);  // after the first window of two
  EXPECT_FLOAT_EQ(la.events[3].start_level, 0.2f);

  ASSERT_GE(la.checkpoints.size(), 2u);
  StatusOr<std::unique_ptr<Trainer>> resumed = Trainer::Resume(la.checkpoints.front().second);
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  RunLog rest = RunToEnd(resumed->get());
  EXPECT_EQ(Weights(*a), Weights(**resumed));
  ASSERT_FALSE(rest.events.empty());
  EXPECT_EQ(rest.events.back().start_level, la.events.back().start_level);

  // The memory widens the network's input to three observations.
  const Model exported = a->ExportModel();
  EXPECT_EQ(exported.info.net.obs_dim, 3 * kObsDim);
  EXPECT_EQ(exported.iqn.spec().obs_dim, 3 * kObsDim);

  // Each lever changes the training (so none is silently ignored).
  for (int lever = 0; lever < 3; ++lever) {
    TrainConfig d = c;
    if (lever == 0) d.shaping_per_m = 0.0f;
    if (lever == 1) d.n_step = 1;
    if (lever == 2) d.far_start = false;
    auto t = std::move(Trainer::Create(d).value());
    RunToEnd(t.get());
    EXPECT_NE(Weights(*t), Weights(*a)) << "lever " << lever;
  }
}

TEST(Trainer, WithoutTheFarStartCurriculumEventsHaveNoLevel) {
  auto t = std::move(Trainer::Create(TinyTrainConfig(3)).value());
  const RunLog log = RunToEnd(t.get());
  ASSERT_FALSE(log.events.empty());
  for (const TrainEvent& e : log.events) EXPECT_EQ(e.start_level, -1.0f);
}

// The held-out check reads the networks and nothing else: the same training with and without
// it; its rows are the fixed-start suite at n_obs 6 and 12, every period and at the end.
TEST(Trainer, HeldoutChecksDoNotChangeTheTraining) {
  TrainConfig c = TinyTrainConfig(9);
  c.frames = 700;
  c.heldout_every_frames = 300;
  c.heldout_episodes = 3;
  auto with = std::move(Trainer::Create(c).value());
  std::vector<HeldoutEvent> checks;
  const RunLog lw = RunToEnd(with.get(), &checks);
  auto without = std::move(Trainer::Create(c).value());
  const RunLog lo = RunToEnd(without.get());
  EXPECT_EQ(Weights(*with), Weights(*without));
  ASSERT_EQ(lw.events.size(), lo.events.size());
  for (size_t i = 0; i < lw.events.size(); ++i)
    EXPECT_EQ(lw.events[i].episode_return, lo.events[i].episode_return);

  // At the first episode end past each multiple of 300 (an episode may cover several), and at
  // the end of the run.
  ASSERT_GE(checks.size(), 2u);
  int64_t period = 300;
  for (size_t i = 0; i + 1 < checks.size(); ++i) {
    EXPECT_GE(checks[i].frames, period);
    EXPECT_LT(checks[i].frames, c.frames);
    while (period <= checks[i].frames) period += 300;
  }
  EXPECT_EQ(checks.back().frames, c.frames);
  for (const HeldoutEvent& e : checks) {
    EXPECT_EQ(e.agent, "IQN(1.0)");
    ASSERT_EQ(e.rows.size(), 2u);
    EXPECT_EQ(e.rows[0].n_obs, 6);
    EXPECT_EQ(e.rows[1].n_obs, 12);
    for (const EvalRow& r : e.rows) {
      EXPECT_EQ(r.episodes, 3);
      EXPECT_NEAR(r.success_rate + r.collision_rate + r.timeout_rate, 1.0, 1e-9);
    }
  }
  // A check is an evaluation of the network at that moment: the last one is the shipped model's.
  Model shipped = with->ExportModel();
  PilotConfig pc;
  pc.k_policy = c.k_policy;
  pc.with_rtv = false;
  EvalConfig ec;
  ec.env = c.env;
  ec.n_obs = {6, 12};
  ec.episodes = 3;
  ec.seed = c.heldout_seed;
  const StatusOr<EvalResult> direct =
      RunEvaluation(ec, {{"IQN(1.0)", AgentKind::kIqnFixed, &shipped, pc}});
  ASSERT_TRUE(direct.ok());
  for (size_t i = 0; i < 2; ++i)
    EXPECT_EQ(direct->rows[i].success_rate, checks.back().rows[i].success_rate);
}

TEST(Trainer, HeldoutSuiteMustNotBeTableII) {
  TrainConfig c = TinyTrainConfig(1);
  c.heldout_seed = kTable2SuiteSeed;
  EXPECT_EQ(Trainer::Create(c).status().field(), "heldout_seed");
  c.heldout_seed = 4242;
  c.n_step = 0;
  EXPECT_EQ(Trainer::Create(c).status().field(), "n_step");
  c.n_step = 3;
  c.shaping_per_m = -1.0f;
  EXPECT_EQ(Trainer::Create(c).status().field(), "shaping_per_m");
  c.shaping_per_m = 1.0f;
  c.far_start_step = 0.0f;
  EXPECT_EQ(Trainer::Create(c).status().field(), "far_start_step");
}

TEST(Trainer, ResumeRefusesDamagedCheckpoints) {
  auto t = std::move(Trainer::Create(TinyTrainConfig(2)).value());
  std::vector<uint8_t> bytes = t->Checkpoint();
  std::vector<uint8_t> cut(bytes.begin(), bytes.end() - 10);
  EXPECT_EQ(Trainer::Resume(cut).status().code(), StatusCode::kCorrupt);
  bytes[bytes.size() / 3] ^= 1;
  EXPECT_EQ(Trainer::Resume(bytes).status().code(), StatusCode::kCorrupt);
}

// The header's frame counters are integers in range, never cast from any number: "frames": 1e30
// was undefined behaviour (tests/fuzz/corpus/checkpoint_fuzz/regression-*).
TEST(Trainer, ResumeRefusesHeaderCountsOutOfRange) {
  auto t = std::move(Trainer::Create(TinyTrainConfig(2)).value());
  StatusOr<Container> c = ParseContainer("ARTIQNCK", "checkpoint", t->Checkpoint());
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  const nlohmann::json good = nlohmann::json::parse(c->header_json);
  for (const char* key :
       {"frames", "next_checkpoint_frames", "next_heldout_frames", "nan_losses"}) {
    for (const nlohmann::json& bad :
         {nlohmann::json(1e30), nlohmann::json(-1e30), nlohmann::json(-1), nlohmann::json(2.5)}) {
      nlohmann::json header = good;
      header[key] = bad;
      StatusOr<std::unique_ptr<Trainer>> r =
          Trainer::Resume(BuildContainer("ARTIQNCK", header.dump(), c->payload));
      ASSERT_FALSE(r.ok()) << key << " = " << bad.dump();
      EXPECT_EQ(r.status().code(), StatusCode::kCorrupt);
      EXPECT_NE(r.status().message().find(key), std::string::npos) << r.status().message();
    }
  }
  EXPECT_TRUE(Trainer::Resume(BuildContainer("ARTIQNCK", good.dump(), c->payload)).ok());
}

TEST(Trainer, EpsilonDecaysLinearlyThenHolds) {
  TrainConfig c = TinyTrainConfig(1);
  c.frames = 1000;
  auto t = std::move(Trainer::Create(c).value());
  EXPECT_FLOAT_EQ(t->Epsilon(), 1.0f);
  RunLog log = RunToEnd(t.get());
  for (const TrainEvent& e : log.events) {
    const double expected =
        e.frames >= 250 ? 0.2 : 1.0 - 0.8 * static_cast<double>(e.frames) / 250.0;
    EXPECT_NEAR(e.epsilon, expected, 1e-5) << e.frames;
  }
}

TEST(Trainer, EventsCarryEpisodeFacts) {
  TrainConfig c = TinyTrainConfig(3);
  auto t = std::move(Trainer::Create(c).value());
  RunLog log = RunToEnd(t.get());
  ASSERT_FALSE(log.events.empty());
  int64_t steps = 0;
  for (size_t i = 0; i < log.events.size(); ++i) {
    const TrainEvent& e = log.events[i];
    EXPECT_EQ(e.episode, static_cast<int64_t>(i) + 1);
    EXPECT_NE(e.outcome, Outcome::kRunning);
    EXPECT_GT(e.alpha, 0.0f);
    EXPECT_LE(e.alpha, 1.0f);
    EXPECT_GE(e.frames_per_s, 0.0);
    steps += e.steps;
    EXPECT_EQ(e.frames, steps);
    // The outcome rates are over the last 100 episodes: recount them from the log.
    int collisions = 0, timeouts = 0, n = 0;
    for (size_t j = i + 1 > 100 ? i + 1 - 100 : 0; j <= i; ++j, ++n) {
      collisions += log.events[j].outcome == Outcome::kCollision ? 1 : 0;
      timeouts += log.events[j].outcome == Outcome::kTimeout ? 1 : 0;
    }
    EXPECT_DOUBLE_EQ(e.collision_rate, static_cast<double>(collisions) / n) << i;
    EXPECT_DOUBLE_EQ(e.timeout_rate, static_cast<double>(timeouts) / n) << i;
  }
  EXPECT_LE(steps, c.frames);
}

TEST(Trainer, StopRequestEndsAtAnEpisodeBoundaryWithACheckpoint) {
  auto t = std::move(Trainer::Create(TinyTrainConfig(4)).value());
  int episodes = 0;
  int checkpoints = 0;
  TrainCallbacks cb;
  cb.on_episode = [&](const TrainEvent&) { ++episodes; };
  cb.on_checkpoint = [&](int64_t, const std::vector<uint8_t>&) { ++checkpoints; };
  cb.should_stop = [&] { return episodes >= 2; };
  const Status s = t->Run(cb);
  EXPECT_EQ(s.code(), StatusCode::kCancelled);
  EXPECT_EQ(t->episodes(), 2);
  EXPECT_GE(checkpoints, 1);
}

TEST(Trainer, CreateRejectsBadConfig) {
  TrainConfig c = TinyTrainConfig(1);
  c.batch_size = 0;
  EXPECT_EQ(Trainer::Create(c).status().field(), "batch_size");
}

}  // namespace
}  // namespace engine
