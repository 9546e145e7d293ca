#include "engine/rl/config_json.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/json/field_table.h"
#include "engine/rl/obs_history.h"

namespace engine {
namespace {

using json_fields::ApplyFields;
using json_fields::Bool;
using json_fields::Enum;
using json_fields::Field;
using json_fields::Number;
using json_fields::WriteFields;
using nlohmann::json;

const std::vector<Field<EnvConfig>>& EnvFields() {
  static const std::vector<Field<EnvConfig>> kFields = {
      Number("arena_half_width_m", &EnvConfig::arena_half_width_m, 0.5, 100),
      Number("dt_s", &EnvConfig::dt_s, 1e-3, 10),
      Number("horizon_steps", &EnvConfig::horizon_steps, 1, 100000),
      Number("goal_radius_m", &EnvConfig::goal_radius_m, 1e-3, 10),
      Number("drone_radius_m", &EnvConfig::drone_radius_m, 1e-3, 1),
      Number("safety_margin_m", &EnvConfig::safety_margin_m, 0, 10),
      Number("v_max_mps", &EnvConfig::v_max_mps, 1e-3, 20),
      Number("laser_range_m", &EnvConfig::laser_range_m, 0.1, 100),
      Number("laser_noise_sd_m", &EnvConfig::laser_noise_sd_m, 0, 10),
      Enum("reward_style", &EnvConfig::reward_style,
           {{"paper", RewardStyle::kPaper}, {"reference", RewardStyle::kReference}}),
      Bool("swept_collision", &EnvConfig::swept_collision),
      Enum("train_start", &EnvConfig::train_start,
           {{"fixed", StartRule::kFixed}, {"random_clear", StartRule::kRandomClear}}),
      Number("train_fixed_start_share", &EnvConfig::train_fixed_start_share, 0, 1),
      Enum("goal_rule", &EnvConfig::goal_rule,
           {{"distance", GoalRule::kDistance}, {"box", GoalRule::kBox}}),
      Number("start_x_m", &EnvConfig::start_x_m, -100, 100),
      Number("start_y_m", &EnvConfig::start_y_m, -100, 100),
      Number("goal_x_min_m", &EnvConfig::goal_x_min_m, -100, 100),
      Number("goal_x_max_m", &EnvConfig::goal_x_max_m, -100, 100),
      Number("goal_y_min_m", &EnvConfig::goal_y_min_m, -100, 100),
      Number("goal_y_max_m", &EnvConfig::goal_y_max_m, -100, 100),
      Number("goal_dist_min_m", &EnvConfig::goal_dist_min_m, 0, 100),
      Number("goal_dist_max_m", &EnvConfig::goal_dist_max_m, 0, 100),
      Number("start_clearance_m", &EnvConfig::start_clearance_m, 0, 10),
      Bool("eval_start_clear", &EnvConfig::eval_start_clear),
      Number("obs_width_min_m", &EnvConfig::obs_width_min_m, 0.01, 10),
      Number("obs_width_max_m", &EnvConfig::obs_width_max_m, 0.01, 10),
      Number("obs_height_min_m", &EnvConfig::obs_height_min_m, 0.01, 10),
      Number("obs_height_max_m", &EnvConfig::obs_height_max_m, 0.01, 10),
      Number("obs_cx_min_m", &EnvConfig::obs_cx_min_m, -100, 100),
      Number("obs_cx_max_m", &EnvConfig::obs_cx_max_m, -100, 100),
      Number("obs_cy_min_m", &EnvConfig::obs_cy_min_m, -100, 100),
      Number("obs_cy_max_m", &EnvConfig::obs_cy_max_m, -100, 100),
      Number("stage1_max_obs", &EnvConfig::stage1_max_obs, 0, 64),
      Number("stage2_min_obs", &EnvConfig::stage2_min_obs, 0, 64),
      Number("stage2_max_obs", &EnvConfig::stage2_max_obs, 0, 64),
  };
  return kFields;
}

const std::vector<Field<NetSpec>>& NetFields() {
  static const std::vector<Field<NetSpec>> kFields = {
      Number("hidden", &NetSpec::hidden, 1, 8192),
      Number("n_cos", &NetSpec::n_cos, 1, 1024),
  };
  return kFields;
}

const std::vector<Field<AdamConfig>>& AdamFields() {
  static const std::vector<Field<AdamConfig>> kFields = {
      Number("lr", &AdamConfig::lr, 1e-8, 1),
      Number("beta1", &AdamConfig::beta1, 0, 0.999999),
      Number("beta2", &AdamConfig::beta2, 0, 0.999999999),
      Number("eps", &AdamConfig::eps, 1e-12, 1),
  };
  return kFields;
}

const std::vector<Field<TrainConfig>>& TrainFields() {
  static const std::vector<Field<TrainConfig>> kFields = {
      Enum("algo", &TrainConfig::algo, {{"iqn", Algo::kIqn}, {"dqn", Algo::kDqn}}),
      Number("frames", &TrainConfig::frames, 1, 1e9),
      Number("seed", &TrainConfig::seed, 0, 9.007199254740992e15),
      Number("batch_size", &TrainConfig::batch_size, 1, 4096),
      Number("replay_capacity", &TrainConfig::replay_capacity, 1, 10000000),
      Number("gamma", &TrainConfig::gamma, 0, 1),
      Number("n_taus", &TrainConfig::n_taus, 1, 256),
      Number("n_target_taus", &TrainConfig::n_target_taus, 1, 256),
      Number("k_policy", &TrainConfig::k_policy, 1, 1024),
      Number("rtv_levels", &TrainConfig::rtv_levels, 2, 1024),
      Enum("rtv_formula", &TrainConfig::rtv_formula,
           {{"paper", RtvFormula::kPaper}, {"reference", RtvFormula::kReference}}),
      Number("kappa", &TrainConfig::kappa, 1e-6, 100),
      Enum("loss_norm", &TrainConfig::loss_norm,
           {{"paper", LossNorm::kPaper}, {"reference", LossNorm::kReference}}),
      Enum("target_rule", &TrainConfig::target_rule,
           {{"argmax_mean", TargetRule::kArgmaxMean},
            {"per_tau_max", TargetRule::kPerTauMax},
            {"cvar_alpha", TargetRule::kCvarAlpha}}),
      Number("grad_clip_norm", &TrainConfig::grad_clip_norm, 1e-6, 1e6),
      Number("target_update_tau", &TrainConfig::target_update_tau, 0, 1),
      Number("learn_every_steps", &TrainConfig::learn_every_steps, 1, 1000),
      Bool("bootstrap_on_timeout", &TrainConfig::bootstrap_on_timeout),
      Number("epsilon_start", &TrainConfig::epsilon_start, 0, 1),
      Number("epsilon_end", &TrainConfig::epsilon_end, 0, 1),
      Number("epsilon_decay_fraction", &TrainConfig::epsilon_decay_fraction, 0, 1),
      Bool("cvar_training", &TrainConfig::cvar_training),
      Number("curriculum_success", &TrainConfig::curriculum_success, 0, 1),
      Number("curriculum_window", &TrainConfig::curriculum_window, 0, 100000),
      Number("max_episodes", &TrainConfig::max_episodes, 0, 1e9),
      Number("checkpoint_every_frames", &TrainConfig::checkpoint_every_frames, 1, 1e9),
      Number("threads", &TrainConfig::threads, 1, 64),
      Bool("balance_threads", &TrainConfig::balance_threads),
      Number("shaping_per_m", &TrainConfig::shaping_per_m, 0, 1000),
      Number("n_step", &TrainConfig::n_step, 1, 64),
      Bool("far_start", &TrainConfig::far_start),
      Number("far_start_window", &TrainConfig::far_start_window, 1, 100000),
      Number("far_start_success", &TrainConfig::far_start_success, 0, 1),
      Number("far_start_step", &TrainConfig::far_start_step, 1e-3, 1),
      Number("obs_history", &TrainConfig::obs_history, 1, kMaxObsHistory),
      Number("heldout_every_frames", &TrainConfig::heldout_every_frames, 0, 1e9),
      Number("heldout_episodes", &TrainConfig::heldout_episodes, 1, 1000),
      Number("heldout_seed", &TrainConfig::heldout_seed, 0, 9.007199254740992e15),
  };
  return kFields;
}

StatusOr<json> ParseObject(const std::string& text) {
  json doc = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return Status::InvalidArgument("config", "is not valid JSON");
  if (!doc.is_object()) return Status::InvalidArgument("config", "must be a JSON object");
  return doc;
}

Status ApplyTrainObject(const json& doc, TrainConfig* config) {
  for (const auto& [key, value] : doc.items()) {
    if (key == "preset") continue;
    if (key == "env" || key == "net" || key == "adam") {
      if (!value.is_object()) return Status::InvalidArgument(key, "must be an object");
      if (key == "env")
        ENGINE_RETURN_IF_ERROR(ApplyFields(value, EnvFields(), "env.", &config->env));
      if (key == "net")
        ENGINE_RETURN_IF_ERROR(ApplyFields(value, NetFields(), "net.", &config->net));
      if (key == "adam")
        ENGINE_RETURN_IF_ERROR(ApplyFields(value, AdamFields(), "adam.", &config->adam));
      continue;
    }
    ENGINE_RETURN_IF_ERROR(ApplyFields(json{{key, value}}, TrainFields(), "", config));
  }
  return config->Validate();
}

}  // namespace

StatusOr<TrainConfig> TrainConfigFromJson(const std::string& json_text) {
  StatusOr<json> doc = ParseObject(json_text);
  if (!doc.ok()) return doc.status();
  std::string preset = "paper";
  if (doc->contains("preset")) {
    if (!(*doc)["preset"].is_string()) return Status::InvalidArgument("preset", "must be a string");
    preset = (*doc)["preset"].get<std::string>();
  }
  StatusOr<TrainConfig> config = TrainPreset(preset);
  if (!config.ok()) return config.status();
  ENGINE_RETURN_IF_ERROR(ApplyTrainObject(*doc, &config.value()));
  return config;
}

Status ApplyTrainConfigJson(const std::string& json_text, TrainConfig* base) {
  StatusOr<json> doc = ParseObject(json_text);
  if (!doc.ok()) return doc.status();
  if (doc->contains("preset"))
    return Status::InvalidArgument("preset", "cannot be changed on top of an existing config");
  return ApplyTrainObject(*doc, base);
}

std::string TrainConfigToJson(const TrainConfig& config) {
  json out = WriteFields(config, TrainFields());
  out["preset"] = config.preset;
  out["env"] = WriteFields(config.env, EnvFields());
  out["net"] = WriteFields(config.net, NetFields());
  out["adam"] = WriteFields(config.adam, AdamFields());
  return out.dump();
}

std::string TrainConfigJsonSchema() {
  json schema = json_fields::ObjectSchema(TrainFields());
  schema["properties"]["preset"] = {{"type", "string"},
                                    {"enum", TrainPresetNames()},
                                    {"description", "the preset the other keys override"}};
  schema["properties"]["env"] = json_fields::ObjectSchema(EnvFields());
  schema["properties"]["net"] = json_fields::ObjectSchema(NetFields());
  schema["properties"]["adam"] = json_fields::ObjectSchema(AdamFields());
  return schema.dump();
}

StatusOr<EnvConfig> EnvConfigFromJson(const std::string& json_text) {
  StatusOr<json> doc = ParseObject(json_text);
  if (!doc.ok()) return doc.status();
  std::string preset = "paper";
  json rest = *doc;
  if (rest.contains("preset")) {
    if (!rest["preset"].is_string()) return Status::InvalidArgument("preset", "must be a string");
    preset = rest["preset"].get<std::string>();
    rest.erase("preset");
  }
  StatusOr<EnvConfig> config = EnvPreset(preset);
  if (!config.ok()) return config.status();
  ENGINE_RETURN_IF_ERROR(ApplyFields(rest, EnvFields(), "", &config.value()));
  ENGINE_RETURN_IF_ERROR(config->Validate());
  return config;
}

std::string EnvConfigToJson(const EnvConfig& config) {
  json out = WriteFields(config, EnvFields());
  out["preset"] = config.preset;
  return out.dump();
}

}  // namespace engine
