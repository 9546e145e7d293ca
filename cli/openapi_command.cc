// artiqn openapi: prints the API's OpenAPI document, with the job configs' limits as served, for
// clients and tests that want it without a running server.
#include <iostream>

#include "cli/commands.h"
#include "server/api/openapi_doc.h"

namespace cli {

void AddOpenApiCommand(CLI::App* app, int* exit_code) {
  CLI::App* cmd = app->add_subcommand(
      "openapi", "Print the REST API's OpenAPI document (the limits every job config is held to)");
  cmd->callback([exit_code] {
    std::cout << server::OpenApiJson() << "\n";
    *exit_code = kExitOk;
  });
}

}  // namespace cli
