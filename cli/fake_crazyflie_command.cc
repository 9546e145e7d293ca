// artiqn fake-crazyflie --udp PORT [--scenario NAME] [--seed S] [--host H] [--battery-v V]
//   [--no-multiranger] [--no-flow]
// The CRTP emulator (hw/fake_crazyflie.h) as a process: a software-in-the-loop Crazyflie on a UDP
// port that a flight with "drone": "udp://HOST:PORT" connects to. The world is the flight's
// (same scenario and seed, flight/flight_config.h). Prints the URI on stdout once listening
// (port 0 = any free port) and runs until SIGINT/SIGTERM.
#include <iostream>
#include <memory>

#include <unistd.h>

#include "cli/commands.h"
#include "cli/stop_signal.h"
#include "hw/fake_crazyflie.h"
#include "lab/flight/flight_config.h"

namespace cli {
namespace {

struct FakeCrazyflieOptions {
  int port = 19850;  // cflib's SITL convention: 19850 + drone number
  std::string host = "127.0.0.1";
  std::string scenario = "representative";
  int64_t seed = 1;
  double battery_v = 4.1;
  bool no_multiranger = false, no_flow = false;
};

int RunFakeCrazyflie(const FakeCrazyflieOptions& o) {
  flight::FlightJobConfig fc;
  fc.scenario = o.scenario;
  fc.seed = static_cast<uint64_t>(o.seed);
  engine::StatusOr<engine::World> world = flight::FlightWorld(fc);
  if (!world.ok()) {
    std::cerr << "artiqn fake-crazyflie: --scenario: " << world.status().message() << "\n";
    return kExitBadInput;
  }
  hw::FakeCrazyflieConfig config;
  config.host = o.host;
  config.udp_port = o.port;
  config.battery_v = static_cast<float>(o.battery_v);
  config.multiranger_deck = !o.no_multiranger;
  config.flow_deck = !o.no_flow;
  hw::FakeCrazyflie fake(*world, config);
  InstallStopSignals();
  const engine::Status s = fake.Start();
  if (!s.ok()) {
    std::cerr << "artiqn fake-crazyflie: " << s.ToString() << "\n";
    return s.code() == engine::StatusCode::kInvalidArgument ? kExitBadInput : kExitFailure;
  }
  std::cerr << "artiqn fake-crazyflie: emulating a Crazyflie on " << fake.uri() << " in '"
            << o.scenario << "' (start " << world->start.x << ", " << world->start.y << "; goal "
            << world->goal.x << ", " << world->goal.y << "); Ctrl-C stops\n";
  std::cout << fake.uri() << std::endl;
  while (!StopRequested()) usleep(100 * 1000);
  fake.Stop();
  std::cerr << "artiqn fake-crazyflie: stopped\n";
  return kExitOk;
}

}  // namespace

void AddFakeCrazyflieCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<FakeCrazyflieOptions>();
  CLI::App* cmd = app->add_subcommand(
      "fake-crazyflie", "Emulate a Crazyflie (CRTP over UDP) flying in a scenario's world");
  cmd->add_option("--udp", o->port, "UDP port to listen on (0 = any free port)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--host", o->host, "IPv4 address to bind");
  cmd->add_option("--scenario", o->scenario,
                  "representative, ushape, training, room1, room2 or room3")
      ->check(CLI::IsMember({"representative", "ushape", "training", "room1", "room2", "room3"}));
  cmd->add_option("--seed", o->seed, "seed of the training world")->check(CLI::NonNegativeNumber);
  cmd->add_option("--battery-v", o->battery_v, "reported battery voltage")
      ->check(CLI::Range(0.0, 5.0));
  cmd->add_flag("--no-multiranger", o->no_multiranger, "report the Multi-ranger deck absent");
  cmd->add_flag("--no-flow", o->no_flow, "report the Flow deck absent");
  cmd->callback([o, exit_code] { *exit_code = RunFakeCrazyflie(*o); });
}

}  // namespace cli
