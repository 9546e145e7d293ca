// The three furnished rooms: fixed, with start and goal clear, and a way through for the drone.
#include <queue>
#include <vector>

#include <gtest/gtest.h>

#include "engine/env/scenario.h"

namespace engine {
namespace {

// Breadth-first search over a 5 cm grid of cells whose centre keeps `clearance_m` from every
// segment: true when the goal's cell is reachable from the start's.
bool Connected(const World& w, float clearance_m) {
  const float cell = 0.05f, half = w.arena_half_width_m;
  const int n = static_cast<int>(2 * half / cell);
  auto index = [&](Vec2 p) {
    const int i = static_cast<int>((p.x + half) / cell), j = static_cast<int>((p.y + half) / cell);
    return j * n + i;
  };
  std::vector<char> seen(static_cast<size_t>(n * n), 0);
  std::queue<int> open;
  open.push(index(w.start));
  seen[static_cast<size_t>(open.front())] = 1;
  const int goal = index(w.goal);
  while (!open.empty()) {
    const int c = open.front();
    open.pop();
    if (c == goal) return true;
    const int i = c % n, j = c / n;
    const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int a = i + di[k], b = j + dj[k];
      if (a < 0 || b < 0 || a >= n || b >= n || seen[static_cast<size_t>(b * n + a)]) continue;
      const Vec2 centre{-half + (static_cast<float>(a) + 0.5f) * cell,
                        -half + (static_cast<float>(b) + 0.5f) * cell};
      seen[static_cast<size_t>(b * n + a)] = 1;
      if (ClearanceAt(w, centre) > clearance_m) open.push(b * n + a);
    }
  }
  return false;
}

TEST(RoomsTest, EachRoomIsTenByTenWithClearEndsAndAWayThrough) {
  for (int room = 1; room <= 3; ++room) {
    StatusOr<World> w = MakeRoomWorld(room);
    ASSERT_TRUE(w.ok()) << room;
    EXPECT_FLOAT_EQ(w->arena_half_width_m, 5.0f);
    EXPECT_GE(w->obstacles.size(), 8u) << room;
    EXPECT_GE(ClearanceAt(*w, w->start), 0.6f) << room;
    EXPECT_GE(ClearanceAt(*w, w->goal), 0.6f) << room;
    // The drone (r = 0.05 m) with a 0.15 m margin fits through, and the straight line is blocked
    // (the rooms are meant to make the pilot turn).
    EXPECT_TRUE(Connected(*w, 0.2f)) << room;
    EXPECT_LE(SweptClearance(*w, w->start, w->goal), 0.05f) << room;
  }
}

TEST(RoomsTest, RoomsAreFixedAndOnlyThreeExist) {
  EXPECT_EQ(WorldToJson(*MakeRoomWorld(2)), WorldToJson(*MakeRoomWorld(2)));
  EXPECT_NE(WorldToJson(*MakeRoomWorld(1)), WorldToJson(*MakeRoomWorld(3)));
  EXPECT_EQ(MakeRoomWorld(4).status().field(), "room");
  Rng rng(1);
  ScenarioSpec spec;
  spec.kind = ScenarioKind::kRoom;
  spec.room = 3;
  StatusOr<World> via_spec = MakeWorld(PresetPaper(), spec, &rng);
  ASSERT_TRUE(via_spec.ok());
  EXPECT_EQ(WorldToJson(*via_spec), WorldToJson(*MakeRoomWorld(3)));
}

}  // namespace
}  // namespace engine
