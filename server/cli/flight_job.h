// The flight job of `artiqn run-job` (kind "flight"): loads the model, opens the drone, flies one
// FlightSession and streams it. Events: {"type":"world", ...map}, {"type":"flight_state",
// "state","reason"}, {"type":"frame", ...FrameJson} per tick, then {"type":"trajectory",
// "episode":1,"world","steps"} and {"type":"done","status",...ResultJson}.
// Commands on stdin: land, estop, set_alpha, set_eta, resume_art, keepalive; cancel (or SIGTERM)
// lands; stdin EOF (the server is gone) lands. Frames leave through a bounded queue so a stalled
// reader never stalls the control loop; a reader that stays stalled counts as a lost controller.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "cli/job_io.h"

namespace cli {

// config: the API's flight config with "model_path" (a model file) in place of "model".
// Returns the process exit code (0 succeeded, 1 failed, 2 bad spec, 3 cancelled).
int RunFlightJob(const nlohmann::json& config, const std::string& out_dir, EventWriter* out,
                 StopFlag* stop, CommandReader* commands);

}  // namespace cli
