#include "engine/rl/evaluator.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>

#include "engine/rl/oracle_agent.h"
#include "engine/rl/reactive_agent.h"

namespace engine {
namespace {

std::string AlphaLabel(float alpha) {
  char buf[16];
  const float tenths = alpha * 10.0f;
  std::snprintf(buf, sizeof(buf), std::fabs(tenths - std::round(tenths)) < 1e-4f ? "%.1f" : "%.2f",
                static_cast<double>(alpha));
  return buf;
}

Pilot MakeAgentPilot(const AgentSpec& agent) {
  PilotConfig pc = agent.pilot;
  pc.adaptive = agent.kind == AgentKind::kArt;
  pc.threads = 1;  // the workers are the parallelism
  if (agent.model->info.algo == Algo::kDqn) return Pilot(&agent.model->dqn, pc);
  return Pilot(&agent.model->iqn, pc);
}

// One agent of an evaluation, whatever drives it: a Pilot (owned or borrowed) or a scripted
// agent. Begin() starts an episode in its world; Decide() fills a Decision as a Pilot does (the
// scripted agents have alpha 1 and no RTV).
class AgentRunner {
 public:
  AgentRunner(const AgentSpec& spec, const EnvConfig& env) : v_max_mps_(env.v_max_mps) {
    if (spec.kind == AgentKind::kOracle) {
      oracle_.emplace(env);
    } else if (spec.kind == AgentKind::kReactive) {
      reactive_.emplace(env);
    } else {
      owned_.emplace(MakeAgentPilot(spec));
      pilot_ = &*owned_;
    }
  }
  AgentRunner(Pilot* pilot, const EnvConfig& env) : pilot_(pilot), v_max_mps_(env.v_max_mps) {}
  // pilot_ may point into owned_: never copied or moved (built in place where it is kept).
  AgentRunner(const AgentRunner&) = delete;
  AgentRunner& operator=(const AgentRunner&) = delete;

  void Begin(const World& world) {
    if (oracle_) oracle_->Plan(world);
    if (reactive_) reactive_->Reset();
    if (pilot_ != nullptr) pilot_->ResetEpisode();
  }
  const Decision& Decide(const Observation& obs, Vec2 position, Rng* rng) {
    if (pilot_ != nullptr) return pilot_->Decide(obs, rng);
    scripted_.action = oracle_ ? oracle_->Decide(position) : reactive_->Decide(obs);
    scripted_.velocity_mps = ActionVelocity(scripted_.action, v_max_mps_);
    return scripted_;
  }
  float alpha() const { return pilot_ != nullptr ? pilot_->alpha() : 1.0f; }

 private:
  Pilot* pilot_ = nullptr;
  std::optional<Pilot> owned_;
  std::optional<OracleAgent> oracle_;
  std::optional<ReactiveAgent> reactive_;
  Decision scripted_;
  float v_max_mps_;
};

void Count(const EpisodeRecord& e, EvalRow::Split* split) {
  ++split->episodes;
  split->successes += e.outcome == Outcome::kGoal ? 1 : 0;
  split->collisions += e.outcome == Outcome::kCollision ? 1 : 0;
  split->timeouts += e.outcome == Outcome::kTimeout ? 1 : 0;
}

void Rates(EvalRow::Split* s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double n = s->episodes;
  s->success_rate = s->episodes > 0 ? s->successes / n : nan;
  s->collision_rate = s->episodes > 0 ? s->collisions / n : nan;
  s->timeout_rate = s->episodes > 0 ? s->timeouts / n : nan;
  s->success_ci = WilsonInterval(s->successes, s->episodes);
  s->collision_ci = WilsonInterval(s->collisions, s->episodes);
  s->timeout_ci = WilsonInterval(s->timeouts, s->episodes);
}

EvalRow Summarise(const std::string& agent, int n_obs,
                  const std::vector<const EpisodeRecord*>& eps) {
  EvalRow row;
  row.agent = agent;
  row.n_obs = n_obs;
  row.episodes = static_cast<int>(eps.size());
  int successes = 0, collisions = 0, timeouts = 0;
  double sum = 0, sum_sq = 0, nav_sum = 0, nav_sum_sq = 0;
  for (const EpisodeRecord* e : eps) {
    Count(*e, e->line_blocked ? &row.line_blocked : &row.line_free);
    if (e->outcome == Outcome::kGoal && e->max_deviation_m > kDetourMin_m) ++row.detours;
    if (e->unseen_collision) ++row.unseen_collisions;
    sum += static_cast<double>(e->episode_return);
    sum_sq += static_cast<double>(e->episode_return) * static_cast<double>(e->episode_return);
    if (e->outcome == Outcome::kGoal) {
      ++successes;
      nav_sum += static_cast<double>(e->nav_time_s);
      nav_sum_sq += static_cast<double>(e->nav_time_s) * static_cast<double>(e->nav_time_s);
    } else if (e->outcome == Outcome::kCollision) {
      ++collisions;
    } else {
      ++timeouts;
    }
  }
  const double n = std::max(1, row.episodes);
  row.return_mean = sum / n;
  // Population sd, as numpy's default std (the paper's "mean +- std").
  row.return_sd = std::sqrt(std::max(0.0, sum_sq / n - row.return_mean * row.return_mean));
  row.success_rate = successes / n;
  row.collision_rate = collisions / n;
  row.timeout_rate = timeouts / n;
  row.success_ci = WilsonInterval(successes, row.episodes);
  row.collision_ci = WilsonInterval(collisions, row.episodes);
  row.timeout_ci = WilsonInterval(timeouts, row.episodes);
  row.nav_time_s = successes > 0 ? nav_sum / successes : std::numeric_limits<double>::quiet_NaN();
  row.nav_time_sd =
      successes > 0
          ? std::sqrt(std::max(0.0, nav_sum_sq / successes - row.nav_time_s * row.nav_time_s))
          : std::numeric_limits<double>::quiet_NaN();
  row.successes = successes;
  row.detour_share = successes > 0 ? static_cast<double>(row.detours) / successes
                                   : std::numeric_limits<double>::quiet_NaN();
  Rates(&row.line_blocked);
  Rates(&row.line_free);
  return row;
}

}  // namespace

Interval WilsonInterval(int k, int n) {
  if (n <= 0) return {0.0, 1.0};
  const double z = 1.959963984540054;
  const double p = static_cast<double>(k) / n;
  const double z2n = z * z / n;
  const double centre = (p + z2n / 2.0) / (1.0 + z2n);
  const double half = z * std::sqrt(p * (1.0 - p) / n + z2n / (4.0 * n)) / (1.0 + z2n);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

namespace {
// The agents in Table II's order; their models are left null for the caller to fill.
std::vector<AgentSpec> Table2Specs(bool with_iqn, bool with_dqn, const PilotConfig& base) {
  std::vector<AgentSpec> agents;
  if (with_dqn) agents.push_back({"DQN", AgentKind::kDqn, nullptr, base});
  if (with_iqn) {
    for (float alpha : {0.1f, 0.25f, 0.5f, 0.75f, 1.0f}) {
      AgentSpec a{"IQN(" + AlphaLabel(alpha) + ")", AgentKind::kIqnFixed, nullptr, base};
      a.pilot.alpha = alpha;
      agents.push_back(a);
    }
    agents.push_back({"ART-IQN", AgentKind::kArt, nullptr, base});
  }
  agents.push_back({"Oracle", AgentKind::kOracle, nullptr, base});
  agents.push_back({"Reactive", AgentKind::kReactive, nullptr, base});
  return agents;
}
}  // namespace

std::vector<AgentSpec> Table2Agents(const Model* iqn, const Model* dqn, const PilotConfig& base) {
  std::vector<AgentSpec> agents = Table2Specs(iqn != nullptr, dqn != nullptr, base);
  for (AgentSpec& a : agents)
    if (!IsScripted(a.kind)) a.model = a.kind == AgentKind::kDqn ? dqn : iqn;
  return agents;
}

std::vector<std::string> Table2AgentNames(bool with_iqn, bool with_dqn) {
  std::vector<std::string> names;
  for (const AgentSpec& a : Table2Specs(with_iqn, with_dqn, PilotConfig{})) names.push_back(a.name);
  return names;
}

bool IsScripted(AgentKind kind) {
  return kind == AgentKind::kOracle || kind == AgentKind::kReactive;
}

Segment StraightCorridor(const World& world, float goal_radius_m) {
  const float dx = world.goal.x - world.start.x, dy = world.goal.y - world.start.y;
  const float d = std::hypot(dx, dy);
  if (d <= goal_radius_m) return {world.start, world.start};
  const float keep = (d - goal_radius_m) / d;
  return {world.start, {world.start.x + keep * dx, world.start.y + keep * dy}};
}

bool StraightLineBlocked(const World& world, const EnvConfig& config) {
  const Segment corridor = StraightCorridor(world, config.goal_radius_m);
  return SweptClearance(world, corridor.a, corridor.b) <= config.drone_radius_m;
}

namespace {

EpisodeRecord RunEpisodeWith(const EnvConfig& env_config, const ScenarioSpec& scenario,
                             uint64_t world_seed, uint64_t pilot_seed, AgentRunner* agent,
                             bool trace, bool trace_quantiles) {
  EpisodeRecord rec;
  NavEnv env(env_config, world_seed);
  StatusOr<Observation> first = env.Reset(scenario);
  if (!first.ok()) return rec;
  Observation obs = *first;
  Rng rng(pilot_seed);
  agent->Begin(env.world());
  rec.line_blocked = StraightLineBlocked(env.world(), env_config);
  const Segment line{env.world().start, env.world().goal};
  double alpha_sum = 0, rtv_sum = 0;
  StepResult step;
  do {
    const Decision& d = agent->Decide(obs, env.position(), &rng);
    if (trace) {
      TraceStep ts;
      ts.t = env.steps();
      ts.x = env.position().x;
      ts.y = env.position().y;
      for (int i = 0; i < 4; ++i) ts.lasers[i] = obs[3 + i];
      ts.action = d.action;
      ts.alpha = d.alpha;
      ts.rtv = d.rtv;
      if (trace_quantiles) {
        ts.q.assign(d.q.begin(), d.q.end());
        ts.taus = d.taus;
        ts.quantiles = d.quantiles;
      }
      rec.trace.push_back(std::move(ts));
    }
    alpha_sum += static_cast<double>(d.alpha);
    rtv_sum += static_cast<double>(d.rtv);
    step = env.Step(d.action);
    if (step.outcome == Outcome::kCollision) {
      const float move_m =
          ActionSpeed(d.action % kNumSpeeds, env_config.v_max_mps) * env_config.dt_s;
      rec.unseen_collision = obs[3 + d.action / kNumSpeeds] > move_m + env_config.drone_radius_m;
    }
    rec.max_deviation_m =
        std::fmax(rec.max_deviation_m, PointSegmentDistance(env.position(), line));
    rec.episode_return += step.reward;
    obs = step.obs;
  } while (!step.done());
  if (trace) {  // the final position closes the trajectory (action -1: no decision taken there)
    TraceStep last;
    last.t = env.steps();
    last.x = env.position().x;
    last.y = env.position().y;
    for (int i = 0; i < 4; ++i) last.lasers[i] = obs[3 + i];
    last.action = -1;
    last.alpha = agent->alpha();
    last.rtv = rec.trace.empty() ? 0.0f : rec.trace.back().rtv;
    rec.trace.push_back(last);
    rec.world = env.world();
  }
  rec.outcome = step.outcome;
  rec.steps = env.steps();
  rec.nav_time_s = env.elapsed_s();
  rec.mean_alpha = static_cast<float>(alpha_sum / std::max(1, rec.steps));
  rec.mean_rtv = static_cast<float>(rtv_sum / std::max(1, rec.steps));
  return rec;
}

}  // namespace

EpisodeRecord RunEpisode(const EnvConfig& env_config, const ScenarioSpec& scenario,
                         uint64_t world_seed, uint64_t pilot_seed, Pilot* pilot, bool trace,
                         bool trace_quantiles) {
  AgentRunner runner(pilot, env_config);
  return RunEpisodeWith(env_config, scenario, world_seed, pilot_seed, &runner, trace,
                        trace_quantiles);
}

EpisodeRecord RunAgentEpisode(const EnvConfig& env_config, const ScenarioSpec& scenario,
                              uint64_t world_seed, uint64_t pilot_seed, const AgentSpec& agent,
                              bool trace, bool trace_quantiles) {
  AgentRunner runner(agent, env_config);
  return RunEpisodeWith(env_config, scenario, world_seed, pilot_seed, &runner, trace,
                        trace_quantiles);
}

StatusOr<EvalResult> RunEvaluation(const EvalConfig& config, const std::vector<AgentSpec>& agents,
                                   const std::function<void(const EpisodeRecord&)>& on_episode) {
  ENGINE_RETURN_IF_ERROR(config.env.Validate());
  if (agents.empty()) return Status::InvalidArgument("agents", "at least one agent is needed");
  if (config.episodes < 1) return Status::InvalidArgument("episodes", "must be >= 1");
  // A fixed map is one set, labelled with its obstacle count.
  std::vector<int> n_obs_sets = config.n_obs;
  if (!config.map_json.empty()) {
    StatusOr<World> map = ParseMapJson(config.map_json);
    if (!map.ok())
      return Status::InvalidArgument(
          "map" + (map.status().field() == "map_json" ? std::string() : "." + map.status().field()),
          map.status().message());
    n_obs_sets = {static_cast<int>(map->obstacles.size())};
  }
  if (n_obs_sets.empty()) return Status::InvalidArgument("n_obs", "at least one value is needed");
  for (int n : n_obs_sets)
    if (n < 0 || (config.map_json.empty() && n > 64))
      return Status::InvalidArgument("n_obs", "values must be in [0, 64]");
  for (const AgentSpec& a : agents)
    if (a.model == nullptr && !IsScripted(a.kind))
      return Status::InvalidArgument("agents", a.name + " has no model");
  if (config.threads < 1 || config.threads > 64)
    return Status::InvalidArgument("threads", "must be in [1, 64]");

  const int n_agents = static_cast<int>(agents.size());
  const int n_sets = static_cast<int>(n_obs_sets.size());
  const int64_t n_tasks = static_cast<int64_t>(n_agents) * n_sets * config.episodes;
  EvalResult result;
  result.episodes.resize(static_cast<size_t>(n_tasks));
  std::atomic<int64_t> next{0};
  std::mutex callback_mutex;

  auto worker = [&]() {
    std::vector<std::optional<AgentRunner>> runners(n_agents);
    for (;;) {
      const int64_t task = next.fetch_add(1);
      if (task >= n_tasks) return;
      // Agent-minor order: the agents of one environment run back to back.
      const int agent = static_cast<int>(task % n_agents);
      const int episode = static_cast<int>((task / n_agents) % config.episodes);
      const int set = static_cast<int>(task / (static_cast<int64_t>(n_agents) * config.episodes));
      const int n_obs = n_obs_sets[set];
      if (!runners[agent]) runners[agent].emplace(agents[agent], config.env);
      ScenarioSpec spec;
      spec.kind = config.map_json.empty() ? ScenarioKind::kEval : ScenarioKind::kMap;
      spec.n_obs = n_obs;
      spec.map_json = config.map_json;
      const uint64_t world_seed =
          DeriveSeed(config.seed, static_cast<uint64_t>(n_obs), static_cast<uint64_t>(episode));
      const uint64_t pilot_seed = DeriveSeed(world_seed, 0x9117);
      EpisodeRecord rec = RunEpisodeWith(config.env, spec, world_seed, pilot_seed, &*runners[agent],
                                         config.trace, config.trace && config.trace_quantiles);
      rec.agent = agent;
      rec.n_obs = n_obs;
      rec.episode = episode;
      const size_t slot = (static_cast<size_t>(agent) * n_sets + set) * config.episodes + episode;
      result.episodes[slot] = std::move(rec);
      if (on_episode) {
        std::lock_guard<std::mutex> lock(callback_mutex);
        on_episode(result.episodes[slot]);
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < config.threads; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();

  for (int a = 0; a < n_agents; ++a) {
    for (int s = 0; s < n_sets; ++s) {
      std::vector<const EpisodeRecord*> eps;
      for (int e = 0; e < config.episodes; ++e)
        eps.push_back(
            &result.episodes[(static_cast<size_t>(a) * n_sets + s) * config.episodes + e]);
      result.rows.push_back(Summarise(agents[a].name, n_obs_sets[s], eps));
    }
  }
  return result;
}

}  // namespace engine
