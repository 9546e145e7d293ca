// artiqn fly --model MODEL [--drone sim|udp://..|radio://..] [--scenario NAME [--data DIR]]
//   [--no-art]
//   [--alpha A] [--eta E] [--time-scale S] [--max-steps N] [--seed S] [--events FILE|-] [--json]
// One live flight without the server (the same code as a server flight job). Ctrl-C lands.
// --scenario takes a built-in world or a scenario saved in the server's library (--data / --db).
// A progress line on a terminal; --events writes every event as a JSON line; --json prints the
// result object ({outcome, final_state, reason, steps, flight_time_s, ...}) at the end.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>

#include "cli/commands.h"
#include "cli/flight_job.h"
#include "cli/progress.h"
#include "cli/scenario_library.h"
#include "cli/stop_signal.h"
#include "lab/flight/flight_config.h"

namespace cli {
namespace {

using nlohmann::json;
using server::job_protocol::EventType;
using server::job_protocol::ParseEventType;

struct FlyOptions {
  std::string model, drone = "sim", scenario = "representative", events;
  bool no_art = false, json_out = false;
  double alpha = -1, eta = -1, time_scale = 1.0;
  int64_t max_steps = 0, seed = 1;
  LibraryLocation library;
};

int Fly(const FlyOptions& o) {
  InstallStopSignals();
  json config = {{"model_path", o.model}, {"drone", o.drone}, {"scenario", o.scenario},
                 {"art", !o.no_art},      {"seed", o.seed},   {"time_scale", o.time_scale}};
  if (o.alpha >= 0) config["alpha"] = o.alpha;
  if (o.eta >= 0) config["eta"] = o.eta;
  if (o.max_steps > 0) config["max_steps"] = o.max_steps;
  if (!flight::IsFlightScenarioName(o.scenario)) {
    engine::StatusOr<std::string> map = LoadSavedMap(o.library, o.scenario);
    if (!map.ok()) {
      std::cerr << "artiqn fly: --scenario: " << map.status().ToString() << "\n";
      return kExitBadInput;
    }
    config["scenario"] = "map";
    config["map"] = json::parse(*map);
  }

  std::unique_ptr<std::ofstream> events_file;
  if (!o.events.empty() && o.events != "-") {
    events_file = std::make_unique<std::ofstream>(o.events, std::ios::trunc);
    if (!*events_file) {
      std::cerr << "artiqn fly: --events: cannot open " << o.events << "\n";
      return kExitBadInput;
    }
  }
  std::ostream* events = events_file ? events_file.get() : o.events == "-" ? &std::cout : nullptr;
  ProgressLine progress(StderrIsTerminal() && o.events != "-");
  std::mutex mu;
  json result;
  StopFlag stop;
  FlightIo io;
  io.stop = &stop;
  io.report_error = [](const engine::Status& s) {
    std::cerr << "artiqn fly: " << s.ToString() << "\n";
  };
  io.emit = [&](const json& e) {
    std::lock_guard<std::mutex> lock(mu);
    if (events) *events << e.dump(-1, ' ', false, json::error_handler_t::replace) << "\n";
    const EventType type = ParseEventType(e.value("type", ""));
    if (type == EventType::kFrame) {
      auto num = [&e](const char* key) {
        return e.contains(key) && e[key].is_number() ? e[key].get<double>() : std::nan("");
      };
      char line[160];
      std::snprintf(line, sizeof(line),
                    "step %4d  t %5.1fs  x %+5.2f y %+5.2f  alpha %.2f  rtv %.3f",
                    e.value("step", 0), num("t"), num("x"), num("y"), num("alpha"), num("rtv"));
      progress.Show(line);
    } else if (type == EventType::kFlightState && !o.json_out) {
      progress.Finish();
      const std::string reason = e.value("reason", "");
      std::cerr << "flight: " << e.value("state", "") << (reason.empty() ? "" : " (" + reason + ")")
                << "\n";
    } else if (type == EventType::kDone) {
      result = e;
    }
  };
  const int code = RunFlight(config, io);
  progress.Finish();
  if (events_file) events_file->flush();
  if (o.json_out && !result.is_null()) {
    result.erase("type");
    std::cout << result.dump(2) << std::endl;
  } else if (!result.is_null()) {
    std::cerr << "outcome: " << result.value("outcome", "") << " after " << result.value("steps", 0)
              << " steps\n";
  }
  return code;
}

}  // namespace

void AddFlyCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<FlyOptions>();
  CLI::App* cmd = app->add_subcommand("fly", "Fly a trained policy live (simulator or Crazyflie)");
  cmd->add_option("--model", o->model, "model file")->required();
  cmd->add_option("--drone", o->drone, "sim, udp://HOST:PORT or radio://0/80/2M/E7E7E7E7E7");
  cmd->add_option("--scenario", o->scenario,
                  "representative, ushape, training, room1, room2, room3 or a saved scenario");
  AddLibraryOptions(cmd, &o->library);
  cmd->add_flag("--no-art", o->no_art, "fly at a fixed alpha instead of adapting it");
  cmd->add_option("--alpha", o->alpha, "the fixed CVaR alpha (with --no-art)")
      ->check(CLI::Range(0.01, 1.0));
  cmd->add_option("--eta", o->eta, "EWAF step size")->check(CLI::Range(0.0, 100.0));
  cmd->add_option("--time-scale", o->time_scale, "simulation speed-up (sim only)")
      ->check(CLI::Range(0.1, 20.0));
  cmd->add_option("--max-steps", o->max_steps, "land after this many steps")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", o->seed, "seed of the simulator and the policy")
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 53));
  cmd->add_option("--events", o->events, "write every event as a JSON line (- = stdout)");
  cmd->add_flag("--json", o->json_out, "print the result as JSON");
  cmd->callback([o, exit_code] { *exit_code = Fly(*o); });
}

}  // namespace cli
