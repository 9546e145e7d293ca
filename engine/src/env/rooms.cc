// The three furnished rooms. Layouts are fixed so every agent, every flight and every replay of
// "room N" sees the same room; each leaves the start and the goal at least 0.6 m clear and has a
// way through that the drone disc fits.
#include <cmath>

#include "engine/env/scenario.h"

namespace engine {
namespace {

constexpr float kRoomHalfWidth_m = 5.0f;
constexpr Vec2 kRoomStart{0.0f, -3.0f};
constexpr Vec2 kRoomGoal{0.0f, 3.0f};
constexpr float kDeg = 3.14159265f / 180.0f;

void Room1(World* w) {  // an office: desks and cabinets, a clear aisle that zig-zags
  w->obstacles = {MakeRect(-1.2f, -1.5f, 1.6f, 0.6f), MakeRect(1.4f, -1.2f, 1.2f, 0.8f),
                  MakeRect(0.2f, 0.2f, 1.4f, 0.5f),   MakeRect(-2.6f, 0.8f, 0.8f, 1.6f),
                  MakeRect(2.6f, 1.2f, 1.0f, 1.0f),   MakeRect(-0.9f, 1.8f, 0.8f, 0.4f),
                  MakeRect(3.8f, -3.2f, 0.6f, 1.6f),  MakeRect(-3.8f, -3.0f, 1.0f, 0.6f)};
}

void Room2(World* w) {  // a lab: a slanted shelf, an L-shaped counter, crates
  w->obstacles = {MakeRotatedRect(-1.0f, -1.0f, 2.0f, 0.3f, 25.0f * kDeg),
                  MakePolyline({{1.0f, -0.2f}, {2.8f, -0.2f}, {2.8f, 1.4f}}, false),
                  MakeRect(-0.6f, 1.3f, 1.0f, 0.6f),
                  MakeRect(0.9f, 2.0f, 0.5f, 0.5f),
                  MakeRect(-2.9f, 2.2f, 1.2f, 0.8f),
                  MakeRect(-3.2f, -2.2f, 0.8f, 0.8f),
                  MakeRect(2.2f, -2.6f, 0.9f, 0.5f),
                  MakeRect(3.6f, 3.4f, 1.2f, 0.6f),
                  MakeRotatedRect(0.6f, -1.9f, 0.6f, 0.4f, -15.0f * kDeg)};
}

void Room3(World* w) {  // a store room: dense crates and two pillars, narrow gaps (~0.7 m)
  w->obstacles = {MakeRect(-0.9f, -1.8f, 1.0f, 0.6f), MakeRect(0.8f, -1.6f, 0.8f, 0.6f),
                  MakeRect(-1.9f, -0.4f, 0.8f, 0.8f), MakeRect(0.0f, -0.2f, 0.6f, 0.6f),
                  MakeRect(1.6f, 0.0f, 0.9f, 0.7f),   MakeRect(-0.8f, 1.2f, 0.9f, 0.5f),
                  MakeRect(0.9f, 1.5f, 0.7f, 0.6f),   MakeRect(-2.8f, 1.9f, 0.6f, 1.2f),
                  MakeRect(2.9f, 2.2f, 0.8f, 0.8f),   MakeRect(-3.4f, -3.3f, 1.2f, 0.6f),
                  MakeRect(3.2f, -2.9f, 0.4f, 0.4f),  MakeRect(-1.8f, 3.6f, 0.4f, 0.4f)};
}

}  // namespace

StatusOr<World> MakeRoomWorld(int room) {
  World world;
  world.arena_half_width_m = kRoomHalfWidth_m;
  switch (room) {
    case 1:
      Room1(&world);
      break;
    case 2:
      Room2(&world);
      break;
    case 3:
      Room3(&world);
      break;
    default:
      return Status::InvalidArgument("room", "must be 1, 2 or 3");
  }
  world.start = kRoomStart;
  world.goal = kRoomGoal;
  world.BuildSegments();
  return world;
}

}  // namespace engine
