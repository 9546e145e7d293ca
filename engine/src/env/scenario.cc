#include "engine/env/scenario.h"

#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

namespace engine {
namespace {

// Goal boxes. kBox's comes from the EnvConfig (the reference's by default); kDistance's box is
// where the goal is drawn from by rejection until its distance to the fixed start is in
// [goal_dist_min_m, goal_dist_max_m]. Both lie above y = 2 m while random obstacles end below y
// = 1.5 + 0.8 / 2 = 1.9 m, so with the EnvConfig obstacle ranges no obstacle ever covers the goal
// (as in the reference).
constexpr float kDistanceGoalXMin_m = -3.0f, kDistanceGoalXMax_m = 3.0f;
constexpr float kDistanceGoalYMin_m = 2.0f, kDistanceGoalYMax_m = 3.5f;

// The reference's random training start box (StartRule::kRandomClear).
constexpr float kRandomStartXMin_m = -2.0f, kRandomStartXMax_m = 2.0f;
constexpr float kRandomStartYMin_m = -3.5f, kRandomStartYMax_m = 3.5f;

// Bounds on rejection sampling, so a config that makes a rule unsatisfiable still terminates.
// With the presets these are practically never reached (see the fallbacks below).
constexpr int kGoalAttempts = 10000;
constexpr int kObstacleAttempts = 1000;
constexpr int kStartAttempts = 1000;

// The fixed layouts (representative, U-shape) use the reference's start and goal.
constexpr Vec2 kLayoutStart{0.0f, -3.0f};
constexpr Vec2 kLayoutGoal{0.0f, 3.0f};

float Draw(Rng* rng, float lo, float hi) { return static_cast<float>(rng->Uniform(lo, hi)); }

float Distance(Vec2 a, Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }

// Even-odd rule; only closed outlines have an inside.
bool Inside(const Obstacle& o, Vec2 p) {
  if (!o.closed) return false;
  bool inside = false;
  const size_t n = o.points.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 a = o.points[i];
    const Vec2 b = o.points[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x)
      inside = !inside;
  }
  return inside;
}

// True when `o` covers `p` or its outline comes closer than `clearance_m` to it.
bool Crowds(const Obstacle& o, Vec2 p, float clearance_m) {
  if (Inside(o, p)) return true;
  std::vector<Segment> segments;
  AppendSegments(o, &segments);
  for (const Segment& s : segments)
    if (PointSegmentDistance(p, s) < clearance_m) return true;
  return false;
}

Vec2 DrawGoal(const EnvConfig& config, Rng* rng) {
  if (config.goal_rule == GoalRule::kBox)
    return {Draw(rng, config.goal_x_min_m, config.goal_x_max_m),
            Draw(rng, config.goal_y_min_m, config.goal_y_max_m)};
  // The paper's d_g ~ U[5, 7] is measured from the fixed start: the paper trains and evaluates
  // from a fixed start. (With StartRule::kRandomClear the drawn start differs, and so does d_g.)
  const Vec2 start{config.start_x_m, config.start_y_m};
  for (int attempt = 0; attempt < kGoalAttempts; ++attempt) {
    const Vec2 goal{Draw(rng, kDistanceGoalXMin_m, kDistanceGoalXMax_m),
                    Draw(rng, kDistanceGoalYMin_m, kDistanceGoalYMax_m)};
    const float d = Distance(goal, start);
    if (d >= config.goal_dist_min_m && d <= config.goal_dist_max_m) return goal;
  }
  // Unreachable with the presets; a custom start far from the box gets the goal straight above
  // it at the smallest allowed distance, kept inside the arena.
  const float limit = 0.9f * config.arena_half_width_m;
  return {config.start_x_m, std::fmin(config.start_y_m + config.goal_dist_min_m, limit)};
}

Obstacle DrawRandomRect(const EnvConfig& c, Rng* rng) {
  const float width_m = Draw(rng, c.obs_width_min_m, c.obs_width_max_m);
  const float height_m = Draw(rng, c.obs_height_min_m, c.obs_height_max_m);
  const float cx = Draw(rng, c.obs_cx_min_m, c.obs_cx_max_m);
  const float cy = Draw(rng, c.obs_cy_min_m, c.obs_cy_max_m);
  return MakeRect(cx, cy, width_m, height_m);
}

// Far-start band: level 0 starts this far below the lowest goal, at most this far to either
// side of the evaluation start's x.
constexpr float kFarStartNearGap_m = 1.0f;
constexpr float kFarStartHalfSpread_m = 2.0f;

}  // namespace

Vec2 FarStartPoint(const EnvConfig& config, float depth, float spread) {
  const float goal_low_y =
      config.goal_rule == GoalRule::kBox ? config.goal_y_min_m : kDistanceGoalYMin_m;
  const float near_y = goal_low_y - kFarStartNearGap_m;
  return {config.start_x_m + spread * kFarStartHalfSpread_m * (1.0f - depth),
          near_y + depth * (config.start_y_m - near_y)};
}

// Draw order: the fixed-start coin (only with train_fixed_start_share > 0), goal, then the
// obstacles (each redrawn while it crowds a fixed start that must be kept clear), then the start
// (kRandomClear only). An obstacle that still crowds the start after kObstacleAttempts draws is
// dropped, so such a world has fewer obstacles than asked (never seen with the presets: a rectangle
// is rejected with probability well below 1/2). A random start that finds no clear spot in
// kStartAttempts draws falls back to the fixed start. A far-start band start (start_level >= 0)
// is drawn after the goal and before the obstacles, which are then kept clear of it as of a fixed
// start: at depth 1 the world is drawn exactly as an evaluation world.
World MakeRandomWorld(const EnvConfig& config, int n_obs, bool training_start, Rng* rng,
                      float start_level) {
  World world;
  world.arena_half_width_m = config.arena_half_width_m;
  const bool band_start = training_start && start_level >= 0.0f;
  Vec2 fixed_start{config.start_x_m, config.start_y_m};
  bool random_start =
      training_start && !band_start && config.train_start == StartRule::kRandomClear;
  // Drawn first: whether the obstacles must keep the fixed start clear depends on it.
  if (random_start && config.train_fixed_start_share > 0.0f)
    random_start = rng->Uniform01f() >= config.train_fixed_start_share;
  // The reference never trains from a fixed start, so eval_start_clear (its evaluation quirk)
  // only applies to evaluation; a fixed training start is always kept clear.
  const bool keep_start_clear = training_start ? !random_start : config.eval_start_clear;

  world.goal = DrawGoal(config, rng);
  if (band_start) {
    // Half of the starts at the band's frontier, the rest anywhere between it and the goal, so
    // the near starts already learnt keep being flown.
    const float level = std::fmin(start_level, 1.0f);
    const float depth = rng->Uniform01f() < 0.5f ? level : level * rng->Uniform01f();
    const float spread = 2.0f * rng->Uniform01f() - 1.0f;
    fixed_start = FarStartPoint(config, depth, spread);
  }
  world.obstacles.reserve(static_cast<size_t>(n_obs > 0 ? n_obs : 0));
  for (int i = 0; i < n_obs; ++i) {
    for (int attempt = 0; attempt < kObstacleAttempts; ++attempt) {
      Obstacle o = DrawRandomRect(config, rng);
      if (keep_start_clear && Crowds(o, fixed_start, config.start_clearance_m)) continue;
      world.obstacles.push_back(std::move(o));
      break;
    }
  }
  world.BuildSegments();

  world.start = fixed_start;
  if (random_start) {
    for (int attempt = 0; attempt < kStartAttempts; ++attempt) {
      const Vec2 s{Draw(rng, kRandomStartXMin_m, kRandomStartXMax_m),
                   Draw(rng, kRandomStartYMin_m, kRandomStartYMax_m)};
      if (ClearanceAt(world, s) < config.start_clearance_m) continue;
      bool inside = false;
      for (const Obstacle& o : world.obstacles) inside = inside || Inside(o, s);
      if (inside) continue;
      world.start = s;
      break;
    }
  }
  return world;
}

World MakeRepresentativeWorld(const EnvConfig& config) {
  // The reference's fixed layout: centre x, centre y, width, height (m).
  static constexpr float kLayout[][4] = {
      {-1.91f, -1.13f, 0.5f, 0.38f}, {-2.77f, -0.22f, 0.95f, 0.42f}, {2.64f, -1.17f, 0.98f, 0.51f},
      {3.31f, -0.41f, 0.86f, 0.38f}, {0.11f, 0.09f, 0.6f, 0.59f},    {2.1f, -2.78f, 0.4f, 0.45f},
      {-0.8f, -2.0f, 0.8f, 0.8f},    {-1.8f, 2.0f, 0.5f, 0.8f},      {2.5f, 1.0f, 0.5f, 0.38f},
      {1.0f, -1.0f, 0.25f, 0.7f},    {-1.7f, 1.2f, 1.4f, 0.2f}};
  World world;
  world.arena_half_width_m = config.arena_half_width_m;
  for (const auto& r : kLayout) world.obstacles.push_back(MakeRect(r[0], r[1], r[2], r[3]));
  world.start = kLayoutStart;
  world.goal = kLayoutGoal;
  world.BuildSegments();
  return world;
}

World MakeUShapeWorld(const EnvConfig& config) {
  // A cup 2.4 m wide and 1.5 m deep centred between start and goal, open towards the start: a
  // policy that flies straight at the goal enters it and must back out to get around.
  constexpr float kHalfWidth_m = 1.2f;
  constexpr float kHalfDepth_m = 0.75f;
  const float cx = 0.5f * (kLayoutStart.x + kLayoutGoal.x);
  const float cy = 0.5f * (kLayoutStart.y + kLayoutGoal.y);
  World world;
  world.arena_half_width_m = config.arena_half_width_m;
  world.obstacles.push_back(MakePolyline({{cx - kHalfWidth_m, cy - kHalfDepth_m},
                                          {cx - kHalfWidth_m, cy + kHalfDepth_m},
                                          {cx + kHalfWidth_m, cy + kHalfDepth_m},
                                          {cx + kHalfWidth_m, cy - kHalfDepth_m}},
                                         false));
  world.start = kLayoutStart;
  world.goal = kLayoutGoal;
  world.BuildSegments();
  return world;
}

StatusOr<World> MakeWorld(const EnvConfig& config, const ScenarioSpec& spec, Rng* rng) {
  ENGINE_RETURN_IF_ERROR(config.Validate());
  switch (spec.kind) {
    case ScenarioKind::kTraining: {
      int n_obs = 0;
      if (spec.stage == 1) {
        n_obs = static_cast<int>(rng->UniformInt(0, config.stage1_max_obs));
      } else if (spec.stage == 2) {
        n_obs = static_cast<int>(rng->UniformInt(config.stage2_min_obs, config.stage2_max_obs));
      } else {
        return Status::InvalidArgument("stage", "must be 1 or 2");
      }
      return MakeRandomWorld(config, n_obs, /*training_start=*/true, rng, spec.start_level);
    }
    case ScenarioKind::kEval:
      if (spec.n_obs < 0 || spec.n_obs > 64)
        return Status::InvalidArgument("n_obs", "must be in [0, 64]");
      return MakeRandomWorld(config, spec.n_obs, /*training_start=*/false, rng);
    case ScenarioKind::kRepresentative:
      return MakeRepresentativeWorld(config);
    case ScenarioKind::kUShape:
      return MakeUShapeWorld(config);
    case ScenarioKind::kMap:
      return ParseMapJson(spec.map_json);
    case ScenarioKind::kRoom:
      return MakeRoomWorld(spec.room);
  }
  return Status::InvalidArgument("kind", "unknown scenario kind");
}

Status CheckMapFlyable(const World& world, const EnvConfig& config) {
  auto clear = [&](Vec2 p, const char* field, float clearance_m) -> Status {
    for (size_t i = 0; i < world.obstacles.size(); ++i) {
      if (Inside(world.obstacles[i], p))
        return Status::InvalidArgument(field, "lies inside obstacles[" + std::to_string(i) + "]");
    }
    const float clearance = ClearanceAt(world, p);
    if (clearance < clearance_m) {
      char text[160];
      std::snprintf(text, sizeof(text),
                    "is %.2f m from the nearest obstacle or wall; it needs at least %.2f m",
                    static_cast<double>(clearance), static_cast<double>(clearance_m));
      return Status::InvalidArgument(field, text);
    }
    return Status::Ok();
  };
  ENGINE_RETURN_IF_ERROR(clear(world.start, "start", config.start_clearance_m));
  const float goal_clearance_m = config.goal_radius_m + config.drone_radius_m;
  ENGINE_RETURN_IF_ERROR(clear(world.goal, "goal", goal_clearance_m));
  if (Distance(world.start, world.goal) <= goal_clearance_m)
    return Status::InvalidArgument("goal", "is reached at the start");
  return Status::Ok();
}

std::vector<std::string> FixedWorldNames() {
  return {"representative", "ushape", "room1", "room2", "room3"};
}

StatusOr<World> NamedFixedWorld(const std::string& name, const EnvConfig& config) {
  if (name == "representative") return MakeRepresentativeWorld(config);
  if (name == "ushape") return MakeUShapeWorld(config);
  if (name == "room1" || name == "room2" || name == "room3")
    return MakeRoomWorld(name.back() - '0');
  return Status::NotFound("no fixed world named \"" + name + "\"");
}

}  // namespace engine
