#include "render.h"

#include <algorithm>
#include <cmath>

namespace artiqn_py {
namespace {

struct Canvas {
  int size;
  std::vector<uint8_t> rgb;
  float half, scale, margin;

  // World metres to pixel coordinates (y up in the world, down in the image).
  float X(float x) const { return margin + (x + half) * scale; }
  float Y(float y) const { return margin + (half - y) * scale; }

  void Dot(int x, int y, const std::array<uint8_t, 3>& c) {
    if (x < 0 || y < 0 || x >= size || y >= size) return;
    uint8_t* p = &rgb[(static_cast<size_t>(y) * size + x) * 3];
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
  }
  // A line `width` pixels wide, by stepping along its longer axis.
  void Line(float x0, float y0, float x1, float y1, const std::array<uint8_t, 3>& c, int width) {
    const float steps = std::max({std::abs(x1 - x0), std::abs(y1 - y0), 1.0f});
    for (int i = 0; i <= static_cast<int>(steps); ++i) {
      const float t = static_cast<float>(i) / steps;
      const int x = static_cast<int>(std::lround(x0 + t * (x1 - x0)));
      const int y = static_cast<int>(std::lround(y0 + t * (y1 - y0)));
      for (int dy = -(width / 2); dy <= width / 2; ++dy)
        for (int dx = -(width / 2); dx <= width / 2; ++dx) Dot(x + dx, y + dy, c);
    }
  }
  void Disc(float cx, float cy, float r_px, const std::array<uint8_t, 3>& c) {
    const int r = static_cast<int>(std::ceil(r_px));
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (static_cast<float>(dx * dx + dy * dy) <= r_px * r_px)
          Dot(static_cast<int>(std::lround(cx)) + dx, static_cast<int>(std::lround(cy)) + dy, c);
  }
};

}  // namespace

std::vector<uint8_t> RenderArena(const engine::World& world, engine::Vec2 drone,
                                 const std::array<float, 4>& lasers_m, float goal_radius_m,
                                 int size_px) {
  Canvas c{size_px, std::vector<uint8_t>(static_cast<size_t>(size_px) * size_px * 3, 255),
           world.arena_half_width_m, 0.0f, 0.04f * static_cast<float>(size_px)};
  c.scale = (static_cast<float>(size_px) - 2 * c.margin) / (2 * c.half);
  const std::array<uint8_t, 3> wall{31, 42, 55}, laser{230, 120, 110}, goal{24, 119, 58},
      start{11, 98, 176}, body{180, 35, 24};
  // Beams first, so walls and the drone are drawn over them: +x, +y, -x, -y.
  const float dirs[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  for (int i = 0; i < 4; ++i)
    c.Line(c.X(drone.x), c.Y(drone.y), c.X(drone.x + dirs[i][0] * lasers_m[i]),
           c.Y(drone.y + dirs[i][1] * lasers_m[i]), laser, 1);
  for (int s = 0; s < world.n_segments; ++s)
    c.Line(c.X(world.ax[s]), c.Y(world.ay[s]), c.X(world.bx[s]), c.Y(world.by[s]), wall, 2);
  c.Disc(c.X(world.goal.x), c.Y(world.goal.y), std::max(3.0f, goal_radius_m * c.scale), goal);
  c.Disc(c.X(world.start.x), c.Y(world.start.y), 3.0f, start);
  c.Disc(c.X(drone.x), c.Y(drone.y), 4.0f, body);
  return std::move(c.rgb);
}

}  // namespace artiqn_py
