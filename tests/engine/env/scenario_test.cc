#include "engine/env/scenario.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

namespace engine {
namespace {

bool SameSegments(const World& a, const World& b) {
  return a.n_segments == b.n_segments && a.ax == b.ax && a.ay == b.ay && a.bx == b.bx &&
         a.by == b.by;
}

bool SameWorld(const World& a, const World& b) {
  return SameSegments(a, b) && a.start.x == b.start.x && a.start.y == b.start.y &&
         a.goal.x == b.goal.x && a.goal.y == b.goal.y &&
         a.arena_half_width_m == b.arena_half_width_m;
}

World Make(const EnvConfig& c, const ScenarioSpec& spec, uint64_t seed) {
  Rng rng(seed);
  StatusOr<World> w = MakeWorld(c, spec, &rng);
  EXPECT_TRUE(w.ok()) << w.status().ToString();
  return w.ok() ? *w : World{};
}

ScenarioSpec Training(int stage) {
  ScenarioSpec s;
  s.kind = ScenarioKind::kTraining;
  s.stage = stage;
  return s;
}

ScenarioSpec Eval(int n_obs) {
  ScenarioSpec s;
  s.kind = ScenarioKind::kEval;
  s.n_obs = n_obs;
  return s;
}

// True when an axis-aligned rectangle of `w` contains `p` (points[0] and [2] are opposite corners).
bool CoversPoint(const World& w, Vec2 p) {
  for (const Obstacle& o : w.obstacles)
    if (p.x >= o.points[0].x && p.x <= o.points[2].x && p.y >= o.points[0].y &&
        p.y <= o.points[2].y)
      return true;
  return false;
}

float Distance(Vec2 a, Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }

TEST(Scenario, SameSeedSameWorldDifferentSeedsDiffer) {
  for (const EnvConfig& c : {PresetPaper(), PresetReference()}) {
    for (const ScenarioSpec& spec : {Training(1), Training(2), Eval(6)}) {
      EXPECT_TRUE(SameWorld(Make(c, spec, 7), Make(c, spec, 7)));
      EXPECT_FALSE(SameWorld(Make(c, spec, 7), Make(c, spec, 8)));
    }
  }
}

TEST(Scenario, ObstacleCountsPerStage) {
  for (const EnvConfig& c : {PresetPaper(), PresetReference()}) {
    int seen1[16] = {}, seen2[16] = {};
    for (uint64_t seed = 0; seed < 400; ++seed) {
      const World w1 = Make(c, Training(1), seed);
      const World w2 = Make(c, Training(2), seed);
      ASSERT_LE(w1.obstacles.size(), static_cast<size_t>(c.stage1_max_obs));
      ASSERT_GE(w2.obstacles.size(), static_cast<size_t>(c.stage2_min_obs));
      ASSERT_LE(w2.obstacles.size(), static_cast<size_t>(c.stage2_max_obs));
      EXPECT_EQ(w1.n_segments, 4 + 4 * static_cast<int>(w1.obstacles.size()));
      ++seen1[w1.obstacles.size()];
      ++seen2[w2.obstacles.size()];
    }
    // Both ends of each range occur: the draw is inclusive.
    EXPECT_GT(seen1[0], 0);
    EXPECT_GT(seen1[c.stage1_max_obs], 0);
    EXPECT_GT(seen2[c.stage2_min_obs], 0);
    EXPECT_GT(seen2[c.stage2_max_obs], 0);
  }
  EXPECT_EQ(Make(PresetPaper(), Eval(12), 3).obstacles.size(), 12u);
  EXPECT_EQ(Make(PresetPaper(), Eval(0), 3).n_segments, 4);
}

TEST(Scenario, RandomObstaclesFollowTheConfiguredRanges) {
  const EnvConfig c = PresetPaper();
  for (uint64_t seed = 0; seed < 50; ++seed) {
    for (const Obstacle& o : Make(c, Eval(12), seed).obstacles) {
      ASSERT_EQ(o.points.size(), 4u);
      const float w = o.points[1].x - o.points[0].x;
      const float h = o.points[2].y - o.points[1].y;
      const float cx = 0.5f * (o.points[0].x + o.points[1].x);
      const float cy = 0.5f * (o.points[1].y + o.points[2].y);
      EXPECT_GE(w, c.obs_width_min_m - 1e-5f);
      EXPECT_LE(w, c.obs_width_max_m + 1e-5f);
      EXPECT_GE(h, c.obs_height_min_m - 1e-5f);
      EXPECT_LE(h, c.obs_height_max_m + 1e-5f);
      EXPECT_GE(cx, c.obs_cx_min_m - 1e-5f);
      EXPECT_LE(cx, c.obs_cx_max_m + 1e-5f);
      EXPECT_GE(cy, c.obs_cy_min_m - 1e-5f);
      EXPECT_LE(cy, c.obs_cy_max_m + 1e-5f);
    }
  }
}

TEST(Scenario, EvalStartIsKeptClearUnlessDisabled) {
  EnvConfig clear = PresetPaper();
  EnvConfig raw = PresetPaper();
  raw.eval_start_clear = false;
  int crowded = 0, in_collision = 0;
  for (uint64_t seed = 0; seed < 300; ++seed) {
    const World w = Make(clear, Eval(12), seed);
    EXPECT_EQ(w.start.x, 0.0f);
    EXPECT_EQ(w.start.y, -3.0f);
    EXPECT_GE(ClearanceAt(w, w.start), clear.start_clearance_m) << "seed " << seed;
    const World r = Make(raw, Eval(12), seed);
    const float d = ClearanceAt(r, r.start);
    crowded += d < raw.start_clearance_m;
    in_collision += d <= raw.drone_radius_m || CoversPoint(r, r.start);
  }
  // The reference's evaluation starts in an obstacle in about 17 of 300 resets at n_obs = 12.
  EXPECT_GT(crowded, 10);
  EXPECT_GT(in_collision, 3);
}

TEST(Scenario, FixedTrainingStartIsKeptClear) {
  const EnvConfig c = PresetPaper();
  ASSERT_EQ(c.train_start, StartRule::kFixed);
  for (uint64_t seed = 0; seed < 200; ++seed) {
    const World w = Make(c, Training(2), seed);
    EXPECT_EQ(w.start.x, c.start_x_m);
    EXPECT_EQ(w.start.y, c.start_y_m);
    EXPECT_GE(ClearanceAt(w, w.start), c.start_clearance_m);
  }
}

TEST(Scenario, RandomClearStartIsFarFromEverySegment) {
  const EnvConfig c = PresetReference();
  int random_starts = 0;
  for (uint64_t seed = 0; seed < 300; ++seed) {
    const World w = Make(c, Training(1), seed);
    if (w.start.x == c.start_x_m && w.start.y == c.start_y_m) continue;  // the fallback
    ++random_starts;
    EXPECT_GE(w.start.x, -2.0f);
    EXPECT_LE(w.start.x, 2.0f);
    EXPECT_GE(w.start.y, -3.5f);
    EXPECT_LE(w.start.y, 3.5f);
    EXPECT_GE(ClearanceAt(w, w.start), 1.0f);  // walls included
  }
  EXPECT_GT(random_starts, 250);
}

// The start curriculum's share: that fraction of random-start training episodes starts at the
// fixed evaluation start instead, with the start kept clear as for any fixed start.
TEST(Scenario, FixedStartShareMixesTheEvaluationStartIntoRandomStarts) {
  EnvConfig c = PresetReference();
  auto fixed_starts = [&c](float share) {
    c.train_fixed_start_share = share;
    int fixed = 0;
    for (uint64_t seed = 0; seed < 1000; ++seed) {
      const World w = Make(c, Training(2), seed);
      if (w.start.x != c.start_x_m || w.start.y != c.start_y_m) continue;
      ++fixed;
      EXPECT_GE(ClearanceAt(w, w.start), c.start_clearance_m) << "seed " << seed;
      EXPECT_FALSE(CoversPoint(w, w.start)) << "seed " << seed;
    }
    return fixed;
  };
  EXPECT_LT(fixed_starts(0.0f), 60);  // only random-start fallbacks
  EXPECT_EQ(fixed_starts(1.0f), 1000);
  const int half = fixed_starts(0.5f);  // binomial(1000, ~0.5): sd 16
  EXPECT_GT(half, 440);
  EXPECT_LT(half, 580);
}

TEST(Scenario, FarStartBandRunsFromNearTheGoalToTheEvaluationStart) {
  const EnvConfig c = PresetReference();
  const Vec2 near = FarStartPoint(c, 0.0f, 0.0f);
  EXPECT_FLOAT_EQ(near.x, c.start_x_m);
  EXPECT_FLOAT_EQ(near.y, c.goal_y_min_m - 1.0f);  // 1 m below the lowest goal
  EXPECT_FLOAT_EQ(FarStartPoint(c, 0.0f, -1.0f).x, c.start_x_m - 2.0f);
  const Vec2 far = FarStartPoint(c, 1.0f, 0.7f);  // no spread left at the evaluation start
  EXPECT_FLOAT_EQ(far.x, c.start_x_m);
  EXPECT_FLOAT_EQ(far.y, c.start_y_m);
  EXPECT_FLOAT_EQ(FarStartPoint(c, 0.5f, 1.0f).y, 0.5f * (near.y + c.start_y_m));
}

TEST(Scenario, FarStartLevelBoundsTheStartsAndKeepsThemClear) {
  const EnvConfig c = PresetReference();
  for (float level : {0.0f, 0.4f, 1.0f}) {
    ScenarioSpec spec = Training(2);
    spec.start_level = level;
    int at_frontier = 0, at_eval_start = 0;
    for (uint64_t seed = 0; seed < 400; ++seed) {
      const World w = Make(c, spec, seed);
      // The frontier is at depth `level`; no start lies beyond it.
      const Vec2 frontier = FarStartPoint(c, level, 0.0f);
      EXPECT_GE(w.start.y, frontier.y - 1e-5f) << "level " << level << " seed " << seed;
      EXPECT_LE(w.start.y, FarStartPoint(c, 0.0f, 0.0f).y + 1e-5f);
      EXPECT_GE(ClearanceAt(w, w.start), c.start_clearance_m) << "seed " << seed;
      EXPECT_FALSE(CoversPoint(w, w.start)) << "seed " << seed;
      at_frontier += std::fabs(w.start.y - frontier.y) < 1e-5f ? 1 : 0;
      at_eval_start += w.start.x == c.start_x_m && w.start.y == c.start_y_m ? 1 : 0;
    }
    if (level == 0.0f) {
      EXPECT_EQ(at_frontier, 400);  // every start 1 m below the goal box
      continue;
    }
    // Half the starts at the frontier (binomial(400, 1/2): sd 10), the rest nearer the goal.
    EXPECT_GT(at_frontier, 160) << "level " << level;
    EXPECT_LT(at_frontier, 240) << "level " << level;
    if (level == 1.0f) {
      EXPECT_EQ(at_eval_start, at_frontier);  // depth 1 is the eval start
    }
  }
}

TEST(Scenario, FarStartAtLevelOneDrawsObstaclesAsAnEvaluationWorldDoes) {
  // At depth 1 the start is the evaluation start and the obstacles keep it clear the same way,
  // so such a training world's obstacles follow the evaluation distribution.
  const EnvConfig c = PresetReference();
  ScenarioSpec spec = Training(2);
  spec.start_level = 1.0f;
  int eval_like = 0;
  for (uint64_t seed = 0; seed < 200; ++seed) {
    const World w = Make(c, spec, seed);
    if (w.start.y != c.start_y_m) continue;
    ++eval_like;
    for (const Obstacle& o : w.obstacles)
      for (size_t i = 0; i < o.points.size(); ++i) {
        const Segment seg{o.points[i], o.points[(i + 1) % o.points.size()]};
        EXPECT_GE(PointSegmentDistance(w.start, seg), c.start_clearance_m);
      }
  }
  EXPECT_GT(eval_like, 60);
}

TEST(Scenario, FixedStartShareOutsideZeroToOneIsRefused) {
  EnvConfig c = PresetReference();
  for (float bad : {-0.1f, 1.5f, std::nanf("")}) {
    c.train_fixed_start_share = bad;
    const Status s = c.Validate();
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.ToString().find("train_fixed_start_share"), std::string::npos) << s.ToString();
  }
}

TEST(Scenario, DistanceGoalRuleKeepsTheGoalFiveToSevenMetresAway) {
  EnvConfig c = PresetPaper();
  c.goal_rule = GoalRule::kDistance;  // the paper's d_g ~ U[5, 7] (not a preset default)
  float lo = 1e9f, hi = 0.0f;
  for (uint64_t seed = 0; seed < 1000; ++seed) {
    const World w = Make(c, Training(2), seed);
    const float d = Distance(w.goal, w.start);
    ASSERT_GE(d, 5.0f);
    ASSERT_LE(d, 7.0f);
    ASSERT_GE(w.goal.y, 2.0f);
    ASSERT_GT(ClearanceAt(w, w.goal), 0.1f);  // never covered: obstacles end below 1.9 m
    lo = std::fmin(lo, d);
    hi = std::fmax(hi, d);
  }
  EXPECT_LT(lo, 5.1f);  // the whole interval is used
  EXPECT_GT(hi, 6.9f);
}

TEST(Scenario, BoxGoalRule) {
  EnvConfig c = PresetReference();
  c.goal_rule = GoalRule::kBox;
  for (uint64_t seed = 0; seed < 300; ++seed) {
    const World w = Make(c, Eval(12), seed);
    ASSERT_GE(w.goal.x, -0.5f);
    ASSERT_LE(w.goal.x, 0.5f);
    ASSERT_GE(w.goal.y, 2.0f);
    ASSERT_LE(w.goal.y, 3.0f);
  }
}

TEST(Scenario, RepresentativeLayout) {
  ScenarioSpec spec;
  spec.kind = ScenarioKind::kRepresentative;
  const World w = Make(PresetPaper(), spec, 1);
  EXPECT_EQ(w.obstacles.size(), 11u);
  EXPECT_EQ(w.n_segments, 11 * 4 + 4);
  EXPECT_EQ(w.start.y, -3.0f);
  EXPECT_EQ(w.goal.y, 3.0f);
  EXPECT_TRUE(SameWorld(w, Make(PresetPaper(), spec, 2)));  // no randomness
  // Obstacle (0.11, 0.09, 0.6 x 0.59): from (0.11, -1) the +y beam meets its bottom at -0.205.
  EXPECT_NEAR(CastLasers(w, {0.11f, -1.0f}, 4.0f)[1], 0.795f, 1e-4f);
}

TEST(Scenario, UShapeBlocksTheStraightLineAndOpensTowardsTheStart) {
  ScenarioSpec spec;
  spec.kind = ScenarioKind::kUShape;
  const World w = Make(PresetPaper(), spec, 1);
  EXPECT_EQ(w.n_segments, 4 + 3);
  EXPECT_EQ(w.goal.y, 3.0f);
  EXPECT_EQ(SweptClearance(w, w.start, w.goal), 0.0f);
  // Flying straight up from the start enters the cup and meets its far side (y = 0.75) ...
  EXPECT_NEAR(CastLasers(w, w.start, 4.0f)[1], 3.75f, 1e-4f);
  // ... and from inside the cup the sides are 1.2 m away both ways.
  const std::array<float, 4> inside = CastLasers(w, {0.0f, 0.0f}, 4.0f);
  EXPECT_NEAR(inside[0], 1.2f, 1e-4f);
  EXPECT_NEAR(inside[2], 1.2f, 1e-4f);
  EXPECT_NEAR(inside[3], 4.0f, 1e-4f);  // open towards the start
}

TEST(Scenario, BadSpecs) {
  Rng rng(1);
  ScenarioSpec bad_stage = Training(3);
  StatusOr<World> w = MakeWorld(PresetPaper(), bad_stage, &rng);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(w.status().field(), "stage");
  w = MakeWorld(PresetPaper(), Eval(-1), &rng);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.status().field(), "n_obs");
  EnvConfig bad_config = PresetPaper();
  bad_config.dt_s = 0.0f;
  w = MakeWorld(bad_config, Eval(2), &rng);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.status().field(), "dt_s");
}

TEST(MapJson, RoundTripKeepsTheSegments) {
  ScenarioSpec rep, u;
  rep.kind = ScenarioKind::kRepresentative;
  u.kind = ScenarioKind::kUShape;
  World rotated;
  rotated.obstacles.push_back(MakeRotatedRect(0.3f, -0.7f, 0.9f, 0.35f, 0.4f));
  rotated.start = {0.1f, -2.9f};
  rotated.goal = {0.2f, 3.3f};
  rotated.BuildSegments();
  for (const World& w : {Make(PresetPaper(), Eval(12), 5), Make(PresetReference(), Training(2), 6),
                         Make(PresetPaper(), rep, 1), Make(PresetPaper(), u, 1), rotated}) {
    const std::string text = WorldToJson(w);
    StatusOr<World> back = ParseMapJson(text);
    ASSERT_TRUE(back.ok()) << back.status().ToString() << "\n" << text;
    EXPECT_TRUE(SameWorld(w, *back));
    EXPECT_EQ(WorldToJson(*back), text);
  }
}

TEST(MapJson, ParsesEveryObstacleType) {
  const std::string text = R"({
    "arena_half_width_m": 3,
    "start": [0, -2.5], "goal": [0, 2.5],
    "obstacles": [
      {"type": "rect", "center": [1, 0], "size": [0.5, 0.4]},
      {"type": "rotated_rect", "center": [-1, 0], "size": [1, 0.2], "angle_deg": 90},
      {"type": "polyline", "points": [[-1, 1], [1, 1], [1, 2]]},
      {"type": "polyline", "points": [[-2, -1], [-1.5, -1], [-1.5, -0.5]], "closed": true}]})";
  StatusOr<World> w = ParseMapJson(text);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_EQ(w->arena_half_width_m, 3.0f);
  EXPECT_EQ(w->n_segments, 4 + 4 + 4 + 2 + 3);
  EXPECT_FALSE(w->obstacles[2].closed);  // the default
  // The rotated bar stands upright: 0.2 wide along x, from (0, 0) its near side is at x = -0.9.
  EXPECT_NEAR(CastLasers(*w, {0, 0}, 4.0f)[2], 0.9f, 1e-4f);
  EXPECT_NEAR(CastLasers(*w, {0, 0}, 4.0f)[0], 0.75f, 1e-4f);
  // The arena is optional (4 m, as in the reference).
  w = ParseMapJson(R"({"start": [0, 0], "goal": [1, 1], "obstacles": []})");
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->arena_half_width_m, 4.0f);
  // MakeWorld reads maps too.
  ScenarioSpec spec;
  spec.kind = ScenarioKind::kMap;
  spec.map_json = text;
  EXPECT_EQ(Make(PresetPaper(), spec, 1).n_segments, 17);
}

struct BadMap {
  const char* json;
  const char* field;
};

TEST(MapJson, StrictErrorsNameTheField) {
  const BadMap cases[] = {
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [], "color": 1})", "color"},
      {R"({"goal": [0, 1], "obstacles": []})", "start"},
      {R"({"start": [0, 0], "obstacles": []})", "goal"},
      {R"({"start": [0, 0], "goal": [0, 1]})", "obstacles"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": {}})", "obstacles"},
      {R"({"start": [0], "goal": [0, 1], "obstacles": []})", "start"},
      {R"({"start": ["0", 0], "goal": [0, 1], "obstacles": []})", "start"},
      // JSON has no inf; nlohmann rejects a double overflow while parsing.
      {R"({"start": [0, 1e999], "goal": [0, 1], "obstacles": []})", "map_json"},
      {R"({"start": [0, 1e39], "goal": [0, 1], "obstacles": []})", "start"},  // float overflow
      {R"({"start": [0, 0], "goal": [0, 4.5], "obstacles": []})", "goal"},
      {R"({"arena_half_width_m": -1, "start": [0, 0], "goal": [0, 1], "obstacles": []})",
       "arena_half_width_m"},
      {R"({"arena_half_width_m": "4", "start": [0, 0], "goal": [0, 1], "obstacles": []})",
       "arena_half_width_m"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [3]})", "obstacles[0]"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [{"center": [0, 0]}]})",
       "obstacles[0].type"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [{"type": "circle"}]})",
       "obstacles[0].type"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [
           {"type": "rect", "center": [1, 1], "size": [1, 1]},
           {"type": "rect", "center": [2, 2], "size": [1, 1]},
           {"type": "rect", "center": [1, 1], "size": [1, 0]}]})",
       "obstacles[2].size"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [
           {"type": "rect", "center": [1, 1], "size": "big"}]})",
       "obstacles[0].size"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [{"type": "rect", "center": [1, 1]}]})",
       "obstacles[0].size"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [
           {"type": "rect", "center": [1, 1], "size": [1, 1], "angle_deg": 3}]})",
       "obstacles[0].angle_deg"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [
           {"type": "rotated_rect", "center": [1, 1], "size": [1, 1]}]})",
       "obstacles[0].angle_deg"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [
           {"type": "rect", "center": [3.8, 1], "size": [1, 1]}]})",
       "obstacles[0]"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [
           {"type": "polyline", "points": [[0, 2], [1, 2], [5, 2]]}]})",
       "obstacles[0].points[2]"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [
           {"type": "polyline", "points": [[0, 2]]}]})",
       "obstacles[0].points"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [
           {"type": "polyline", "points": [[0, 2], [1, 2]], "closed": 1}]})",
       "obstacles[0].closed"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [
           {"type": "polyline", "points": [[0, 2], [1, 2]], "width": 1}]})",
       "obstacles[0].width"},
      {R"({"start": [0, 0], "goal": [0, 1], "obstacles": [)", "map_json"},
      {R"([1, 2])", "map_json"},
  };
  for (const BadMap& c : cases) {
    StatusOr<World> w = ParseMapJson(c.json);
    ASSERT_FALSE(w.ok()) << c.json;
    EXPECT_EQ(w.status().code(), StatusCode::kInvalidArgument) << c.json;
    EXPECT_EQ(w.status().field(), c.field) << c.json << "\n" << w.status().ToString();
    EXPECT_FALSE(w.status().message().empty());
  }
}

TEST(MapFlyable, TheEnginesOwnFixedWorldsAreFlyable) {
  const EnvConfig c;
  EXPECT_TRUE(CheckMapFlyable(MakeRepresentativeWorld(c), c).ok());
  EXPECT_TRUE(CheckMapFlyable(MakeUShapeWorld(c), c).ok());
  for (int room = 1; room <= 3; ++room) {
    StatusOr<World> w = MakeRoomWorld(room);
    ASSERT_TRUE(w.ok());
    const Status s = CheckMapFlyable(*w, c);
    EXPECT_TRUE(s.ok()) << "room " << room << ": " << s.ToString();
  }
}

TEST(MapFlyable, AStartOrGoalThatCannotBeFlownIsRefusedNamingIt) {
  const EnvConfig c;  // start clearance 0.5 m; goal clearance 0.1 + 0.05 m
  struct Case {
    const char* map;
    const char* field;
    const char* reason;
  };
  const Case cases[] = {
      // Inside a box (its centre, far from the outline too).
      {R"({"start": [0, -3], "goal": [0, 3], "obstacles": [
           {"type": "rect", "center": [0, -3], "size": [2, 2]}]})",
       "start", "inside obstacles[0]"},
      // Outside, but 0.3 m from a box edge: 0.30 m < 0.50 m.
      {R"({"start": [0, -3], "goal": [0, 3], "obstacles": [
           {"type": "rect", "center": [0, -2.2], "size": [1, 1]}]})",
       "start", "0.30 m"},
      // 0.3 m from the left wall (x = -4).
      {R"({"start": [-3.7, -3], "goal": [0, 3], "obstacles": []})", "start", "0.30 m"},
      {R"({"start": [0, -3], "goal": [0, 3], "obstacles": [
           {"type": "rotated_rect", "center": [0, 3], "size": [1, 1], "angle_deg": 45}]})",
       "goal", "inside obstacles[0]"},
      // An open polyline has no inside; its line 0.1 m from the goal is too close (< 0.15 m).
      {R"({"start": [0, -3], "goal": [0, 3], "obstacles": [
           {"type": "polyline", "points": [[-1, 3.1], [1, 3.1]]}]})",
       "goal", "0.10 m"},
      {R"({"start": [0, -3], "goal": [0.1, -3], "obstacles": []})", "goal", "at the start"},
  };
  for (const Case& k : cases) {
    StatusOr<World> w = ParseMapJson(k.map);
    ASSERT_TRUE(w.ok()) << k.map << " " << w.status().ToString();
    const Status s = CheckMapFlyable(*w, c);
    ASSERT_FALSE(s.ok()) << k.map;
    EXPECT_EQ(s.field(), k.field) << k.map;
    EXPECT_NE(s.message().find(k.reason), std::string::npos) << s.message();
  }
  // 0.6 m from the box: clear.
  StatusOr<World> ok = ParseMapJson(R"({"start": [0, -3], "goal": [0, 3], "obstacles": [
      {"type": "rect", "center": [0, -1.9], "size": [1, 1]}]})");
  ASSERT_TRUE(ok.ok());
  EXPECT_TRUE(CheckMapFlyable(*ok, c).ok());
}

TEST(NamedFixedWorld, NamesTheFixedWorldsAndNothingElse) {
  const EnvConfig c;
  EXPECT_TRUE(SameWorld(NamedFixedWorld("representative", c).value(), MakeRepresentativeWorld(c)));
  EXPECT_TRUE(SameWorld(NamedFixedWorld("ushape", c).value(), MakeUShapeWorld(c)));
  EXPECT_TRUE(SameWorld(NamedFixedWorld("room3", c).value(), MakeRoomWorld(3).value()));
  for (const char* other : {"training", "map", "room4", "", "Representative"})
    EXPECT_EQ(NamedFixedWorld(other, c).status().code(), StatusCode::kNotFound) << other;
}

}  // namespace
}  // namespace engine
