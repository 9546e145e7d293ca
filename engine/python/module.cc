#include <pybind11/pybind11.h>

#include "bindings.h"
#include "engine/rng.h"
#include "engine/version.h"

namespace artiqn_py {

void ThrowIfError(const engine::Status& status) {
  if (!status.ok()) throw py::value_error(status.ToString());
}

py::object FromJson(const std::string& json_text) {
  return py::module_::import("json").attr("loads")(json_text);
}

}  // namespace artiqn_py

PYBIND11_MODULE(_core, m) {
  m.doc() = "ART-IQN's C++ engine: navigation environment, pilot, Table II evaluation";
  m.attr("build_revision") = engine::BuildRevision();
  m.def(
      "eval_world_seed",
      [](uint64_t suite_seed, int n_obs, int episode) {
        if (n_obs < 0 || episode < 0) throw pybind11::value_error("n_obs, episode: must be >= 0");
        return engine::DeriveSeed(suite_seed, static_cast<uint64_t>(n_obs),
                                  static_cast<uint64_t>(episode));
      },
      pybind11::arg("suite_seed"), pybind11::arg("n_obs"), pybind11::arg("episode"),
      "The world seed of Table II episode `episode` at `n_obs` of suite `suite_seed`: "
      "NavEnv.reset(seed=...) with it makes that episode's world and laser noise");
  artiqn_py::BindEnv(m);
  artiqn_py::BindPilot(m);
}
