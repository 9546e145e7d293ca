// Environment step at 12 obstacles on one core, against a scalar baseline that does the same
// geometry one segment at a time with the reference (unvectorised) functions.
#include <cmath>

#include "bench/bench.h"
#include "bench/timing.h"
#include "engine/env/actions.h"
#include "engine/env/nav_env.h"

namespace bench {
namespace {

// The same work as NavEnv::Step (4 lasers, sweep and clearance, noise), written plainly.
struct ScalarStepper {
  std::vector<engine::Segment> segments;
  engine::Vec2 p;
  engine::Rng rng{7};
  float Step(int action) {
    const engine::Vec2 v = engine::ActionVelocity(action, 1.0f);
    const engine::Vec2 next{p.x + v.x * 0.1f, p.y + v.y * 0.1f};
    const engine::Segment path{p, next};
    float sweep = 1e9f, clearance = 1e9f;
    for (const auto& s : segments) {
      sweep = std::min(sweep, engine::SegmentSegmentDistance(path, s));
      clearance = std::min(clearance, engine::PointSegmentDistance(next, s));
    }
    const engine::Vec2 dirs[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
    float sum = 0;
    for (const auto& d : dirs) {
      float r = 4.0f;
      for (const auto& s : segments) {
        const float t = engine::RaySegmentDistance(next, d, s);
        if (t >= 0) r = std::min(r, t);
      }
      sum += std::clamp(r + 0.01f * static_cast<float>(rng.Normal()), 0.0f, 4.0f);
    }
    if (sweep > 0.05f) p = next;
    return sum + clearance;
  }
};

}  // namespace

nlohmann::json BenchEnv(const BenchOptions& options) {
  engine::EnvConfig config = engine::PresetPaper();
  config.horizon_steps = 100000;  // episodes end by collision or goal, rarely by time
  engine::NavEnv env(config, 11);
  engine::ScenarioSpec spec;
  spec.kind = engine::ScenarioKind::kEval;
  spec.n_obs = 12;
  engine::Rng actions(5);
  const int64_t steps = options.quick ? 400000 : 4000000;

  // Fast path: NavEnv itself; a collision or goal restarts the episode (as training would).
  if (!env.Reset(spec).ok()) return {{"env_error", "reset failed"}};
  double sink = 0;
  const double t0 = NowS();
  for (int64_t i = 0; i < steps; ++i) {
    const engine::StepResult r = env.Step(static_cast<int>(actions.UniformInt(0, 11)));
    sink += static_cast<double>(r.obs[3]);
    if (r.done()) (void)env.Reset(spec);
  }
  const double env_s = NowS() - t0;
  (void)env.Reset(spec);  // a fresh 12-obstacle world for the baseline below

  ScalarStepper scalar;
  std::vector<engine::Segment> segs;
  for (const auto& o : env.world().obstacles) engine::AppendSegments(o, &segs);
  const float w = env.world().arena_half_width_m;
  scalar.segments = {
      {{-w, -w}, {w, -w}}, {{w, -w}, {w, w}}, {{w, w}, {-w, w}}, {{-w, w}, {-w, -w}}};
  scalar.segments.insert(scalar.segments.end(), segs.begin(), segs.end());
  scalar.p = env.world().start;
  const int64_t scalar_steps = steps / 20;
  const double t1 = NowS();
  for (int64_t i = 0; i < scalar_steps; ++i)
    sink += static_cast<double>(scalar.Step(static_cast<int>(actions.UniformInt(0, 11))));
  const double scalar_s = NowS() - t1;

  const double rate = static_cast<double>(steps) / env_s;
  const double scalar_rate = static_cast<double>(scalar_steps) / scalar_s;
  return {{"env_steps_per_s", rate},
          {"env_scalar_baseline_steps_per_s", scalar_rate},
          {"env_speedup_vs_scalar", rate / scalar_rate},
          {"env_segments", env.world().n_segments},
          {"env_sink", sink > 0 ? 1 : 0}};
}

}  // namespace bench
