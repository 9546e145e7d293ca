#include <nlohmann/json.hpp>

#include "server/api/job_spec.h"
#include "server/api/openapi_doc.h"
#include "server/jobs/job_protocol.h"

namespace server {

std::string OpenApiJson() {
  static const std::string kServed = [] {
    nlohmann::json doc = nlohmann::json::parse(OpenApiDocument());
    nlohmann::json& schemas = doc["components"]["schemas"];
    schemas.update(JobConfigSchemas());
    nlohmann::json& request = schemas["JobRequest"]["properties"];
    request["kind"]["enum"] = job_protocol::kJobKinds;
    request["name"]["maxLength"] = kMaxJobNameChars;
    request["config"]["oneOf"] = {{{"$ref", "#/components/schemas/TrainConfig"}},
                                  {{"$ref", "#/components/schemas/EvalConfig"}},
                                  {{"$ref", "#/components/schemas/FlightConfig"}}};
    return doc.dump();
  }();
  return kServed;
}

}  // namespace server
