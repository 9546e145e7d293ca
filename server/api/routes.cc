// The /api/v1 route table: parse -> call -> format, nothing else. Every resource has one path,
// and its routes one file (route_helpers.h lists them).
#include "server/api/route_helpers.h"
#include "server/api/scenario_routes.h"
#include "server/app/server_app.h"

namespace server {

std::vector<Route> ApiRoutes(ServerApp* app) {
  std::vector<Route> routes;
  for (std::vector<Route> (*part)(ServerApp*) :
       {&JobRoutes, &RemoteJobRoutes, &RunRoutes, &SweepRoutes, &SystemRoutes, &ScenarioRoutes}) {
    for (Route& r : part(app)) routes.push_back(std::move(r));
  }
  return routes;
}

}  // namespace server
