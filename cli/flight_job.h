// The flight job of `artiqn run-job` (kind "flight"): loads the model, opens the drone, flies one
// FlightSession and streams it. Events: {"type":"world", ...map}, {"type":"flight_state",
// "state","reason"}, {"type":"frame", ...FrameJson} per tick, then {"type":"trajectory",
// "episode":1,"world","steps"} and {"type":"done","status",...ResultJson}.
// Commands on stdin: land, estop, set_alpha, set_eta, resume_art, keepalive; cancel (or SIGTERM)
// lands; stdin EOF (the server is gone) lands. Frames leave through a bounded queue so a stalled
// reader never stalls the control loop; a reader that stays stalled counts as a lost controller.
#pragma once

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/job_io.h"

namespace cli {

// Where a flight's events go and where its commands come from.
struct FlightIo {
  std::function<void(const nlohmann::json&)> emit;  // thread-safe; called off the control loop
  std::function<void(const engine::Status&)> report_error;
  CommandReader* commands = nullptr;  // stdin commands; null for none (`artiqn fly`)
  const StopFlag* stop = nullptr;     // a stop request lands the drone
};

// config: the API's flight config with "model_path" (a model file) in place of "model".
// Returns the process exit code (0 succeeded, 1 failed, 2 bad spec, 3 cancelled).
int RunFlight(const nlohmann::json& config, const FlightIo& io);

// The run-job flavour: events on the job's stream, commands from stdin.
int RunFlightJob(const nlohmann::json& config, EventWriter* out, StopFlag* stop,
                 CommandReader* commands);

}  // namespace cli
