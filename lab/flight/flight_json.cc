#include "lab/flight/flight_json.h"

#include <cmath>

namespace flight {
namespace {

using nlohmann::json;

// Non-finite numbers become null: JSON has no NaN.
json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json Num(float v) { return Num(static_cast<double>(v)); }

template <class Seq>
json NumArray(const Seq& values) {
  json a = json::array();
  for (const auto v : values) a.push_back(Num(v));
  return a;
}

}  // namespace

json FrameJson(const FlightFrame& f) {
  const engine::Decision& d = f.decision;
  return {{"t", Num(f.t_s)},
          {"step", f.step},
          {"x", Num(f.state.x_m)},
          {"y", Num(f.state.y_m)},
          {"z", Num(f.state.z_m)},
          {"vx", Num(f.state.vx_mps)},
          {"vy", Num(f.state.vy_mps)},
          {"lasers", NumArray(f.lasers_m)},
          {"action", d.action},
          {"cmd_vx", Num(f.cmd_vx_mps)},
          {"cmd_vy", Num(f.cmd_vy_mps)},
          {"alpha", Num(d.alpha)},
          {"rtv", Num(d.rtv)},
          {"q", NumArray(d.q)},
          {"taus", NumArray(d.taus)},
          {"quantiles", NumArray(d.quantiles)},
          {"link",
           {{"connected", f.link.connected},
            {"quality", Num(f.link.quality)},
            {"battery_v", f.link.battery_v >= 0 ? Num(f.link.battery_v) : json(nullptr)}}},
          {"decide_ms", Num(f.decide_ms)}};
}

json TrajectoryStepJson(const FlightFrame& f) {
  return {{"t", Num(f.t_s)},
          {"x", Num(f.state.x_m)},
          {"y", Num(f.state.y_m)},
          {"vx", Num(f.state.vx_mps)},
          {"vy", Num(f.state.vy_mps)},
          {"lasers", NumArray(f.lasers_m)},
          {"action", f.decision.action},
          {"alpha", Num(f.decision.alpha)},
          {"rtv", Num(f.decision.rtv)},
          {"cmd_vx", Num(f.cmd_vx_mps)},
          {"cmd_vy", Num(f.cmd_vy_mps)},
          {"q", NumArray(f.decision.q)},
          {"taus", NumArray(f.decision.taus)},
          {"quantiles", NumArray(f.decision.quantiles)},
          {"link",
           {{"connected", f.link.connected},
            {"quality", Num(f.link.quality)},
            {"battery_v", f.link.battery_v >= 0 ? Num(f.link.battery_v) : json(nullptr)}}}};
}

json ResultJson(const FlightResult& r) {
  return {{"outcome", FlightOutcomeName(r.outcome)},
          {"final_state", FlightStateName(r.final_state)},
          {"reason", r.reason},
          {"steps", r.steps},
          {"flight_time_s", Num(r.flight_time_s)},
          {"safe_command_latency_ms",
           r.safe_command_latency_ms >= 0 ? Num(r.safe_command_latency_ms) : json(nullptr)}};
}

}  // namespace flight
