#include "bench/flight_bench.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "engine/nn/iqn_net.h"
#include "engine/nn/tensor.h"
#include "engine/rl/pilot.h"
#include "hw/sim_drone.h"
#include "lab/flight/flight_session.h"

namespace bench {

using flight::FlightConfig;
using flight::FlightFrame;
using flight::FlightObserver;
using flight::FlightOutcome;
using flight::FlightResult;
using flight::FlightSession;
using flight::FlightState;
using flight::Policy;

namespace {

double WallNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

class TickClock : public FlightObserver {
 public:
  void OnState(FlightState, const std::string&) override {}
  void OnFrame(const FlightFrame& frame) override {
    ticks_wall_s.push_back(WallNow());
    decide_ms.push_back(frame.decide_ms);
  }
  std::vector<double> ticks_wall_s;
  std::vector<float> decide_ms;
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

struct LoopFigures {
  double p50 = 0, p99 = 0, max = 0, decide_p99 = 0;
  bool tripped = false;
};

LoopFigures FlyOnce(const engine::IqnNet& net, int ticks) {
  engine::World world;
  world.arena_half_width_m = 50.0f;  // nothing to hit: only the timing matters
  world.start = {0.0f, 0.0f};
  world.goal = {0.0f, 45.0f};
  world.BuildSegments();
  hw::SimDroneConfig sim;
  hw::SimDrone drone(world, sim);
  engine::PilotConfig pc;
  pc.adaptive = true;
  pc.threads = 1;  // as in a flight job
  engine::Pilot pilot(&net, pc);
  engine::Rng rng(1);
  FlightConfig config;
  config.takeoff_s = 0.2f;
  config.land_s = 0.2f;
  config.laser_range_m = 4.0f;
  config.limits.max_steps = ticks;
  TickClock clock;
  Policy policy = [&](const engine::Observation& obs) -> const engine::Decision& {
    engine::Observation o = obs;
    o[1] = std::min(o[1], 3.0f);  // keep the untrained net in its input range
    return pilot.Decide(o, &rng);
  };
  FlightSession session(&drone, policy, &pilot, world, config, &clock);
  const FlightResult result = session.Run();
  LoopFigures f;
  f.tripped = result.outcome != FlightOutcome::kTimeout;
  std::vector<double> jitter_ms, decide;
  for (size_t i = 1; i < clock.ticks_wall_s.size(); ++i)
    jitter_ms.push_back(
        std::abs((clock.ticks_wall_s[i] - clock.ticks_wall_s[i - 1]) * 1e3 - 100.0));
  for (float d : clock.decide_ms) decide.push_back(static_cast<double>(d));
  f.p50 = Quantile(jitter_ms, 0.5);
  f.p99 = Quantile(jitter_ms, 0.99);
  f.max = jitter_ms.empty() ? 0.0 : *std::max_element(jitter_ms.begin(), jitter_ms.end());
  f.decide_p99 = Quantile(decide, 0.99);
  return f;
}

}  // namespace

nlohmann::json BenchFlightLoop(int ticks, int load_threads) {
  engine::NetSpec spec;  // the paper's size: the decision costs what it costs in a flight
  engine::IqnNet net(spec);
  engine::Rng init(5);
  net.Init(&init);
  const LoopFigures quiet = FlyOnce(net, ticks);

  std::atomic<bool> stop{false};
  std::vector<std::thread> load;
  load.reserve(static_cast<size_t>(std::max(0, load_threads)));
  for (int t = 0; t < load_threads; ++t) {
    load.emplace_back([&stop] {
      const engine::ScopedEigenThreads one(1);  // each load thread is one busy core
      Eigen::MatrixXf a = Eigen::MatrixXf::Random(256, 512), b = Eigen::MatrixXf::Random(512, 512);
      Eigen::MatrixXf c(256, 512);
      while (!stop) c.noalias() = a * b;
    });
  }
  const LoopFigures loaded = FlyOnce(net, ticks);
  stop = true;
  for (std::thread& t : load) t.join();

  return {{"flight_ticks", ticks},
          {"flight_load_threads", load_threads},
          {"flight_period_quiet_p50_jitter_ms", quiet.p50},
          {"flight_period_quiet_p99_jitter_ms", quiet.p99},
          {"flight_period_quiet_max_jitter_ms", quiet.max},
          {"flight_period_loaded_p50_jitter_ms", loaded.p50},
          {"flight_period_loaded_p99_jitter_ms", loaded.p99},
          {"flight_period_loaded_max_jitter_ms", loaded.max},
          {"flight_decide_quiet_p99_ms", quiet.decide_p99},
          {"flight_decide_loaded_p99_ms", loaded.decide_p99},
          {"flight_loaded_vs_quiet_p99", quiet.p99 > 0 ? loaded.p99 / quiet.p99 : 0.0},
          {"flight_safety_trips", (quiet.tripped ? 1 : 0) + (loaded.tripped ? 1 : 0)}};
}

}  // namespace bench
