// The OpenAPI document of /api/v1 (server/api/openapi.json, embedded at build time so the binary
// serves it wherever it runs).
#pragma once

namespace server {
const char* OpenApiDocument();
}  // namespace server
