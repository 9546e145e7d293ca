// 2D geometry of the navigation world: points, segments and the obstacle shapes maps are made
// of (axis-aligned rectangles, rotated rectangles, polylines). Everything is in metres.
#pragma once

#include <vector>

namespace engine {

struct Vec2 {
  float x = 0.0f;
  float y = 0.0f;
};

struct Segment {
  Vec2 a;
  Vec2 b;
};

// An obstacle as drawn and stored; its outline becomes segments for lasers and collisions.
struct Obstacle {
  std::vector<Vec2> points;  // outline vertices in order
  bool closed = true;        // closed polygon (rectangles) or open polyline (walls, U-shapes)
};

// Axis-aligned rectangle centred at (cx, cy), width along x, height along y (the reference's
// obstacle shape).
Obstacle MakeRect(float cx, float cy, float width_m, float height_m);
// Rectangle rotated by angle_rad counter-clockwise about its centre.
Obstacle MakeRotatedRect(float cx, float cy, float width_m, float height_m, float angle_rad);
Obstacle MakePolyline(std::vector<Vec2> points, bool closed);

// Appends the outline of `obstacle` as segments.
void AppendSegments(const Obstacle& obstacle, std::vector<Segment>* out);

// Scalar reference versions (the vectorised world kernels are tested against these).
float PointSegmentDistance(Vec2 p, const Segment& s);
float SegmentSegmentDistance(const Segment& s, const Segment& t);
// Distance along the unit direction `dir` from `origin` to the first point of `s`, or a negative
// value when the ray misses. A segment parallel to the ray is missed.
float RaySegmentDistance(Vec2 origin, Vec2 dir, const Segment& s);

}  // namespace engine
