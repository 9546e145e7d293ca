#include "engine/env/geometry.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace engine {
namespace {

float Cross(Vec2 u, Vec2 v) { return u.x * v.y - u.y * v.x; }
float Dot(Vec2 u, Vec2 v) { return u.x * v.x + u.y * v.y; }
Vec2 Sub(Vec2 u, Vec2 v) { return {u.x - v.x, u.y - v.y}; }

// Tolerance on the segment parameter of a ray hit, as in the reference: a beam that grazes a
// corner must not slip between the two edges meeting there because of rounding.
constexpr float kSegmentParamTolerance = 1e-3f;

}  // namespace

Obstacle MakeRect(float cx, float cy, float width_m, float height_m) {
  const float hw = 0.5f * width_m;
  const float hh = 0.5f * height_m;
  Obstacle o;
  o.points = {{cx - hw, cy - hh}, {cx + hw, cy - hh}, {cx + hw, cy + hh}, {cx - hw, cy + hh}};
  o.closed = true;
  return o;
}

Obstacle MakeRotatedRect(float cx, float cy, float width_m, float height_m, float angle_rad) {
  const float c = std::cos(angle_rad);
  const float s = std::sin(angle_rad);
  Obstacle o = MakeRect(0.0f, 0.0f, width_m, height_m);
  for (Vec2& p : o.points) p = {cx + c * p.x - s * p.y, cy + s * p.x + c * p.y};
  return o;
}

Obstacle MakePolyline(std::vector<Vec2> points, bool closed) {
  Obstacle o;
  o.points = std::move(points);
  o.closed = closed;
  return o;
}

void AppendSegments(const Obstacle& obstacle, std::vector<Segment>* out) {
  const std::vector<Vec2>& pts = obstacle.points;
  const size_t n = pts.size();
  if (n == 0) return;
  for (size_t i = 0; i + 1 < n; ++i) out->push_back({pts[i], pts[i + 1]});
  // A closed outline of a single point is a degenerate segment: a point obstacle.
  if (obstacle.closed) out->push_back({pts[n - 1], pts[0]});
}

float PointSegmentDistance(Vec2 p, const Segment& s) {
  const Vec2 e = Sub(s.b, s.a);
  const Vec2 w = Sub(p, s.a);
  const float len2 = Dot(e, e);
  float t = len2 > 0.0f ? Dot(w, e) / len2 : 0.0f;
  t = std::clamp(t, 0.0f, 1.0f);
  const float dx = w.x - t * e.x;
  const float dy = w.y - t * e.y;
  return std::sqrt(dx * dx + dy * dy);
}

float SegmentSegmentDistance(const Segment& s, const Segment& t) {
  const Vec2 es = Sub(s.b, s.a);
  const Vec2 et = Sub(t.b, t.a);
  // Strict sign changes only: touching and collinear cases have an endpoint at distance 0 from
  // the other segment, which the endpoint distances below find exactly.
  const float o1 = Cross(es, Sub(t.a, s.a));
  const float o2 = Cross(es, Sub(t.b, s.a));
  const float o3 = Cross(et, Sub(s.a, t.a));
  const float o4 = Cross(et, Sub(s.b, t.a));
  if (o1 * o2 < 0.0f && o3 * o4 < 0.0f) return 0.0f;
  return std::min(std::min(PointSegmentDistance(s.a, t), PointSegmentDistance(s.b, t)),
                  std::min(PointSegmentDistance(t.a, s), PointSegmentDistance(t.b, s)));
}

float RaySegmentDistance(Vec2 origin, Vec2 dir, const Segment& s) {
  const Vec2 e = Sub(s.b, s.a);
  const float denom = Cross(dir, e);
  if (denom == 0.0f) return -1.0f;
  const Vec2 w = Sub(s.a, origin);
  const float t = Cross(w, e) / denom;    // along the ray
  const float u = Cross(w, dir) / denom;  // along the segment
  if (t < 0.0f || u < -kSegmentParamTolerance || u > 1.0f + kSegmentParamTolerance) return -1.0f;
  return t;
}

}  // namespace engine
