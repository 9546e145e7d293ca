// artiqn tune-ewaf: choose the EWAF eta and b of ART-IQN from evaluation on held-out
// environments (a suite seed other than Table II's), pooled over one or more IQN models; with
// --check-seed, the choice is checked against the published default on a second held-out suite,
// and --apply makes the rule's outcome each model's default (written into its header).
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/list_args.h"
#include "cli/progress.h"
#include "engine/rl/config_json.h"
#include "engine/rl/ewaf_tuning.h"
#include "engine/rl/model.h"
#include "lab/json/json_out.h"

namespace cli {
namespace {

struct TuneOptions {
  std::vector<std::string> iqn;
  std::string n_obs = "2,6,12";
  int episodes = 100;
  int64_t seed = 7;
  int64_t check_seed = -1;  // < 0: no check
  bool apply = false;
  std::string etas = "0.1,0.25,0.5,1,2,4";
  std::string bs = "4,9,19";
  std::string ewaf_variant;  // empty: the model's default
  int threads = 2;
  bool json = false;
  bool quiet = false;
};

int Fail(const engine::Status& s) {
  std::cerr << "artiqn tune-ewaf: " << s.ToString() << "\n";
  return kExitBadInput;
}

nlohmann::json ScoreJson(const engine::EwafScore& s) {
  return {{"eta", engine::ShortestDecimal(s.eta)},
          {"b", engine::ShortestDecimal(s.b)},
          {"episodes", s.episodes},
          {"success_rate", json_out::Num(s.success_rate)},
          {"collision_rate", json_out::Num(s.collision_rate)},
          {"timeout_rate", json_out::Num(s.timeout_rate)},
          {"success_by_model", s.success_by_model}};
}

// One (eta, b) on one suite, pooled over the models.
engine::StatusOr<engine::EwafScore> ScoreOne(engine::EwafTuningConfig config, uint64_t seed,
                                             float eta, float b,
                                             const std::vector<const engine::Model*>& models,
                                             const engine::PilotConfig& base) {
  config.eval.seed = seed;
  config.etas = {eta};
  config.bs = {b};
  engine::StatusOr<std::vector<engine::EwafScore>> s = engine::ScoreEwafGrid(config, models, base);
  if (!s.ok()) return s.status();
  return s->front();
}

// The chosen and the published setting on the check suite, and the rule's verdict.
struct Check {
  engine::EwafScore at_default, at_chosen;
  bool helps = false;
};

// Writes the rule's outcome into every model file: the chosen setting, or (when it does not help)
// no tuned setting, so the published default applies again.
engine::Status ApplyToModels(const std::vector<std::string>& paths,
                             std::vector<engine::Model>* models,
                             const std::optional<engine::TunedEwaf>& tuned) {
  for (size_t i = 0; i < paths.size(); ++i) {
    (*models)[i].info.tuned_ewaf = tuned;
    engine::Status s = engine::SaveModel(&(*models)[i], paths[i]);
    if (!s.ok()) return engine::Status::InvalidArgument("--apply", paths[i] + ": " + s.message());
  }
  return engine::Status::Ok();
}

// The held-out seeds: tuning and its check never use Table II's environments.
engine::Status CheckSeeds(const TuneOptions& o) {
  const uint64_t table2_seed = engine::EvalConfig{}.seed;
  if (static_cast<uint64_t>(o.seed) == table2_seed) {
    return engine::Status::InvalidArgument(
        "--seed", "2022 is the Table II suite; tune on held-out environments (another seed)");
  }
  if (o.check_seed >= 0 &&
      (static_cast<uint64_t>(o.check_seed) == table2_seed || o.check_seed == o.seed)) {
    return engine::Status::InvalidArgument("--check-seed",
                                           "must differ from --seed and from Table II's 2022");
  }
  if (o.apply && o.check_seed < 0) {
    return engine::Status::InvalidArgument(
        "--apply", "needs --check-seed: a choice becomes the default only if it helps there");
  }
  return engine::Status::Ok();
}

// The grid of (eta, b) and the suite's obstacle counts from their flags.
engine::Status ReadGrid(const TuneOptions& o, engine::EwafTuningConfig* config) {
  engine::StatusOr<std::vector<int>> n_obs = ParseIntList(o.n_obs, "--n-obs");
  if (!n_obs.ok()) return n_obs.status();
  engine::StatusOr<std::vector<float>> etas = ParseFloatList(o.etas, "--eta");
  if (!etas.ok()) return etas.status();
  engine::StatusOr<std::vector<float>> bs = ParseFloatList(o.bs, "--b");
  if (!bs.ok()) return bs.status();
  config->etas = *etas;
  config->bs = *bs;
  config->eval.n_obs = *n_obs;
  return engine::Status::Ok();
}

engine::StatusOr<std::vector<engine::Model>> LoadIqnModels(const std::vector<std::string>& paths) {
  std::vector<engine::Model> models;
  models.reserve(paths.size());
  for (const std::string& path : paths) {
    engine::StatusOr<engine::Model> m = engine::LoadModel(path);
    if (!m.ok()) return engine::Status::InvalidArgument("--iqn", m.status().message());
    if (m->info.algo != engine::Algo::kIqn) {
      return engine::Status::InvalidArgument("--iqn", path + " is not an IQN model");
    }
    models.push_back(std::move(m.value()));
  }
  return models;
}

// Tuning starts from the variant's published setting, not from an earlier tuned one, so a rerun
// reaches the same decision.
engine::PilotConfig PublishedPilot(const TuneOptions& o, const engine::Model& model,
                                   const engine::EnvConfig& env) {
  engine::ModelInfo published = model.info;
  published.tuned_ewaf.reset();
  engine::PilotConfig base = engine::DefaultPilotConfig(published);
  base.v_max_mps = env.v_max_mps;
  if (!o.ewaf_variant.empty()) {
    engine::SelectEwafVariant(&base.ewaf, o.ewaf_variant == "paper"
                                              ? engine::EwafVariant::kPaper
                                              : engine::EwafVariant::kReference);
  }
  return base;
}

// The chosen and the published setting scored on the check suite, and the rule's verdict.
engine::StatusOr<Check> CheckChoice(const TuneOptions& o, const engine::EwafTuningConfig& config,
                                    const engine::EwafScore& chosen,
                                    const std::vector<const engine::Model*>& models,
                                    const engine::PilotConfig& base) {
  const auto check_seed = static_cast<uint64_t>(o.check_seed);
  engine::StatusOr<engine::EwafScore> at_default =
      ScoreOne(config, check_seed, base.ewaf.eta, base.ewaf.b, models, base);
  if (!at_default.ok()) return at_default.status();
  engine::StatusOr<engine::EwafScore> at_chosen =
      ScoreOne(config, check_seed, chosen.eta, chosen.b, models, base);
  if (!at_chosen.ok()) return at_chosen.status();
  return Check{*at_default, *at_chosen, engine::EwafChoiceHelps(*at_chosen, *at_default)};
}

// What --apply writes when the choice helps: the setting and, for whoever reads the model
// later, how it was chosen.
engine::TunedEwaf TunedSetting(const TuneOptions& o, size_t grid_size,
                               const engine::EwafScore& chosen, const Check& check,
                               const engine::PilotConfig& base) {
  std::ostringstream why;
  why << "artiqn tune-ewaf: best of " << grid_size << " on suite seed " << o.seed << " (success "
      << chosen.success_rate << "), checked on suite seed " << o.check_seed << ": success "
      << check.at_chosen.success_rate << " vs " << check.at_default.success_rate
      << " at the published eta " << base.ewaf.eta << ", b " << base.ewaf.b << "; " << o.episodes
      << " environments per n_obs, " << o.iqn.size() << " model(s)";
  return engine::TunedEwaf{chosen.eta, chosen.b, why.str()};
}

nlohmann::json ReportJson(const TuneOptions& o, const engine::EwafTuningConfig& config,
                          const std::vector<engine::EwafScore>& scores, size_t best,
                          const engine::PilotConfig& base, const std::optional<Check>& check) {
  nlohmann::json rows = nlohmann::json::array();
  for (const engine::EwafScore& s : scores) rows.push_back(ScoreJson(s));
  nlohmann::json report = {{"seed", o.seed},
                           {"episodes", o.episodes},
                           {"n_obs", config.eval.n_obs},
                           {"models", o.iqn},
                           {"scores", rows},
                           {"best",
                            {{"eta", engine::ShortestDecimal(scores[best].eta)},
                             {"b", engine::ShortestDecimal(scores[best].b)}}}};
  report["default"] = {{"eta", engine::ShortestDecimal(base.ewaf.eta)},
                       {"b", engine::ShortestDecimal(base.ewaf.b)},
                       {"variant", engine::EwafVariantName(base.ewaf.variant)}};
  if (check) {
    report["check"] = {{"seed", o.check_seed},
                       {"default", ScoreJson(check->at_default)},
                       {"chosen", ScoreJson(check->at_chosen)},
                       {"helps", check->helps},
                       {"applied", o.apply}};
  }
  return report;
}

void PrintScores(const TuneOptions& o, const std::vector<engine::EwafScore>& scores, size_t best,
                 const std::optional<Check>& check) {
  std::printf("%6s %6s %8s %8s %8s\n", "eta", "b", "success", "collide", "timeout");
  for (size_t i = 0; i < scores.size(); ++i) {
    const engine::EwafScore& s = scores[i];
    std::printf("%6g %6g %8.3f %8.3f %8.3f%s\n", static_cast<double>(s.eta),
                static_cast<double>(s.b), s.success_rate, s.collision_rate, s.timeout_rate,
                i == best ? "  <- best" : "");
  }
  if (check) {
    const char* applied = !o.apply       ? ""
                          : check->helps ? ", written into the models"
                                         : ", models keep the published default";
    std::printf("check on suite seed %lld: chosen %.3f vs default %.3f success: %s%s\n",
                static_cast<long long>(o.check_seed), check->at_chosen.success_rate,
                check->at_default.success_rate, check->helps ? "helps" : "does not help", applied);
  }
}

int RunTune(const TuneOptions& o) {
  if (engine::Status s = CheckSeeds(o); !s.ok()) return Fail(s);
  engine::EwafTuningConfig config;
  if (engine::Status s = ReadGrid(o, &config); !s.ok()) return Fail(s);
  engine::StatusOr<std::vector<engine::Model>> models = LoadIqnModels(o.iqn);
  if (!models.ok()) return Fail(models.status());
  std::vector<const engine::Model*> model_ptrs;
  for (const engine::Model& m : *models) model_ptrs.push_back(&m);
  config.eval.env = engine::TrainingEnvConfig(models->front().info);
  config.eval.episodes = o.episodes;
  config.eval.seed = static_cast<uint64_t>(o.seed);
  config.eval.threads = o.threads;
  const engine::PilotConfig base = PublishedPilot(o, models->front(), config.eval.env);

  const auto total =
      static_cast<int64_t>(models->size() * config.etas.size() * config.bs.size() *
                           config.eval.n_obs.size() * static_cast<size_t>(o.episodes));
  int64_t done = 0;
  ProgressLine progress(!o.quiet && StderrIsTerminal());
  engine::StatusOr<std::vector<engine::EwafScore>> scores =
      engine::ScoreEwafGrid(config, model_ptrs, base, [&](const engine::EpisodeRecord&) {
        ++done;
        progress.Show("tune-ewaf " + std::to_string(done) + "/" + std::to_string(total) +
                      " episodes");
      });
  progress.Finish();
  if (!scores.ok()) return Fail(scores.status());
  const size_t best = engine::PickBestEwaf(*scores, base.ewaf.eta, base.ewaf.b);
  const engine::EwafScore& chosen = (*scores)[best];

  std::optional<Check> check;
  if (o.check_seed >= 0) {
    engine::StatusOr<Check> checked = CheckChoice(o, config, chosen, model_ptrs, base);
    if (!checked.ok()) return Fail(checked.status());
    check = *checked;
    if (o.apply) {
      std::optional<engine::TunedEwaf> tuned;
      if (check->helps) tuned = TunedSetting(o, scores->size(), chosen, *check, base);
      if (engine::Status s = ApplyToModels(o.iqn, &models.value(), tuned); !s.ok()) return Fail(s);
    }
  }
  if (o.json) {
    std::cout << ReportJson(o, config, *scores, best, base, check).dump(2) << "\n";
  } else {
    PrintScores(o, *scores, best, check);
  }
  return kExitOk;
}

}  // namespace

void AddTuneEwafCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<TuneOptions>();
  CLI::App* cmd = app->add_subcommand(
      "tune-ewaf", "Choose ART-IQN's EWAF eta and b on held-out evaluation environments");
  cmd->add_option("--iqn", o->iqn, "IQN model(s); scores are pooled over them")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--n-obs", o->n_obs, "obstacle counts, e.g. 2,6,12");
  cmd->add_option("--episodes", o->episodes, "environments per n_obs")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", o->seed, "held-out suite seed (not Table II's 2022)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--check-seed", o->check_seed,
                  "second held-out suite on which the choice must beat the default")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--apply", o->apply,
                "write the outcome into the models: the choice if it helps on --check-seed, "
                "else the published default");
  cmd->add_option("--eta", o->etas, "candidate step sizes, e.g. 0.25,0.5,1");
  cmd->add_option("--b", o->bs, "candidate bounds b, e.g. 4,9,19");
  cmd->add_option("--ewaf-variant", o->ewaf_variant,
                  "EWAF to tune: paper (Algorithm 1) or reference (windowed); default: the model's")
      ->check(CLI::IsMember({"paper", "reference"}));
  cmd->add_option("--threads", o->threads, "worker threads")->check(CLI::Range(1, 64));
  cmd->add_flag("--json", o->json, "print the JSON report");
  cmd->add_flag("--quiet", o->quiet, "no progress line");
  cmd->callback([o, exit_code] { *exit_code = RunTune(*o); });
}

}  // namespace cli
