// JSON shapes of a flight on the wire: the WebSocket/stored `frame` event data, the compact
// per-step record of the replay trajectory, and the session result.
#pragma once

#include <nlohmann/json.hpp>

#include "lab/flight/flight_session.h"

namespace flight {

// {t, step, x, y, z, vx, vy, lasers[4], action, cmd_vx, cmd_vy, alpha, rtv, q[12], taus[n],
//  quantiles[12 * n] (row-major by action), link {connected, quality, battery_v}, decide_ms}
nlohmann::json FrameJson(const FlightFrame& frame);
// {t, x, y, vx, vy, lasers, action, alpha, rtv, cmd_vx, cmd_vy, q, taus, quantiles, link}: what a
// replay scrubs through (the return distribution included).
nlohmann::json TrajectoryStepJson(const FlightFrame& frame);
// {outcome, final_state, reason, steps, flight_time_s, safe_command_latency_ms}
nlohmann::json ResultJson(const FlightResult& result);

}  // namespace flight
