// The OpenAPI document of /api/v1: server/api/openapi.json (embedded at build time, so the binary
// serves it wherever it runs) with the job configs' schemas filled in from the readers' own limit
// tables (JobConfigSchemas), so the published limits are the enforced ones.
#pragma once

#include <string>

namespace server {

const char* OpenApiDocument();  // the embedded file as written
std::string OpenApiJson();      // the served document

}  // namespace server
