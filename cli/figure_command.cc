// artiqn figure: the paper's behaviour figures for one evaluation environment. It runs the
// chosen Table II agents on environment I of suite seed S at n_obs N through the evaluator
// itself, so the figure shows exactly the episode the Table II report counted, then renders the
// trajectories over the arena (coloured by RTV) and RTV/alpha over time as SVG files.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "engine/env/env_config.h"
#include "engine/rl/evaluator.h"
#include "engine/rl/model.h"
#include "lab/figures/risk_figure.h"
#include "lab/figures/trajectory_figure.h"
#include "lab/json/json_out.h"

namespace cli {
namespace {

struct FigureOptions {
  std::string iqn, dqn;
  int n_obs = 6;
  int episode = 0;
  int64_t seed = 2022;
  std::string preset;  // empty: the environment the IQN model was trained in
  std::string agents = "IQN(1.0),IQN(0.1),ART-IQN";
  double eta = -1.0;  // < 0: the model's default
  std::string out_trajectories, out_risk;
  bool json = false;
};

const char* OutcomeLabel(engine::Outcome outcome) {
  switch (outcome) {
    case engine::Outcome::kGoal:
      return "reached";
    case engine::Outcome::kCollision:
      return "collision";
    case engine::Outcome::kTimeout:
      return "timeout";
    case engine::Outcome::kRunning:
      break;
  }
  return "running";
}

engine::StatusOr<std::unique_ptr<engine::Model>> LoadTyped(const std::string& path,
                                                           const std::string& flag,
                                                           engine::Algo want) {
  engine::StatusOr<engine::Model> m = engine::LoadModel(path);
  if (!m.ok()) return engine::Status::InvalidArgument(flag, m.status().message());
  if (m->info.algo != want)
    return engine::Status::InvalidArgument(
        flag, path + " is a " + engine::AlgoName(m->info.algo) + " model");
  return std::make_unique<engine::Model>(std::move(m.value()));
}

// The named agents, in the order given, out of the Table II set.
engine::StatusOr<std::vector<engine::AgentSpec>> SelectAgents(
    const std::vector<engine::AgentSpec>& all, const std::string& list) {
  std::vector<engine::AgentSpec> chosen;
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    const size_t b = name.find_first_not_of(" \t"), e = name.find_last_not_of(" \t");
    name = b == std::string::npos ? "" : name.substr(b, e - b + 1);
    bool found = false;
    for (const engine::AgentSpec& a : all) {
      if (a.name != name) continue;
      for (const engine::AgentSpec& c : chosen)
        if (c.name == name) return engine::Status::InvalidArgument("--agents", name + " twice");
      chosen.push_back(a);
      found = true;
    }
    if (!found) {
      std::string names;
      for (const engine::AgentSpec& a : all) {
        if (!names.empty()) names += ", ";
        names += a.name;
      }
      return engine::Status::InvalidArgument(
          "--agents", "unknown agent \"" + name + "\" (available: " + names + ")");
    }
  }
  if (chosen.empty()) return engine::Status::InvalidArgument("--agents", "names no agent");
  if (chosen.size() > 8) return engine::Status::InvalidArgument("--agents", "at most 8 agents");
  return chosen;
}

figures::AgentTrace ToTrace(const engine::EpisodeRecord& rec, const std::string& name,
                            double dt_s) {
  figures::AgentTrace trace;
  trace.name = name;
  trace.outcome = OutcomeLabel(rec.outcome);
  trace.steps = rec.steps;
  for (const engine::TraceStep& s : rec.trace) {
    figures::TracePoint p;
    p.t_s = s.t * dt_s;
    p.x_m = s.x;
    p.y_m = s.y;
    p.rtv = s.rtv;
    p.alpha = s.alpha;
    p.decided = s.action >= 0;  // the evaluator closes a trace with the final position, action -1
    trace.points.push_back(p);
  }
  return trace;
}

engine::Status WriteText(const std::string& path, const std::string& text,
                         const std::string& flag) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return engine::Status::InvalidArgument(flag, "cannot open " + path);
  out << text;
  out.close();
  if (!out) return engine::Status::InvalidArgument(flag, "cannot write " + path);
  return engine::Status::Ok();
}

int Fail(const engine::Status& s, int code) {
  std::cerr << "artiqn figure: " << s.ToString() << "\n";
  return code;
}

// The models, the suite and the agents of a figure, exactly as `artiqn eval` builds them. The
// agents point into the models, which live on the heap so the struct can move.
struct FigureSetup {
  std::unique_ptr<engine::Model> iqn, dqn;
  engine::EvalConfig config;
  std::vector<engine::AgentSpec> agents;
};

engine::StatusOr<FigureSetup> SetUpFigure(const FigureOptions& o) {
  FigureSetup setup;
  engine::StatusOr<std::unique_ptr<engine::Model>> iqn =
      LoadTyped(o.iqn, "--iqn", engine::Algo::kIqn);
  if (!iqn.ok()) return iqn.status();
  setup.iqn = std::move(iqn.value());
  if (!o.dqn.empty()) {
    engine::StatusOr<std::unique_ptr<engine::Model>> dqn =
        LoadTyped(o.dqn, "--dqn", engine::Algo::kDqn);
    if (!dqn.ok()) return dqn.status();
    setup.dqn = std::move(dqn.value());
  }
  const engine::Model& model = *setup.iqn;
  engine::EvalConfig& config = setup.config;
  if (o.preset.empty()) {
    config.env = engine::TrainingEnvConfig(model.info);
  } else {
    engine::StatusOr<engine::EnvConfig> env = engine::EnvPreset(o.preset);
    if (!env.ok()) return engine::Status::InvalidArgument("--preset", env.status().message());
    config.env = *env;
  }
  engine::PilotConfig base = engine::DefaultPilotConfig(model.info);
  base.v_max_mps = config.env.v_max_mps;
  if (o.eta >= 0) base.ewaf.eta = static_cast<float>(o.eta);
  engine::StatusOr<std::vector<engine::AgentSpec>> agents =
      SelectAgents(engine::Table2Agents(&model, setup.dqn.get(), base), o.agents);
  if (!agents.ok()) return agents.status();
  setup.agents = std::move(agents.value());
  // The evaluator derives each episode's world and pilot seeds from (seed, n_obs, episode)
  // internally; running episodes 0..I through it (rather than re-deriving the seeds here) keeps
  // the figure tied to the Table II episode by construction. Costs I extra episodes per agent.
  config.n_obs = {o.n_obs};
  config.episodes = o.episode + 1;
  config.seed = static_cast<uint64_t>(o.seed);
  config.threads = 1;
  config.trace = true;
  return setup;
}

// Episode I of every agent, in the agents' order, from the evaluator's result.
engine::StatusOr<std::vector<engine::EpisodeRecord>> PickEpisode(engine::EvalResult* result,
                                                                 int episode, size_t agents) {
  std::vector<engine::EpisodeRecord> records(agents);
  std::vector<bool> found(agents, false);
  for (engine::EpisodeRecord& rec : result->episodes) {
    if (rec.episode != episode) continue;
    found[static_cast<size_t>(rec.agent)] = true;
    records[static_cast<size_t>(rec.agent)] = std::move(rec);
  }
  for (bool f : found) {
    if (!f) return engine::Status::Internal("the evaluator returned no record for the episode");
  }
  return records;
}

// The trajectories figure and, when asked, the risk figure of the ART agent (else the first).
int WriteFigures(const FigureOptions& o, const figures::TrajectoryFigureInput& fig,
                 size_t risk_agent) {
  engine::StatusOr<std::string> svg = figures::BuildTrajectoryFigure(fig);
  if (!svg.ok()) return Fail(svg.status(), kExitFailure);
  engine::Status written = WriteText(o.out_trajectories, *svg, "--out-trajectories");
  if (!written.ok()) return Fail(written, kExitFailure);
  if (o.out_risk.empty()) return kExitOk;
  const figures::AgentTrace& t = fig.agents[risk_agent];
  engine::StatusOr<std::string> risk =
      figures::BuildRiskFigure(t, "RTV and CVaR \xce\xb1 along " + t.name + " (" + t.outcome +
                                      ", " + std::to_string(t.steps) + " steps)");
  if (!risk.ok()) return Fail(risk.status(), kExitFailure);
  written = WriteText(o.out_risk, *risk, "--out-risk");
  if (!written.ok()) return Fail(written, kExitFailure);
  return kExitOk;
}

void ReportFigure(const FigureOptions& o, const FigureSetup& setup,
                  const std::vector<engine::EpisodeRecord>& records, size_t risk_agent) {
  const std::vector<engine::AgentSpec>& agents = setup.agents;
  if (!o.json) {
    for (size_t k = 0; k < agents.size(); ++k) {
      const engine::EpisodeRecord& r = records[k];
      std::printf("%-10s %-9s %4d steps  return %7.2f  mean RTV %.4f  mean alpha %.3f\n",
                  agents[k].name.c_str(), OutcomeLabel(r.outcome), r.steps,
                  static_cast<double>(r.episode_return), static_cast<double>(r.mean_rtv),
                  static_cast<double>(r.mean_alpha));
    }
    std::printf("wrote %s%s%s\n", o.out_trajectories.c_str(), o.out_risk.empty() ? "" : " and ",
                o.out_risk.c_str());
    return;
  }
  nlohmann::json rows = nlohmann::json::array();
  for (size_t k = 0; k < agents.size(); ++k) {
    const engine::EpisodeRecord& r = records[k];
    rows.push_back({{"agent", agents[k].name},
                    {"outcome", OutcomeLabel(r.outcome)},
                    {"steps", r.steps},
                    {"return", json_out::Num(static_cast<double>(r.episode_return))},
                    {"mean_rtv", json_out::Num(static_cast<double>(r.mean_rtv))},
                    {"mean_alpha", json_out::Num(static_cast<double>(r.mean_alpha))}});
  }
  nlohmann::json report = {
      {"episode", o.episode},
      {"n_obs", o.n_obs},
      {"seed", setup.config.seed},
      {"preset", setup.config.env.preset},
      {"trajectories_svg", o.out_trajectories},
      {"risk_svg", o.out_risk.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.out_risk)},
      {"risk_agent", agents[risk_agent].name},
      {"agents", rows}};
  std::cout << report.dump(2) << "\n";
}

int RunFigure(const FigureOptions& o) {
  engine::StatusOr<FigureSetup> setup = SetUpFigure(o);
  if (!setup.ok()) return Fail(setup.status(), kExitBadInput);
  engine::StatusOr<engine::EvalResult> result = engine::RunEvaluation(setup->config, setup->agents);
  if (!result.ok()) return Fail(result.status(), kExitBadInput);
  engine::StatusOr<std::vector<engine::EpisodeRecord>> records =
      PickEpisode(&result.value(), o.episode, setup->agents.size());
  if (!records.ok()) return Fail(records.status(), kExitFailure);
  const engine::EvalConfig& config = setup->config;
  figures::TrajectoryFigureInput fig;
  fig.world = records->front().world;  // the same world for every agent (paired evaluation)
  fig.goal_radius_m = config.env.goal_radius_m;
  fig.marker_every_s = 1.0;
  fig.title = "Evaluation environment " + std::to_string(o.episode) + " (n_obs " +
              std::to_string(o.n_obs) + ", seed " + std::to_string(o.seed) + ", " +
              config.env.preset + " preset)";
  size_t risk_agent = 0;
  for (size_t k = 0; k < setup->agents.size(); ++k) {
    fig.agents.push_back(ToTrace((*records)[k], setup->agents[k].name, config.env.dt_s));
    if (setup->agents[k].kind == engine::AgentKind::kArt) risk_agent = k;
  }
  if (const int code = WriteFigures(o, fig, risk_agent); code != kExitOk) return code;
  ReportFigure(o, *setup, *records, risk_agent);
  return kExitOk;
}

}  // namespace

void AddFigureCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<FigureOptions>();
  CLI::App* cmd = app->add_subcommand(
      "figure", "SVG figures of one evaluation episode: trajectories by RTV, RTV and alpha");
  cmd->add_option("--iqn", o->iqn, "IQN model (IQN(alpha) agents and ART-IQN)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--dqn", o->dqn, "DQN model (makes the DQN agent available)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--n-obs", o->n_obs, "obstacle count of the evaluation suite")
      ->check(CLI::Range(0, 64));
  cmd->add_option("--episode", o->episode, "evaluation environment index (0-based)")
      ->check(CLI::Range(0, 99999));
  cmd->add_option("--seed", o->seed, "suite seed")->check(CLI::NonNegativeNumber);
  cmd->add_option("--preset", o->preset, "environment preset (default: the model's)")
      ->check(CLI::IsMember({"paper", "reference"}));
  cmd->add_option("--agents", o->agents, "comma-separated Table II agent names");
  cmd->add_option("--eta", o->eta, "EWAF step size for ART-IQN")->check(CLI::Range(0.0, 100.0));
  cmd->add_option("--out-trajectories", o->out_trajectories, "trajectory SVG to write")->required();
  cmd->add_option("--out-risk", o->out_risk, "RTV/alpha SVG to write");
  cmd->add_flag("--json", o->json, "print a JSON summary per agent");
  cmd->callback([o, exit_code] { *exit_code = RunFigure(*o); });
}

}  // namespace cli
