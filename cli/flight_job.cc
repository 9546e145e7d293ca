#include "cli/flight_job.h"

#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>

#include "cli/commands.h"
#include "engine/env/scenario.h"
#include "engine/rl/model.h"
#include "lab/flight/drone_factory.h"
#include "lab/flight/flight_config.h"
#include "lab/flight/flight_json.h"
#include "lab/flight/flight_session.h"
#include "server/jobs/job_protocol.h"

namespace cli {
namespace {

using nlohmann::json;
using server::job_protocol::EventType;
using server::job_protocol::EventTypeName;

// Streams the session's states and frames from its own thread. The control loop only queues;
// when the queue stays full (nobody reads our stdout) the controller is treated as lost.
class FlightStream : public flight::FlightObserver {
 public:
  static constexpr size_t kMaxQueued = 200;  // 20 s of frames at 10 Hz

  explicit FlightStream(std::function<void(const json&)> emit)
      : emit_(std::move(emit)), thread_([this] { Loop(); }) {}
  ~FlightStream() override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

  void OnState(flight::FlightState state, const std::string& reason) override {
    // Also on stderr (the job's log file): it outlives a dead server, for the post-mortem.
    std::fprintf(stderr, "artiqn flight: %s%s%s\n", flight::FlightStateName(state),
                 reason.empty() ? "" : ": ", reason.c_str());
    Push({{"type", EventTypeName(EventType::kFlightState)},
          {"state", flight::FlightStateName(state)},
          {"reason", reason}},
         /*droppable=*/false);
  }

  void OnFrame(const flight::FlightFrame& frame) override {
    json e = flight::FrameJson(frame);
    e["type"] = EventTypeName(EventType::kFrame);
    steps_.push_back(flight::TrajectoryStepJson(frame));  // control thread only
    Push(std::move(e), /*droppable=*/true);
  }

  bool reader_stalled() const { return stalled_; }
  json TakeSteps() { return std::move(steps_); }

 private:
  void Push(json event, bool droppable) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (droppable && queue_.size() >= kMaxQueued) {
        stalled_ = true;
        return;
      }
      queue_.push_back(std::move(event));
    }
    cv_.notify_one();
  }

  void Loop() {
    std::unique_lock<std::mutex> lock(mu_);
    for (;;) {
      cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stop_ and drained
      json e = std::move(queue_.front());
      queue_.pop_front();
      lock.unlock();
      emit_(e);
      lock.lock();
    }
  }

  std::function<void(const json&)> emit_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<json> queue_;
  bool stop_ = false;
  std::atomic<bool> stalled_{false};
  json steps_ = json::array();
  std::thread thread_;  // last: starts after the members it uses exist
};

// What a flight flies: its validated config, model and world. Every refusal names its field.
struct FlightPlan {
  flight::FlightJobConfig fc;
  std::unique_ptr<engine::Model> model;
  engine::World world;
};

engine::StatusOr<FlightPlan> ReadFlightPlan(const json& config) {
  const std::string p = "config.";
  if (!config.contains("model_path") || !config["model_path"].is_string()) {
    return engine::Status::InvalidArgument(p + "model_path", "is required (a string)");
  }
  json rest = config;
  rest.erase("model_path");
  engine::StatusOr<flight::FlightJobConfig> parsed = flight::ParseFlightJobConfig(rest, p);
  if (!parsed.ok()) return parsed.status();
  FlightPlan plan;
  plan.fc = *parsed;
  // A flight never starts without a validated model: LoadModel checks magic, sizes and CRC.
  engine::StatusOr<engine::Model> loaded = engine::LoadModel(config["model_path"]);
  if (!loaded.ok()) return engine::Status::InvalidArgument(p + "model", loaded.status().message());
  plan.model = std::make_unique<engine::Model>(std::move(loaded.value()));
  engine::StatusOr<engine::World> world = flight::FlightWorld(plan.fc);
  if (!world.ok()) return world.status();
  plan.world = *world;
  // The session and the simulated drone see the world the model was trained in.
  const engine::EnvConfig env = engine::TrainingEnvConfig(plan.model->info);
  plan.fc.session.goal_radius_m = env.goal_radius_m;
  plan.fc.session.laser_range_m = env.laser_range_m;
  plan.fc.sim.laser_range_m = env.laser_range_m;
  plan.fc.sim.drone_radius_m = env.drone_radius_m;
  return plan;
}

engine::PilotConfig FlightPilotConfig(const FlightPlan& plan) {
  const flight::FlightJobConfig& fc = plan.fc;
  engine::PilotConfig pc = engine::DefaultPilotConfig(plan.model->info);
  pc.v_max_mps = engine::TrainingEnvConfig(plan.model->info).v_max_mps;
  pc.with_rtv = true;
  pc.adaptive = fc.art;
  pc.alpha = fc.art ? 1.0f : fc.alpha;
  if (fc.eta >= 0) pc.ewaf.eta = fc.eta;
  // One decision is a small product: a second thread only adds the risk of waiting for a
  // descheduled helper (tens of ms on a busy machine), which the overrun check would punish.
  pc.threads = 1;
  return pc;
}

// The job's commands ({"op": ...}) become the session's; a closed command stream is a lost
// controller.
void ForwardCommands(CommandReader* commands, flight::FlightSession* session) {
  commands->set_handler(
      [session](const json& command) {
        flight::FlightOp op;
        if (!flight::ParseFlightOp(command["op"].get<std::string>(), &op)) return false;
        float value = 0.0f;
        if (command.contains("value") && command["value"].is_number()) {
          value = command["value"].get<float>();
        }
        session->Post(op, value);
        return true;
      },
      [session] { session->Post(flight::FlightOp::kControllerLost); });
}

// Turns a cancel (command or SIGTERM) into a landing and a stalled event reader into a lost
// controller, while the session flies.
class FlightSupervisor {
 public:
  FlightSupervisor(const StopFlag* stop, const FlightStream* stream, flight::FlightSession* session)
      : thread_([this, stop, stream, session] { Loop(stop, stream, session); }) {}
  ~FlightSupervisor() { Finish(); }
  void Finish() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
  }
  bool cancelled() const { return cancelled_; }

 private:
  void Loop(const StopFlag* stop, const FlightStream* stream, flight::FlightSession* session) {
    bool lost_posted = false;
    while (!done_) {
      if (!cancelled_ && stop != nullptr && stop->requested()) {
        cancelled_ = true;
        session->Post(flight::FlightOp::kLand);
      }
      if (!lost_posted && stream->reader_stalled()) {
        lost_posted = true;
        session->Post(flight::FlightOp::kControllerLost);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  std::atomic<bool> done_{false};
  std::atomic<bool> cancelled_{false};
  std::thread thread_;  // last: starts after the flags it reads exist
};

// The flight's last events (its trajectory, an error in a pilot's words, done) and exit code.
int ReportFlightEnd(const flight::FlightResult& result, bool cancelled, json steps,
                    const json& world_json, const FlightIo& io) {
  io.emit({{"type", EventTypeName(EventType::kTrajectory)},
           {"episode", 1},
           {"world", world_json},
           {"steps", std::move(steps)}});
  const bool ok = result.outcome == flight::FlightOutcome::kReached ||
                  result.outcome == flight::FlightOutcome::kLanded ||
                  result.outcome == flight::FlightOutcome::kTimeout;
  const char* status = cancelled ? "cancelled" : ok ? "succeeded" : "failed";
  std::fprintf(stderr, "artiqn flight: %s\n", flight::ResultJson(result).dump().c_str());
  json done_event = flight::ResultJson(result);
  done_event["type"] = EventTypeName(EventType::kDone);
  done_event["status"] = status;
  if (!ok && !cancelled) {
    // A collision or an abort is how the flight ended, not a fault of the program: say so in the
    // words a pilot would use (the server shows this message as the run's error).
    const std::string message =
        (result.outcome == flight::FlightOutcome::kCollision ? "the flight ended in a collision: "
                                                             : "the flight was aborted: ") +
        result.reason;
    io.emit({{"type", EventTypeName(EventType::kError)}, {"message", message}, {"field", ""}});
    std::fprintf(stderr, "artiqn flight: %s\n", message.c_str());
  }
  io.emit(done_event);
  return cancelled ? kExitCancelled : ok ? kExitOk : kExitFailure;
}

}  // namespace

int RunFlight(const json& config, const FlightIo& io) {
  // A dead server closes our stdout: writes must fail (and be ignored), not kill a flying job.
  std::signal(SIGPIPE, SIG_IGN);
  engine::StatusOr<FlightPlan> plan = ReadFlightPlan(config);
  if (!plan.ok()) {
    io.report_error(plan.status());
    return kExitBadInput;
  }
  const flight::FlightJobConfig& fc = plan->fc;
  const engine::Model& model = *plan->model;
  const engine::PilotConfig pc = FlightPilotConfig(*plan);
  engine::Pilot pilot = model.info.algo == engine::Algo::kIqn ? engine::Pilot(&model.iqn, pc)
                                                              : engine::Pilot(&model.dqn, pc);
  pilot.ResetEpisode();
  engine::Rng policy_rng(fc.seed ^ 0x9117u);
  flight::Policy policy = [&pilot,
                           &policy_rng](const engine::Observation& obs) -> const engine::Decision& {
    return pilot.Decide(obs, &policy_rng);
  };
  engine::StatusOr<std::unique_ptr<hw::Drone>> drone =
      flight::OpenDrone(fc.drone, plan->world, fc.sim);
  if (!drone.ok()) {
    io.report_error(engine::Status::InvalidArgument("config.drone", drone.status().message()));
    return kExitBadInput;
  }

  const json world_json = json::parse(engine::WorldToJson(plan->world));
  json world_event = world_json;
  world_event["type"] = EventTypeName(EventType::kWorld);
  world_event["scenario"] = fc.scenario;
  io.emit(world_event);

  auto stream = std::make_unique<FlightStream>(io.emit);
  flight::FlightSession session(drone->get(), policy, &pilot, plan->world, fc.session,
                                stream.get());
  if (io.commands) ForwardCommands(io.commands, &session);
  FlightSupervisor supervisor(io.stop, stream.get(), &session);
  const flight::FlightResult result = session.Run();
  supervisor.Finish();
  if (io.commands) io.commands->set_handler(nullptr, nullptr);
  drone.value()->Disconnect();

  json steps = stream->TakeSteps();
  stream.reset();  // every frame is out before the trajectory and the end
  return ReportFlightEnd(result, supervisor.cancelled(), std::move(steps), world_json, io);
}

int RunFlightJob(const json& config, EventWriter* out, StopFlag* stop, CommandReader* commands) {
  FlightIo io;
  io.emit = [out](const json& e) { out->Write(e); };
  io.report_error = [out](const engine::Status& s) { ReportError(out, s); };
  io.commands = commands;
  io.stop = stop;
  return RunFlight(config, io);
}

}  // namespace cli
