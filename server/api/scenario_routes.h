// The scenario library over HTTP (/api/v1/scenarios: list, create, read, rename or replace,
// delete, and a check that judges a map as saving would, for editors), and how a launch names a
// saved scenario: POST /api/v1/jobs with "config.scenario" set to a library name gets that
// scenario's map copied into its config, so the stored run stays reproducible whatever later
// happens to the library.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "engine/status.h"
#include "server/http/http_types.h"
#include "server/store/scenario_store.h"

namespace server {

class ServerApp;

std::vector<Route> ScenarioRoutes(ServerApp* app);

// For a job body {"kind", "config"}: a flight's config.scenario that is not a built-in, or an
// evaluation's config.scenario (a library name, or representative / ushape / room1..3), becomes
// the map it names: config.map set, plus config.scenario "map" and config.scenario_name for a
// flight. Other bodies are left as they are. InvalidArgument naming config.scenario for an
// unknown name, config.map when both are given.
engine::Status ResolveScenarioName(ScenarioStore* scenarios, nlohmann::json* body);

}  // namespace server
