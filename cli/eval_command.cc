// artiqn eval: the paper's Table II (or any agents x n_obs x episodes suite) on identical seeded
// environments; JSON report on stdout with --json, a readable table otherwise.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "cli/commands.h"
#include "cli/list_args.h"
#include "cli/progress.h"
#include "cli/scenario_library.h"
#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "engine/rl/eval_spec.h"
#include "engine/rl/evaluator.h"
#include "engine/rl/model.h"
#include "lab/json/json_out.h"

namespace cli {
namespace {

// The flag a suite field comes from: "n_obs[1]" -> "--n-obs".
std::string FlagOf(const std::string& field) {
  std::string flag = "--" + field.substr(0, field.find('['));
  std::replace(flag.begin(), flag.end(), '_', '-');
  return flag;
}

struct EvalOptions {
  std::string iqn, dqn;
  std::string suite = "table2";
  std::string n_obs = "2,6,12";
  int episodes = 100;
  int64_t seed = 2022;
  std::string trace;
  std::string preset;  // empty: the environment the IQN model was trained in
  int threads = 2;
  double eta = -1.0;         // < 0: the model's default
  double b = -1.0;           // < 0: the model's default
  std::string ewaf_variant;  // empty: the model's default
  std::string agents;        // comma-separated agent names to keep; empty: all of Table II
  bool with_episodes = false;
  bool json = false;
  bool quiet = false;
  // A fixed world for every episode instead of the random suite: a scenario (built-in or saved
  // in the server's library) or a map file.
  std::string scenario, map_file;
  LibraryLocation library;
  bool n_obs_given = false;
};

// The flags held to the limits of the API's and run-job's eval configs (engine::EvalSpec).
engine::Status CheckSuite(const EvalOptions& o, const engine::EvalConfig& config) {
  if (o.seed < 0) return engine::Status::InvalidArgument("--seed", "must be >= 0");
  engine::EvalSpec spec;
  spec.n_obs = config.n_obs;
  spec.episodes = config.episodes;
  spec.seed = config.seed;
  spec.preset = o.preset;
  spec.eta = static_cast<float>(o.eta);
  spec.threads = config.threads;
  spec.trace = config.trace;
  spec.map_json = config.map_json;
  engine::Status s = spec.Validate();
  if (s.ok()) return s;
  return engine::Status::InvalidArgument(FlagOf(s.field()), s.message());
}

// The map JSON of --scenario or --map; "" when neither is given.
engine::StatusOr<std::string> FixedMap(const EvalOptions& o) {
  if (!o.scenario.empty()) {
    engine::StatusOr<std::string> map = EvalScenarioMap(o.library, o.scenario);
    if (!map.ok()) return engine::Status::InvalidArgument("--scenario", map.status().message());
    return map;
  }
  if (o.map_file.empty()) return std::string();
  std::ifstream in(o.map_file);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) return engine::Status::InvalidArgument("--map", "cannot read " + o.map_file);
  engine::StatusOr<engine::World> world = engine::ParseMapJson(text.str());
  if (!world.ok()) return engine::Status::InvalidArgument("--map", world.status().ToString());
  return text.str();
}

// The agents of `all` named in `names` (comma-separated), in Table II order.
engine::StatusOr<std::vector<engine::AgentSpec>> KeepAgents(
    const std::vector<engine::AgentSpec>& all, const std::string& names) {
  std::vector<std::string> wanted;
  std::stringstream ss(names);
  std::string item;
  while (std::getline(ss, item, ',')) wanted.push_back(item);
  std::vector<engine::AgentSpec> kept;
  for (const std::string& name : wanted) {
    bool known = false;
    for (const engine::AgentSpec& a : all) known = known || a.name == name;
    if (!known) {
      std::string choices;
      for (const engine::AgentSpec& a : all) choices += (choices.empty() ? "" : ", ") + a.name;
      return engine::Status::InvalidArgument("--agents", std::string("unknown agent \"")
                                                             .append(name)
                                                             .append("\" (with these models: ")
                                                             .append(choices)
                                                             .append(")"));
    }
  }
  for (const engine::AgentSpec& a : all) {
    for (const std::string& name : wanted) {
      if (a.name == name) {
        kept.push_back(a);
        break;
      }
    }
  }
  return kept;
}

void PrintTable(const std::vector<engine::EvalRow>& rows) {
  std::printf("%-10s %5s %16s %8s %8s %8s %8s\n", "agent", "n_obs", "return", "success", "collide",
              "timeout", "nav_s");
  for (const engine::EvalRow& r : rows) {
    std::printf("%-10s %5d %7.2f +- %5.2f %8.2f %8.2f %8.2f %8.2f\n", r.agent.c_str(), r.n_obs,
                r.return_mean, r.return_sd, r.success_rate, r.collision_rate, r.timeout_rate,
                r.nav_time_s);
  }
}

// Per-episode outcomes, for paired comparisons across agents on the same environments:
// agent -> n_obs -> arrays indexed by episode.
// Per agent and n_obs, one array per key, indexed by environment.
constexpr const char* kEpisodeKeys[] = {"outcome",      "return",          "nav_time_s",
                                        "line_blocked", "max_deviation_m", "unseen_collision"};

nlohmann::json EpisodesJson(const std::vector<engine::EpisodeRecord>& episodes,
                            const std::vector<engine::AgentSpec>& agents) {
  nlohmann::json out = nlohmann::json::object();
  for (const engine::EpisodeRecord& e : episodes) {
    nlohmann::json& cell = out[agents[e.agent].name][std::to_string(e.n_obs)];
    if (cell.is_null()) {
      cell = nlohmann::json::object();
      for (const char* key : kEpisodeKeys) cell[key] = nlohmann::json::array();
    }
    const auto at = static_cast<size_t>(e.episode);
    for (const char* key : kEpisodeKeys) {
      while (cell[key].size() <= at) cell[key].push_back(nullptr);
    }
    cell["outcome"][at] = engine::OutcomeName(e.outcome);
    cell["return"][at] = json_out::Num(static_cast<double>(e.episode_return));
    cell["nav_time_s"][at] = json_out::Num(static_cast<double>(e.nav_time_s));
    cell["line_blocked"][at] = e.line_blocked;
    cell["max_deviation_m"][at] = json_out::Num(static_cast<double>(e.max_deviation_m));
    cell["unseen_collision"][at] = e.unseen_collision;
  }
  return out;
}

// The steps of RunEval. Each one that can refuse prints why ("artiqn eval: ...") and returns
// nothing; RunEval then exits with kExitBadInput.
std::nullopt_t Refuse(const std::string& why) {
  std::cerr << "artiqn eval: " << why << "\n";
  return std::nullopt;
}

struct EvalModels {
  std::unique_ptr<engine::Model> iqn, dqn;
  // The model whose training world and pilot defaults the suite takes (IQN first).
  const engine::Model* reference() const { return iqn ? iqn.get() : dqn.get(); }
};

std::optional<EvalModels> LoadModels(const EvalOptions& o) {
  EvalModels models;
  for (auto [path, slot, flag, want] :
       {std::tuple{&o.iqn, &models.iqn, "--iqn", engine::Algo::kIqn},
        std::tuple{&o.dqn, &models.dqn, "--dqn", engine::Algo::kDqn}}) {
    if (path->empty()) continue;
    engine::StatusOr<engine::Model> m = engine::LoadModel(*path);
    if (!m.ok()) return Refuse(std::string(flag) + ": " + m.status().message());
    if (m->info.algo != want) {
      return Refuse(std::string(flag) + ": " + *path + " is a " + engine::AlgoName(m->info.algo) +
                    " model");
    }
    *slot = std::make_unique<engine::Model>(std::move(m.value()));
  }
  // Without a model only the scripted agents (Oracle, Reactive) fly, in the preset's world.
  if (!models.iqn && !models.dqn && o.preset.empty()) {
    return Refuse("give --iqn and/or --dqn (or --preset for Oracle and Reactive alone)");
  }
  return models;
}

// The suite: its world (the preset's, or the reference model's training world), obstacle
// counts or fixed map, episodes and seed, held to EvalSpec's limits.
std::optional<engine::EvalConfig> SuiteConfig(const EvalOptions& o, const std::vector<int>& n_obs,
                                              const engine::Model* reference) {
  engine::EvalConfig config;
  if (o.preset.empty()) {
    config.env = engine::TrainingEnvConfig(reference->info);
  } else {
    engine::StatusOr<engine::EnvConfig> env = engine::EnvPreset(o.preset);
    if (!env.ok()) return Refuse("--preset: " + env.status().message());
    config.env = *env;
  }
  config.n_obs = n_obs;
  engine::StatusOr<std::string> map = FixedMap(o);
  if (!map.ok()) return Refuse(map.status().ToString());
  if (!map->empty()) {
    if (o.n_obs_given) {
      return Refuse("--n-obs: not used with a fixed map (its rows carry the map's obstacle count)");
    }
    config.map_json = *map;
    config.n_obs = {static_cast<int>(engine::ParseMapJson(*map)->obstacles.size())};
  }
  config.episodes = o.episodes;
  config.seed = static_cast<uint64_t>(o.seed);
  config.threads = o.threads;
  config.trace = !o.trace.empty();
  if (engine::Status s = CheckSuite(o, config); !s.ok()) return Refuse(s.ToString());
  return config;
}

// The pilot every learned agent starts from: the reference model's defaults, with the EWAF
// flags applied.
std::optional<engine::PilotConfig> PilotBase(const EvalOptions& o, const engine::Model* reference,
                                             const engine::EvalConfig& config) {
  engine::PilotConfig base =
      reference != nullptr ? engine::DefaultPilotConfig(reference->info) : engine::PilotConfig{};
  base.v_max_mps = config.env.v_max_mps;
  if (!o.ewaf_variant.empty()) {
    engine::SelectEwafVariant(&base.ewaf, o.ewaf_variant == "paper"
                                              ? engine::EwafVariant::kPaper
                                              : engine::EwafVariant::kReference);
  }
  if (o.eta >= 0) base.ewaf.eta = static_cast<float>(o.eta);
  if (o.b >= 0) base.ewaf.b = static_cast<float>(o.b);
  if (engine::Status s = base.ewaf.Validate(); !s.ok()) {
    return Refuse("--" + s.field() + ": " + s.message());
  }
  return base;
}

// Table II's agents for these models, or the ones --agents names.
std::optional<std::vector<engine::AgentSpec>> ChooseAgents(const EvalOptions& o,
                                                           const EvalModels& models,
                                                           const engine::PilotConfig& base) {
  std::vector<engine::AgentSpec> agents =
      engine::Table2Agents(models.iqn.get(), models.dqn.get(), base);
  if (o.agents.empty()) return agents;
  engine::StatusOr<std::vector<engine::AgentSpec>> kept = KeepAgents(agents, o.agents);
  if (!kept.ok()) return Refuse(kept.status().ToString());
  return std::move(kept.value());
}

// One JSON line per step of every traced episode.
void WriteTrace(const engine::EvalResult& result, const std::vector<engine::AgentSpec>& agents,
                std::ostream* out) {
  for (const engine::EpisodeRecord& e : result.episodes) {
    for (const engine::TraceStep& s : e.trace) {
      nlohmann::json lasers = nlohmann::json::array();
      for (float r : s.lasers) lasers.push_back(json_out::Num(static_cast<double>(r)));
      *out << nlohmann::json{{"agent", agents[e.agent].name},
                             {"n_obs", e.n_obs},
                             {"episode", e.episode},
                             {"t", s.t},
                             {"x", json_out::Num(static_cast<double>(s.x))},
                             {"y", json_out::Num(static_cast<double>(s.y))},
                             {"lasers", lasers},
                             {"action", s.action},
                             {"alpha", json_out::Num(static_cast<double>(s.alpha))},
                             {"rtv", json_out::Num(static_cast<double>(s.rtv))}}
                  .dump()
           << "\n";
    }
  }
}

nlohmann::json ReportJson(const EvalOptions& o, const engine::EvalConfig& config,
                          const engine::PilotConfig& base, const engine::EvalResult& result,
                          const std::vector<engine::AgentSpec>& agents) {
  nlohmann::json rows = nlohmann::json::array();
  for (const engine::EvalRow& r : result.rows) rows.push_back(json_out::EvalRowJson(r));
  nlohmann::json report = {{"suite", o.suite},
                           {"seed", config.seed},
                           {"episodes", config.episodes},
                           {"n_obs", config.n_obs},
                           {"preset", config.env.preset},
                           {"iqn", o.iqn},
                           {"dqn", o.dqn},
                           {"rows", rows}};
  if (!config.map_json.empty()) {
    report["scenario"] = o.scenario.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.scenario);
    report["map"] = nlohmann::json::parse(config.map_json);
  }
  report["ewaf"] = {{"eta", base.ewaf.eta},
                    {"b", base.ewaf.b},
                    {"variant", engine::EwafVariantName(base.ewaf.variant)}};
  if (o.with_episodes) report["per_episode"] = EpisodesJson(result.episodes, agents);
  return report;
}

int RunEval(const EvalOptions& o) {
  if (o.suite != "table2") {
    Refuse("--suite: only \"table2\" is defined");
    return kExitBadInput;
  }
  engine::StatusOr<std::vector<int>> n_obs = ParseIntList(o.n_obs, "--n-obs");
  if (!n_obs.ok()) {
    Refuse(n_obs.status().ToString());
    return kExitBadInput;
  }
  const std::optional<EvalModels> models = LoadModels(o);
  if (!models) return kExitBadInput;
  const std::optional<engine::EvalConfig> config = SuiteConfig(o, *n_obs, models->reference());
  if (!config) return kExitBadInput;
  const std::optional<engine::PilotConfig> base = PilotBase(o, models->reference(), *config);
  if (!base) return kExitBadInput;
  const std::optional<std::vector<engine::AgentSpec>> agents = ChooseAgents(o, *models, *base);
  if (!agents) return kExitBadInput;
  std::ofstream trace_file;
  if (config->trace) {
    trace_file.open(o.trace, std::ios::trunc);
    if (!trace_file) {
      Refuse("--trace: cannot open " + o.trace);
      return kExitBadInput;
    }
  }

  const int64_t total = static_cast<int64_t>(agents->size()) *
                        static_cast<int64_t>(config->n_obs.size()) * config->episodes;
  int64_t done = 0;
  ProgressLine progress(!o.quiet && StderrIsTerminal());
  engine::StatusOr<engine::EvalResult> result =
      engine::RunEvaluation(*config, *agents, [&](const engine::EpisodeRecord& /*episode*/) {
        ++done;
        progress.Show("eval " + std::to_string(done) + "/" + std::to_string(total) + " episodes");
      });
  progress.Finish();
  if (!result.ok()) {
    Refuse(result.status().ToString());
    return kExitBadInput;
  }
  if (config->trace) WriteTrace(*result, *agents, &trace_file);
  if (o.json) {
    std::cout << ReportJson(o, *config, *base, *result, *agents).dump(2) << "\n";
  } else {
    PrintTable(result->rows);
  }
  return kExitOk;
}

}  // namespace

void AddEvalCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app->add_subcommand("eval", "Evaluate models on the paper's Table II suite");
  cmd->add_option("--iqn", o->iqn, "IQN model (gives IQN(alpha) rows and ART-IQN)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--dqn", o->dqn, "DQN model")->check(CLI::ExistingFile);
  cmd->add_option("--suite", o->suite, "table2");
  CLI::Option* n_obs = cmd->add_option("--n-obs", o->n_obs, "obstacle counts, e.g. 2,6,12");
  CLI::Option* scenario = cmd->add_option(
      "--scenario", o->scenario,
      "fly one fixed world in every episode: representative, ushape, room1..3 or a saved scenario");
  cmd->add_option("--map", o->map_file, "fly this map JSON file in every episode")
      ->check(CLI::ExistingFile)
      ->excludes(scenario);
  AddLibraryOptions(cmd, &o->library);
  // Ranges are checked with the API's own limits (CheckSuite, EwafConfig::Validate).
  cmd->add_option("--episodes", o->episodes, "environments per n_obs");
  cmd->add_option("--seed", o->seed, "suite seed");
  cmd->add_option("--trace", o->trace, "write per-step JSON lines to FILE");
  cmd->add_option("--preset", o->preset, "environment preset (default: the model's)")
      ->check(CLI::IsMember({"paper", "reference"}));
  cmd->add_option("--threads", o->threads, "worker threads");
  cmd->add_option("--eta", o->eta, "EWAF step size for ART-IQN, in (0, 100]");
  cmd->add_option("--b", o->b, "EWAF b for ART-IQN (alpha in (1/(b+1), 1)), in (0, 1000]");
  cmd->add_option("--ewaf-variant", o->ewaf_variant,
                  "EWAF for ART-IQN: paper (Algorithm 1) or reference (windowed)")
      ->check(CLI::IsMember({"paper", "reference"}));
  cmd->add_option("--agents", o->agents, "keep only these agents, e.g. \"ART-IQN,IQN(1.0)\"");
  cmd->add_flag(
      "--with-episodes", o->with_episodes,
      "put every episode's outcome, return, time and navigation diagnostics in the JSON report");
  cmd->add_flag("--json", o->json, "print the JSON report");
  cmd->add_flag("--quiet", o->quiet, "no progress line");
  cmd->callback([o, n_obs, exit_code] {
    o->n_obs_given = n_obs->count() > 0;
    *exit_code = RunEval(*o);
  });
}

}  // namespace cli
