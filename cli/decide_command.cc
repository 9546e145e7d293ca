// artiqn decide: the Pilot's decision for one observation (action, CVaR means, RTV, quantiles).
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.h"
#include "engine/rl/model.h"
#include "engine/rl/pilot.h"
#include "lab/json/json_out.h"

namespace cli {
namespace {

struct DecideOptions {
  std::string model;
  std::string obs;
  double alpha = 1.0;
  int64_t seed = 0;
  bool json = false;
};

int RunDecide(const DecideOptions& o) {
  engine::Observation obs{};
  std::stringstream ss(o.obs);
  std::string item;
  size_t n = 0;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const float v = std::strtof(item.c_str(), &end);
    if (n >= obs.size() || item.empty() || *end != '\0' || !std::isfinite(v)) {
      std::cerr << "artiqn decide: --obs: must be 7 finite numbers px,py,dg,r0,r1,r2,r3\n";
      return kExitBadInput;
    }
    obs[n++] = v;
  }
  if (n != obs.size()) {
    std::cerr << "artiqn decide: --obs: must be 7 numbers px,py,dg,r0,r1,r2,r3 (got " << n << ")\n";
    return kExitBadInput;
  }
  engine::StatusOr<engine::Model> model = engine::LoadModel(o.model);
  if (!model.ok()) {
    std::cerr << "artiqn decide: --model: " << model.status().message() << "\n";
    return kExitBadInput;
  }
  engine::PilotConfig pc = engine::DefaultPilotConfig(model->info);
  pc.alpha = static_cast<float>(o.alpha);
  engine::Pilot pilot = model->info.algo == engine::Algo::kIqn ? engine::Pilot(&model->iqn, pc)
                                                               : engine::Pilot(&model->dqn, pc);
  engine::Rng rng(static_cast<uint64_t>(o.seed));
  const engine::Decision& d = pilot.Decide(obs, &rng);
  if (o.json) {
    std::cout << json_out::DecisionJson(d).dump() << "\n";
  } else {
    std::cout << "action " << d.action << " velocity (" << d.velocity_mps.x << ", "
              << d.velocity_mps.y << ") m/s, alpha " << d.alpha << ", rtv " << d.rtv << "\n";
  }
  return d.finite ? kExitOk : kExitFailure;
}

}  // namespace

void AddDecideCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<DecideOptions>();
  CLI::App* cmd = app->add_subcommand("decide", "The pilot's decision for one observation");
  cmd->add_option("--model", o->model, "model file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--obs", o->obs, "px,py,dg,r0,r1,r2,r3")->required();
  cmd->add_option("--alpha", o->alpha, "CVaR alpha in (0, 1]")->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--seed", o->seed, "seed of the CVaR tau samples")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->callback([o, exit_code] { *exit_code = RunDecide(*o); });
}

}  // namespace cli
