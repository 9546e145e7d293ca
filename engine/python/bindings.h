// The Python module `artiqn._core`: the C++ environment, its vectorised form, the pilot and the
// evaluation suite, bound with pybind11. The Gymnasium-facing classes are thin Python wrappers
// in artiqn/ (env.py, vector.py); everything that runs per step runs here.
#pragma once

#include <string>

#include <pybind11/pybind11.h>

#include "engine/status.h"

namespace artiqn_py {

namespace py = pybind11;

// Raises ValueError with the status's text ("invalid_argument: env.dt_s: must be > 0") unless ok.
void ThrowIfError(const engine::Status& status);
// A JSON document (nlohmann's dump) as Python objects, through Python's own json module.
py::object FromJson(const std::string& json_text);

void BindEnv(py::module_& m);    // env_binding.cc: EnvCore, VectorEnvCore
void BindPilot(py::module_& m);  // pilot_binding.cc: PilotCore, model_info, table2

}  // namespace artiqn_py
