// The policies shipped in models/ (scripts/reproduce-table2 train): each loads, its header says
// what it is, and on 20 evaluation environments at n_obs 6 it reaches the goal far more often
// than a uniformly random policy does on the same environments.
#include <algorithm>
#include <fstream>
#include <ostream>
#include <string>

#include <gtest/gtest.h>

#include "engine/env/nav_env.h"
#include "engine/rl/evaluator.h"
#include "engine/rl/model.h"
#include "engine/rng.h"

namespace engine {
namespace {

constexpr uint64_t kSuiteSeed = 99;  // not Table II's 2022: this is a check, not the result
constexpr int kEnvs = 20;
constexpr int kNObs = 6;

struct Shipped {
  const char* file;
  Algo algo;
  uint64_t seed;
  const char* preset;
};
constexpr Shipped kShipped[] = {
    {"iqn-s1.model", Algo::kIqn, 1, "reference"}, {"iqn-s2.model", Algo::kIqn, 2, "reference"},
    {"iqn-s3.model", Algo::kIqn, 3, "reference"}, {"dqn-s1.model", Algo::kDqn, 1, "reference"},
    {"dqn-s2.model", Algo::kDqn, 2, "reference"}, {"dqn-s3.model", Algo::kDqn, 3, "reference"},
    {"lab-iqn-s1.model", Algo::kIqn, 1, "lab"},   {"lab-iqn-s2.model", Algo::kIqn, 2, "lab"},
    {"lab-iqn-s3.model", Algo::kIqn, 3, "lab"},   {"lab-dqn-s1.model", Algo::kDqn, 1, "lab"},
    {"lab-dqn-s2.model", Algo::kDqn, 2, "lab"},   {"lab-dqn-s3.model", Algo::kDqn, 3, "lab"},
};

void PrintTo(const Shipped& s, std::ostream* os) { *os << s.file; }

// Success rate of uniformly random actions on the evaluator's environments of the suite.
double RandomPolicySuccess(const EnvConfig& env_config) {
  int goals = 0;
  for (int i = 0; i < kEnvs; ++i) {
    const uint64_t world_seed = DeriveSeed(kSuiteSeed, kNObs, static_cast<uint64_t>(i));
    NavEnv env(env_config, world_seed);
    ScenarioSpec spec;
    spec.kind = ScenarioKind::kEval;
    spec.n_obs = kNObs;
    EXPECT_TRUE(env.Reset(spec).ok());
    Rng rng(DeriveSeed(world_seed, 0x9117));
    StepResult step;
    do {
      step = env.Step(static_cast<int>(rng.UniformInt(0, kNumActions - 1)));
    } while (!step.done());
    goals += step.outcome == Outcome::kGoal ? 1 : 0;
  }
  return static_cast<double>(goals) / kEnvs;
}

class ShippedModel : public ::testing::TestWithParam<Shipped> {};

TEST_P(ShippedModel, LoadsAndBeatsARandomPolicy) {
  const Shipped& s = GetParam();
  const std::string path = std::string(ARTIQN_SOURCE_DIR) + "/models/" + s.file;
  if (!std::ifstream(path).good()) {
    // Trainings take 10-35 min each on 2 cores, so they land one by one; a missing model is
    // reported, never passed.
    GTEST_SKIP() << path << " is not trained yet: scripts/reproduce-table2 train "
                 << std::string(s.file).substr(0, std::string(s.file).size() - 6);
  }
  StatusOr<Model> model = LoadModel(path);
  ASSERT_TRUE(model.ok()) << path << ": " << model.status().ToString();
  EXPECT_EQ(model->info.algo, s.algo);
  EXPECT_EQ(model->info.seed, s.seed);
  EXPECT_EQ(model->info.preset, s.preset);
  if (model->info.preset == "lab") {
    // The network of the best held-out check of a run that spent its 200k frames.
    ASSERT_TRUE(model->info.selection.has_value());
    EXPECT_EQ(model->info.selection->final_frames, 200000);
    EXPECT_LE(model->info.frames, 200000);
    EXPECT_EQ(model->info.net.obs_dim, 2 * kObsDim);  // two observations of memory
  } else {
    // The training ran to its budget: 100k frames, or the reference's cap of 2,000 episodes.
    EXPECT_TRUE(model->info.frames == 100000 || model->info.episodes == 2000)
        << model->info.frames << " frames, " << model->info.episodes << " episodes";
  }
  EXPECT_EQ(model->info.net.hidden, 512);
  EXPECT_GT(model->info.wall_time_s, 0.0);
  EXPECT_FALSE(model->info.train_config_json.empty());

  EvalConfig config;
  config.env = TrainingEnvConfig(model->info);
  config.n_obs = {kNObs};
  config.episodes = kEnvs;
  config.seed = kSuiteSeed;
  PilotConfig base = DefaultPilotConfig(model->info);
  base.v_max_mps = config.env.v_max_mps;
  std::vector<AgentSpec> agents = Table2Agents(s.algo == Algo::kIqn ? &*model : nullptr,
                                               s.algo == Algo::kDqn ? &*model : nullptr, base);
  // ART-IQN for an IQN model, DQN for a DQN model (not the list's last: the scripted agents are).
  const std::string name = s.algo == Algo::kIqn ? "ART-IQN" : "DQN";
  const auto it = std::find_if(agents.begin(), agents.end(),
                               [&](const AgentSpec& a) { return a.name == name; });
  ASSERT_NE(it, agents.end()) << name;
  const AgentSpec agent = *it;
  StatusOr<EvalResult> result = RunEvaluation(config, {agent});
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  const double success = result->rows.at(0).success_rate;
  const double random = RandomPolicySuccess(config.env);
  RecordProperty("success", std::to_string(success));
  RecordProperty("random_success", std::to_string(random));
  // Random actions almost never reach the goal 5 m away through 6 obstacles; a trained policy
  // does in most environments. 0.4 above random is "well above" with room for seed variance.
  EXPECT_GE(success, random + 0.4) << agent.name << " success " << success << ", random " << random;
}

INSTANTIATE_TEST_SUITE_P(Models, ShippedModel, ::testing::ValuesIn(kShipped),
                         [](const ::testing::TestParamInfo<Shipped>& param) {
                           std::string name = param.param.file;
                           name = name.substr(0, name.find('.'));
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

}  // namespace
}  // namespace engine
