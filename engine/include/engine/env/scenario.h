// Scenarios: how the World of an episode is made. Every generator is a pure function of its
// arguments and the Rng it is handed, so the same seed gives the same world.
#pragma once

#include <string>
#include <vector>

#include "engine/env/env_config.h"
#include "engine/env/world.h"
#include "engine/rng.h"
#include "engine/status.h"

namespace engine {

enum class ScenarioKind {
  kTraining = 0,        // curriculum stage 1 or 2, random obstacle count
  kEval = 1,            // fixed n_obs, fixed start (kept clear unless eval_start_clear is off)
  kRepresentative = 2,  // the reference's fixed 11-obstacle layout, start (0,-3), goal (0,3)
  kUShape = 3,          // a U-shaped trap opening towards the start, goal behind it
  kMap = 4,             // loaded from JSON (see ParseMapJson)
  kRoom = 5,            // one of three fixed 10 x 10 m cluttered rooms (`room` 1..3)
};

struct ScenarioSpec {
  ScenarioKind kind = ScenarioKind::kTraining;
  int stage = 1;  // kTraining: 1 or 2
  // kTraining: >= 0 draws the start on the far-start band at this level in [0, 1] (0 near the
  // goal, 1 the evaluation start; see FarStartPoint) and keeps the obstacles clear of it. < 0:
  // env.train_start decides.
  float start_level = -1.0f;
  int n_obs = 6;         // kEval
  std::string map_json;  // kMap: the map document itself
  int room = 1;          // kRoom: 1, 2 or 3
};

// Builds the world of one episode. InvalidArgument for a bad spec or map.
StatusOr<World> MakeWorld(const EnvConfig& config, const ScenarioSpec& spec, Rng* rng);

// Random training/eval worlds (the two kinds above), exposed for tests.
World MakeRandomWorld(const EnvConfig& config, int n_obs, bool training_start, Rng* rng,
                      float start_level = -1.0f);
// The far-start band at `depth` in [0, 1]: from 1 m below the goal box (depth 0) straight down to
// the evaluation start (depth 1), with x spread by `spread` in [-1, 1] over +-2 m at depth 0,
// narrowing to the evaluation start's x at depth 1.
Vec2 FarStartPoint(const EnvConfig& config, float depth, float spread);
World MakeRepresentativeWorld(const EnvConfig& config);
// The fixed worlds by the names jobs and the CLI give them: "representative", "ushape",
// "room1".."room3". NotFound for any other name.
StatusOr<World> NamedFixedWorld(const std::string& name, const EnvConfig& config);
std::vector<std::string> FixedWorldNames();  // the names NamedFixedWorld knows
World MakeUShapeWorld(const EnvConfig& config);
// Three 10 x 10 m rooms furnished like the paper's real test rooms (boxes, a slanted shelf, an
// L-shaped counter), start (0, -3) and goal (0, 3) as in its real flights. InvalidArgument for
// a room other than 1..3.
StatusOr<World> MakeRoomWorld(int room);

// Map JSON: {"arena_half_width_m": 4, "start": [x, y], "goal": [x, y], "obstacles": [
//   {"type": "rect", "center": [x, y], "size": [w, h]},
//   {"type": "rotated_rect", "center": [x, y], "size": [w, h], "angle_deg": 30},
//   {"type": "polyline", "points": [[x, y], ...], "closed": false}]}
// arena_half_width_m (default 4) and a polyline's "closed" (default false) are optional, all else
// is required. Unknown keys, wrong types, non-finite numbers, sizes <= 0 and points outside the
// arena are InvalidArgument naming the field (e.g. "obstacles[2].size"). WorldToJson writes
// every obstacle as a polyline, so parsing its output reproduces the segments exactly.
StatusOr<World> ParseMapJson(const std::string& json_text);
// A drawn map is flyable: the start lies outside every obstacle and at least
// config.start_clearance_m from any outline or wall (as the engine keeps its own fixed starts),
// the goal outside every obstacle and at least goal_radius_m + drone_radius_m from any, and the
// two further apart than that. InvalidArgument naming "start" or "goal" and the reason.
Status CheckMapFlyable(const World& world, const EnvConfig& config);
std::string WorldToJson(const World& world);

}  // namespace engine
