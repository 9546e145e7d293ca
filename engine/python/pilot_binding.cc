// The pilot, model headers and the Table II suite for Python. Decisions come back as the same
// dict `artiqn decide --json` prints and evaluation rows as `artiqn eval --json`'s rows (one JSON
// writer for all, lab/json/json_out); rollouts as numpy arrays.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "engine/rl/evaluator.h"
#include "engine/rl/model.h"
#include "engine/rl/pilot.h"
#include "env_core.h"
#include "lab/json/json_out.h"

namespace artiqn_py {
namespace {

using engine::StatusOr;

std::unique_ptr<engine::Model> LoadOrThrow(const std::string& path, const std::string& arg) {
  StatusOr<engine::Model> m = engine::LoadModel(path);
  if (!m.ok()) throw py::value_error(arg + ": " + path + ": " + m.status().message());
  return std::make_unique<engine::Model>(std::move(m.value()));
}

float CheckedAlpha(double alpha) {
  if (!(alpha > 0.0 && alpha <= 1.0)) throw py::value_error("alpha: must be in (0, 1]");
  return static_cast<float>(alpha);
}

// One model flying: the network (owned, so the pilot's pointer stays valid), the pilot with the
// model's own decision settings, and the Rng of its CVaR tau samples.
class PilotCore {
 public:
  PilotCore(const std::string& model_path, uint64_t seed)
      : model_(LoadOrThrow(model_path, "model_path")),
        pilot_(model_->info.algo == engine::Algo::kIqn
                   ? engine::Pilot(&model_->iqn, engine::DefaultPilotConfig(model_->info))
                   : engine::Pilot(&model_->dqn, engine::DefaultPilotConfig(model_->info))),
        rng_(seed) {}

  // alpha given: that fixed CVaR alpha; None: ART-IQN's EWAF adapts it (IQN models).
  void ChooseAlpha(std::optional<double> alpha) {
    if (alpha) {
      pilot_.set_fixed_alpha(CheckedAlpha(*alpha));
    } else if (pilot_.is_iqn()) {
      pilot_.set_adaptive(true);
    }
  }

  py::object Decide(const py::array_t<float, py::array::c_style | py::array::forcecast>& obs,
                    std::optional<double> alpha) {
    if (obs.ndim() != 1 || obs.size() != engine::kObsDim)
      throw py::value_error("obs: must be 7 numbers (px, py, d_g, r(+x), r(+y), r(-x), r(-y))");
    engine::Observation o{};
    std::copy(obs.data(), obs.data() + engine::kObsDim, o.begin());
    for (float v : o)
      if (!std::isfinite(v)) throw py::value_error("obs: must be finite");
    ChooseAlpha(alpha);
    return FromJson(json_out::DecisionJson(pilot_.Decide(o, &rng_)).dump());
  }

  void Reset() { pilot_.ResetEpisode(); }

  py::dict Rollout(EnvCore* env, std::optional<uint64_t> seed, std::optional<double> alpha,
                   int stage) {
    ChooseAlpha(alpha);
    StatusOr<engine::Observation> first = env->Reset(seed, stage);
    ThrowIfError(first.status());
    pilot_.ResetEpisode();
    std::vector<float> obs(first->begin(), first->end()), rewards, rtv, alphas, xy;
    std::vector<int64_t> actions;
    xy.push_back(env->env().position().x);
    xy.push_back(env->env().position().y);
    engine::Outcome outcome = engine::Outcome::kRunning;
    bool finite = true;
    {
      py::gil_scoped_release release;
      engine::Observation o = *first;
      while (env->running()) {
        const engine::Decision& d = pilot_.Decide(o, &rng_);
        if (!d.finite) {
          finite = false;  // never act on a NaN decision: the rollout stops here
          break;
        }
        const engine::StepResult r = *env->Step(d.action);
        actions.push_back(d.action);
        rewards.push_back(r.reward);
        rtv.push_back(d.rtv);
        alphas.push_back(d.alpha);
        obs.insert(obs.end(), r.obs.begin(), r.obs.end());
        xy.push_back(env->env().position().x);
        xy.push_back(env->env().position().y);
        o = r.obs;
        outcome = r.outcome;
      }
    }
    const auto n = static_cast<py::ssize_t>(actions.size());
    auto array2 = [](const std::vector<float>& v, py::ssize_t cols) {
      py::array_t<float> a({static_cast<py::ssize_t>(v.size()) / cols, cols});
      std::copy(v.begin(), v.end(), a.mutable_data());
      return a;
    };
    auto array1 = [](const auto& v) {
      using T = typename std::decay_t<decltype(v)>::value_type;
      py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
      std::copy(v.begin(), v.end(), a.mutable_data());
      return a;
    };
    double total = 0.0;
    for (float r : rewards) total += static_cast<double>(r);
    py::dict out;
    out["obs"] = array2(obs, engine::kObsDim);
    out["positions"] = array2(xy, 2);
    out["actions"] = array1(actions);
    out["rewards"] = array1(rewards);
    out["rtv"] = array1(rtv);
    out["alpha"] = array1(alphas);
    out["outcome"] = finite ? engine::OutcomeName(outcome) : "non_finite_decision";
    out["return"] = total;
    out["steps"] = n;
    return out;
  }

  bool is_iqn() const { return pilot_.is_iqn(); }
  std::string algo() const { return engine::AlgoName(model_->info.algo); }
  std::string preset() const { return model_->info.preset; }
  float next_alpha() const { return pilot_.alpha(); }

 private:
  std::unique_ptr<engine::Model> model_;
  engine::Pilot pilot_;
  engine::Rng rng_;
};

py::list Table2(std::optional<std::string> iqn_path, std::optional<std::string> dqn_path,
                const std::vector<int>& n_obs, int episodes, uint64_t seed, int threads,
                std::optional<double> eta, std::optional<std::string> preset) {
  if (!iqn_path && !dqn_path) throw py::value_error("iqn: give iqn and/or dqn model paths");
  if (episodes < 1 || episodes > 100000) throw py::value_error("episodes: must be in [1, 100000]");
  if (threads < 1 || threads > 64) throw py::value_error("threads: must be in [1, 64]");
  if (eta && !(*eta >= 0.0 && *eta <= 100.0)) throw py::value_error("eta: must be in [0, 100]");
  std::unique_ptr<engine::Model> iqn, dqn;
  if (iqn_path) iqn = LoadOrThrow(*iqn_path, "iqn");
  if (dqn_path) dqn = LoadOrThrow(*dqn_path, "dqn");
  if (iqn && iqn->info.algo != engine::Algo::kIqn)
    throw py::value_error("iqn: " + *iqn_path + " is a " + engine::AlgoName(iqn->info.algo) +
                          " model");
  if (dqn && dqn->info.algo != engine::Algo::kDqn)
    throw py::value_error("dqn: " + *dqn_path + " is a " + engine::AlgoName(dqn->info.algo) +
                          " model");
  const engine::Model& reference = iqn ? *iqn : *dqn;
  engine::EvalConfig config;
  if (preset) {
    StatusOr<engine::EnvConfig> env = engine::EnvPreset(*preset);
    if (!env.ok()) throw py::value_error("preset: " + env.status().message());
    config.env = *env;
  } else {
    config.env = engine::TrainingEnvConfig(reference.info);
  }
  config.n_obs = n_obs;
  config.episodes = episodes;
  config.seed = seed;
  config.threads = threads;
  engine::PilotConfig base = engine::DefaultPilotConfig(reference.info);
  base.v_max_mps = config.env.v_max_mps;
  if (eta) base.ewaf.eta = static_cast<float>(*eta);
  const std::vector<engine::AgentSpec> agents = engine::Table2Agents(iqn.get(), dqn.get(), base);
  StatusOr<engine::EvalResult> result = [&] {
    py::gil_scoped_release release;
    return engine::RunEvaluation(config, agents);
  }();
  ThrowIfError(result.status());
  py::list rows;
  for (const engine::EvalRow& r : result->rows)
    rows.append(FromJson(json_out::EvalRowJson(r).dump()));
  return rows;
}

}  // namespace

void BindPilot(py::module_& m) {
  py::class_<PilotCore>(m, "PilotCore")
      .def(py::init<const std::string&, uint64_t>(), py::arg("model_path"), py::arg("seed") = 0)
      .def("decide", &PilotCore::Decide, py::arg("obs"), py::arg("alpha") = py::none())
      .def("reset", &PilotCore::Reset)
      .def("rollout", &PilotCore::Rollout, py::arg("env"), py::arg("seed") = py::none(),
           py::arg("alpha") = py::none(), py::arg("stage") = 1)
      .def_property_readonly("is_iqn", &PilotCore::is_iqn)
      .def_property_readonly("algo", &PilotCore::algo)
      .def_property_readonly("preset", &PilotCore::preset)
      .def_property_readonly("next_alpha", &PilotCore::next_alpha);
  m.def(
      "model_info",
      [](const std::string& path) {
        std::unique_ptr<engine::Model> model = LoadOrThrow(path, "path");
        return FromJson(engine::ModelHeaderJson(model->info));
      },
      py::arg("path"));
  m.def("table2", &Table2, py::arg("iqn") = py::none(), py::arg("dqn") = py::none(),
        py::arg("n_obs") = std::vector<int>{2, 6, 12}, py::arg("episodes") = 100,
        py::arg("seed") = engine::kTable2SuiteSeed, py::arg("threads") = 2,
        py::arg("eta") = py::none(), py::arg("preset") = py::none());
}

}  // namespace artiqn_py
