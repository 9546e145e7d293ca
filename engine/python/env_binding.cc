// EnvCore and VectorEnvCore for Python: numpy arrays in and out, errors as ValueError /
// RuntimeError naming the argument, the GIL released while the vector steps.
#include <optional>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "engine/env/scenario.h"
#include "env_core.h"
#include "render.h"

namespace artiqn_py {
namespace {

using engine::StatusOr;

EnvSpec SpecOrThrow(const std::string& preset, const std::string& scenario,
                    std::optional<int> n_obs, const std::string& map_json,
                    const std::string& config_json) {
  if (n_obs && *n_obs < 0) throw py::value_error("n_obs: must be >= 0");
  StatusOr<EnvSpec> spec =
      MakeEnvSpec(preset, scenario, n_obs ? *n_obs : -1, map_json, config_json);
  ThrowIfError(spec.status());
  return *spec;
}

py::array_t<float> ObsArray(const engine::Observation& o) {
  py::array_t<float> a(engine::kObsDim);
  std::copy(o.begin(), o.end(), a.mutable_data());
  return a;
}

void RaiseStep(const engine::Status& s) {
  if (s.code() == engine::StatusCode::kFailedPrecondition) throw std::runtime_error(s.message());
  ThrowIfError(s);
}

}  // namespace

void BindEnv(py::module_& m) {
  m.attr("NUM_ACTIONS") = engine::kNumActions;
  m.attr("OBS_DIM") = engine::kObsDim;
  m.attr("OUTCOMES") = py::make_tuple("running", "goal", "collision", "timeout");

  py::class_<EnvCore>(m, "EnvCore")
      .def(py::init([](const std::string& preset, const std::string& scenario,
                       std::optional<int> n_obs, const std::string& map_json,
                       const std::string& config_json, uint64_t seed) {
             return EnvCore(SpecOrThrow(preset, scenario, n_obs, map_json, config_json), seed);
           }),
           py::arg("preset"), py::arg("scenario"), py::arg("n_obs"), py::arg("map_json"),
           py::arg("config_json"), py::arg("seed"))
      .def(
          "reset",
          [](EnvCore& e, std::optional<uint64_t> seed, int stage) {
            StatusOr<engine::Observation> o = e.Reset(seed, stage);
            ThrowIfError(o.status());
            return ObsArray(*o);
          },
          py::arg("seed") = py::none(), py::arg("stage") = 1)
      .def(
          "step",
          [](EnvCore& e, int64_t action) {
            StatusOr<engine::StepResult> r = e.Step(action);
            RaiseStep(r.status());
            return py::make_tuple(ObsArray(r->obs), static_cast<double>(r->reward),
                                  static_cast<int>(r->outcome),
                                  static_cast<double>(r->clearance_m));
          },
          py::arg("action"))
      .def(
          "render_rgb",
          [](const EnvCore& e, int size_px) {
            if (size_px < 16 || size_px > 4096)
              throw py::value_error("size_px: must be in [16, 4096]");
            const std::vector<uint8_t> rgb =
                RenderArena(e.env().world(), e.env().position(), e.env().last_lasers(),
                            e.env().config().goal_radius_m, size_px);
            py::array_t<uint8_t> out({size_px, size_px, 3});
            std::copy(rgb.begin(), rgb.end(), out.mutable_data());
            return out;
          },
          py::arg("size_px") = 400)
      .def_property_readonly("clearance_m", &EnvCore::clearance_m)
      .def_property_readonly("running", &EnvCore::running)
      .def_property_readonly("steps", [](const EnvCore& e) { return e.env().steps(); })
      .def_property_readonly("position",
                             [](const EnvCore& e) {
                               return py::make_tuple(e.env().position().x, e.env().position().y);
                             })
      .def_property_readonly("world_json",
                             [](const EnvCore& e) { return engine::WorldToJson(e.env().world()); })
      .def_property_readonly("arena_half_width_m",
                             [](const EnvCore& e) { return e.env().world().arena_half_width_m; })
      .def_property_readonly("preset", [](const EnvCore& e) { return e.spec().preset; })
      .def_property_readonly("scenario", [](const EnvCore& e) { return e.spec().scenario_name; })
      .def_property_readonly("laser_range_m",
                             [](const EnvCore& e) { return e.spec().config.laser_range_m; })
      .def_property_readonly("v_max_mps",
                             [](const EnvCore& e) { return e.spec().config.v_max_mps; })
      .def_property_readonly("dt_s", [](const EnvCore& e) { return e.spec().config.dt_s; })
      .def_property_readonly("horizon_steps",
                             [](const EnvCore& e) { return e.spec().config.horizon_steps; });

  py::class_<VectorEnvCore>(m, "VectorEnvCore")
      .def(py::init([](int num_envs, const std::string& preset, const std::string& scenario,
                       std::optional<int> n_obs, const std::string& map_json,
                       const std::string& config_json, uint64_t seed, int threads) {
             if (num_envs < 1 || num_envs > (1 << 20))
               throw py::value_error("num_envs: must be in [1, 1048576]");
             if (threads < 1 || threads > 2) throw py::value_error("threads: must be 1 or 2");
             return VectorEnvCore(SpecOrThrow(preset, scenario, n_obs, map_json, config_json),
                                  num_envs, seed, threads);
           }),
           py::arg("num_envs"), py::arg("preset"), py::arg("scenario"), py::arg("n_obs"),
           py::arg("map_json"), py::arg("config_json"), py::arg("seed"), py::arg("threads"))
      .def_property_readonly("num_envs", &VectorEnvCore::num_envs)
      .def(
          "reset",
          [](VectorEnvCore& v,
             std::optional<py::array_t<uint64_t, py::array::c_style | py::array::forcecast>> seeds,
             int stage) {
            const int n = v.num_envs();
            if (seeds && seeds->size() != n)
              throw py::value_error("seed: give one seed or num_envs of them");
            py::array_t<float> obs({n, engine::kObsDim});
            ThrowIfError(v.Reset(seeds ? seeds->data() : nullptr, stage, obs.mutable_data()));
            return obs;
          },
          py::arg("seeds") = py::none(), py::arg("stage") = 1)
      .def(
          "step",
          [](VectorEnvCore& v,
             const py::array_t<int64_t, py::array::c_style | py::array::forcecast>& actions) {
            const int n = v.num_envs();
            if (actions.ndim() != 1 || actions.size() != n)
              throw py::value_error("actions: must be " + std::to_string(n) + " integers");
            py::array_t<float> obs({n, engine::kObsDim});
            py::array_t<double> rewards(n);
            py::array_t<bool> terminated(n), truncated(n);
            py::array_t<int8_t> outcomes(n);
            engine::Status s;
            {
              float* o = obs.mutable_data();
              double* r = rewards.mutable_data();
              bool* te = terminated.mutable_data();
              bool* tr = truncated.mutable_data();
              int8_t* oc = outcomes.mutable_data();
              const int64_t* a = actions.data();
              py::gil_scoped_release release;
              s = v.Step(a, o, r, te, tr, oc);
            }
            RaiseStep(s);
            return py::make_tuple(obs, rewards, terminated, truncated, outcomes);
          },
          py::arg("actions"));
}

}  // namespace artiqn_py
