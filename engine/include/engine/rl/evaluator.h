// Evaluator: a suite of agents x n_obs x episodes on identical seeded environments, the paper's
// Table II. Episode i at n_obs n of suite seed S uses the world DeriveSeed(S, n, i) for every
// agent, and the same pilot seed, so agents are compared on the same maps (paired). Episodes run
// on `threads` worker threads; the table does not depend on the thread count. Each worker's
// pilots decide on one thread (the workers are the parallelism).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "engine/env/env_config.h"
#include "engine/env/nav_env.h"
#include "engine/rl/model.h"
#include "engine/rl/pilot.h"

namespace engine {

enum class AgentKind {
  kDqn = 0,
  kIqnFixed = 1,
  kArt = 2,
  kOracle = 3,    // knows the map: shortest path, the ceiling (OracleAgent; no model)
  kReactive = 4,  // scripted wall follower on the observation, the floor (ReactiveAgent; no model)
};

struct AgentSpec {
  std::string name;  // "DQN", "IQN(0.1)", "ART-IQN", "Oracle", "Reactive"
  AgentKind kind = AgentKind::kIqnFixed;
  const Model* model = nullptr;  // not owned; must outlive the evaluation; null for the scripted
  PilotConfig pilot;             // alpha for kIqnFixed, ewaf for kArt
};

// The paper's Table II agents: DQN (when dqn is not null), IQN at 0.1/0.25/0.5/0.75/1.0, ART-IQN,
// then the two reference agents that do not learn, Oracle and Reactive.
std::vector<AgentSpec> Table2Agents(const Model* iqn, const Model* dqn, const PilotConfig& base);
// Their names in the same order (what rules and tables key on), without any model.
std::vector<std::string> Table2AgentNames(bool with_iqn, bool with_dqn);
bool IsScripted(AgentKind kind);  // Oracle and Reactive: no model, no risk

// Diagnostics of one episode's world and path (Table II's navigation columns).
// The straight corridor: from the start to where the line towards the goal enters the goal disc.
Segment StraightCorridor(const World& world, float goal_radius_m);
// True when the corridor of width 2 r_d along it touches an obstacle or a wall: a drone flying
// straight at the goal would collide.
bool StraightLineBlocked(const World& world, const EnvConfig& config);
// A success detoured when its path left the straight start-goal line by more than this.
inline constexpr float kDetourMin_m = 0.5f;

// The paper's Table II suite. Tuning and held-out checks must use other seeds.
inline constexpr uint64_t kTable2SuiteSeed = 2022;

struct EvalConfig {
  EnvConfig env;
  std::vector<int> n_obs = {2, 6, 12};
  int episodes = 100;
  uint64_t seed = kTable2SuiteSeed;
  int threads = 2;
  bool trace = false;  // keep per-step traces in the episode records
  // With trace: also the return distribution of every step (12 x rtv_levels/2 floats each), for
  // replays of a few episodes; far too large for a whole Table II.
  bool trace_quantiles = false;
  // When not empty, every episode flies this map (map JSON; engine/env/scenario.h) instead of
  // the random worlds: one row per agent, labelled with the map's obstacle count as its n_obs
  // (the n_obs list is not used). Episodes differ by their laser noise and the pilot's seed.
  std::string map_json;
};

struct TraceStep {
  int t = 0;  // step index
  float x = 0, y = 0;
  std::array<float, 4> lasers{};
  int action = 0;
  float alpha = 1.0f, rtv = 0.0f;
  std::vector<float> q, taus, quantiles;  // with trace_quantiles (Decision's layout)
};

struct EpisodeRecord {
  int agent = 0;  // index into the agent list
  int n_obs = 0;
  int episode = 0;
  float episode_return = 0.0f;
  Outcome outcome = Outcome::kRunning;
  int steps = 0;
  float nav_time_s = 0.0f;
  float mean_alpha = 1.0f;
  float mean_rtv = 0.0f;
  bool line_blocked = false;     // StraightLineBlocked of the episode's world
  float max_deviation_m = 0.0f;  // farthest the path got from the straight start-goal segment
  // A collision with something the laser along the move did not show: the last decision's ray
  // in its direction read more than the move plus r_d (a corner or edge beside the ray).
  bool unseen_collision = false;
  std::vector<TraceStep> trace;  // when EvalConfig::trace
  World world;                   // when EvalConfig::trace: the episode's world, for replays
};

struct Interval {
  double lo = 0.0, hi = 0.0;
};
// Wilson score interval at 95% for k successes in n trials.
Interval WilsonInterval(int k, int n);

struct EvalRow {
  std::string agent;
  int n_obs = 0;
  int episodes = 0;
  double return_mean = 0.0, return_sd = 0.0;
  double success_rate = 0.0, collision_rate = 0.0, timeout_rate = 0.0;
  Interval success_ci, collision_ci, timeout_ci;
  double nav_time_s = 0.0;   // mean over successful episodes; NaN when none succeeded
  double nav_time_sd = 0.0;  // their population sd; NaN when none succeeded
  // Navigation diagnostics: successes whose path left the straight line by > kDetourMin_m, and
  // the outcomes split by whether that straight line was blocked.
  int successes = 0;
  int detours = 0;
  int unseen_collisions = 0;  // collisions with what the ray along the move did not show
  double detour_share = 0.0;  // detours / successes; NaN when none succeeded
  struct Split {
    int episodes = 0, successes = 0, collisions = 0, timeouts = 0;
    double success_rate = 0.0, collision_rate = 0.0, timeout_rate = 0.0;  // NaN when empty
    Interval success_ci, collision_ci, timeout_ci;
  };
  Split line_blocked, line_free;
};

struct EvalResult {
  std::vector<EvalRow> rows;  // agent-major, then n_obs in the given order
  std::vector<EpisodeRecord> episodes;
};

// `on_episode` (optional) is called from the worker threads under a lock, in completion order.
StatusOr<EvalResult> RunEvaluation(
    const EvalConfig& config, const std::vector<AgentSpec>& agents,
    const std::function<void(const EpisodeRecord&)>& on_episode = {});

// One episode of one agent (the evaluator's unit of work; also used by replays and tests).
EpisodeRecord RunEpisode(const EnvConfig& env_config, const ScenarioSpec& scenario,
                         uint64_t world_seed, uint64_t pilot_seed, Pilot* pilot, bool trace,
                         bool trace_quantiles = false);
// The same for any agent of an evaluation, the scripted ones included.
EpisodeRecord RunAgentEpisode(const EnvConfig& env_config, const ScenarioSpec& scenario,
                              uint64_t world_seed, uint64_t pilot_seed, const AgentSpec& agent,
                              bool trace, bool trace_quantiles = false);

}  // namespace engine
