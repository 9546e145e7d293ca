// artiqn model-info MODEL: a model file's header (algo, net, preset, seed, frames, wall time,
// training config, tuned EWAF setting) as JSON, after the file's checks pass.
#include <iostream>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "engine/rl/model.h"

namespace cli {

void AddModelInfoCommand(CLI::App* app, int* exit_code) {
  auto model = std::make_shared<std::string>();
  CLI::App* cmd = app->add_subcommand("model-info", "Print a model file's header as JSON");
  cmd->add_option("model", *model, "model file")->required();
  cmd->callback([model, exit_code] {
    engine::StatusOr<engine::Model> m = engine::LoadModel(*model);
    if (!m.ok()) {
      std::cerr << "artiqn model-info: " << m.status().ToString() << "\n";
      *exit_code = kExitBadInput;
      return;
    }
    std::cout << engine::ModelHeaderJson(m->info, 2) << "\n";
    *exit_code = kExitOk;
  });
}

}  // namespace cli
