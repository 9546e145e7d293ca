#include "engine/env/world.h"

#include <cmath>

#include "env/world_kernels.h"

namespace engine {
namespace {

// The kernels below run over the segment table in blocks of kLanes with one accumulator per
// lane. Keeping the per-lane minimum in a small array (instead of one scalar) turns the min
// reduction into plain element-wise selects, which GCC vectorises without -ffast-math; the
// table is padded to a multiple of kLanes so no remainder loop is needed. Every lane does the
// same work and all conditions are selects: no branch depends on the geometry.
constexpr int kLanes = 16;

// Padding segments: degenerate, this far away, so they never win a distance minimum and never
// hit an axis-aligned beam (their direction is zero, hence parallel to every beam).
constexpr float kFarAway_m = 1e6f;

// Guards the divisions by squared lengths of degenerate segments (0 / kTiny = 0: the segment
// acts as its first endpoint).
constexpr float kTinyLength2_m2 = 1e-30f;

// Tolerance on the segment parameter of a beam hit, as in the reference: a beam through a
// corner must not slip between the two edges meeting there because of rounding.
constexpr float kSegmentParamTolerance = 1e-3f;

// Larger than any squared distance inside an arena, smaller than the padding's (~2e12 m^2).
constexpr float kNoDistance2_m2 = 1e11f;

inline float Min(float a, float b) { return b < a ? b : a; }
inline float Max(float a, float b) { return b > a ? b : a; }
inline float Clamp01(float t) { return Min(Max(t, 0.0f), 1.0f); }

// A fixed tree over the 16 lanes: short dependency chains, no aliasing for the compiler to fear.
float ReduceMin(const float* lanes) {
  static_assert(kLanes == 16, "the tree below reduces exactly 16 lanes");
  float m8[8], m4[4];
  for (int l = 0; l < 8; ++l) m8[l] = Min(lanes[l], lanes[l + 8]);
  for (int l = 0; l < 4; ++l) m4[l] = Min(m8[l], m8[l + 4]);
  return Min(Min(m4[0], m4[2]), Min(m4[1], m4[3]));
}

struct SegmentTable {
  const float* __restrict ax;
  const float* __restrict ay;
  const float* __restrict bx;
  const float* __restrict by;
  size_t size;  // a multiple of kLanes
};

SegmentTable TableOf(const World& world) {
  return {world.ax.data(), world.ay.data(), world.bx.data(), world.by.data(), world.ax.size()};
}

// Squared distance from (px, py) to the segment starting at (sx, sy) with direction (ex, ey).
// inv_len2 = 1 / max(|e|^2, tiny).
inline float PointSegmentDistance2(float px, float py, float sx, float sy, float ex, float ey,
                                   float inv_len2) {
  const float wx = px - sx;
  const float wy = py - sy;
  const float t = Clamp01((wx * ex + wy * ey) * inv_len2);
  const float dx = wx - t * ex;
  const float dy = wy - t * ey;
  return dx * dx + dy * dy;
}

}  // namespace

void World::BuildSegments() {
  const float h = arena_half_width_m;
  std::vector<Segment> segments;
  segments.reserve(4 + 4 * obstacles.size());
  AppendSegments(MakePolyline({{-h, -h}, {h, -h}, {h, h}, {-h, h}}, true), &segments);
  for (const Obstacle& o : obstacles) AppendSegments(o, &segments);
  n_segments = static_cast<int>(segments.size());
  const size_t padded = (segments.size() + kLanes - 1) / kLanes * kLanes;
  ax.assign(padded, kFarAway_m);
  ay.assign(padded, kFarAway_m);
  bx.assign(padded, kFarAway_m);
  by.assign(padded, kFarAway_m);
  for (size_t i = 0; i < segments.size(); ++i) {
    ax[i] = segments[i].a.x;
    ay[i] = segments[i].a.y;
    bx[i] = segments[i].b.x;
    by[i] = segments[i].b.y;
  }
}

std::array<float, 4> CastLasers(const World& world, Vec2 p, float range_m) {
  const SegmentTable s = TableOf(world);
  const float px = p.x;
  const float py = p.y;
  // One horizontal line through p serves the +x and -x beams, one vertical line +y and -y.
  alignas(64) float pos_x[kLanes], pos_y[kLanes], neg_x[kLanes], neg_y[kLanes];
  for (int l = 0; l < kLanes; ++l) pos_x[l] = pos_y[l] = neg_x[l] = neg_y[l] = range_m;
  for (size_t base = 0; base < s.size; base += kLanes) {
    for (int l = 0; l < kLanes; ++l) {
      const size_t i = base + static_cast<size_t>(l);
      const float ex = s.bx[i] - s.ax[i];
      const float ey = s.by[i] - s.ay[i];
      // Horizontal line y = py meets the segment at parameter u_h. A segment parallel to it
      // gives +-inf or NaN, which fails the range test: parallel segments are missed.
      const float u_h = (py - s.ay[i]) / ey;
      const bool hit_h = u_h >= -kSegmentParamTolerance && u_h <= 1.0f + kSegmentParamTolerance;
      const float dx = s.ax[i] + u_h * ex - px;  // signed distance along x to the crossing
      const float cand_pos_x = (hit_h && dx >= 0.0f) ? dx : range_m;
      const float cand_neg_x = (hit_h && dx <= 0.0f) ? -dx : range_m;
      const float u_v = (px - s.ax[i]) / ex;
      const bool hit_v = u_v >= -kSegmentParamTolerance && u_v <= 1.0f + kSegmentParamTolerance;
      const float dy = s.ay[i] + u_v * ey - py;
      const float cand_pos_y = (hit_v && dy >= 0.0f) ? dy : range_m;
      const float cand_neg_y = (hit_v && dy <= 0.0f) ? -dy : range_m;
      pos_x[l] = Min(pos_x[l], cand_pos_x);
      neg_x[l] = Min(neg_x[l], cand_neg_x);
      pos_y[l] = Min(pos_y[l], cand_pos_y);
      neg_y[l] = Min(neg_y[l], cand_neg_y);
    }
  }
  return {ReduceMin(pos_x), ReduceMin(pos_y), ReduceMin(neg_x), ReduceMin(neg_y)};
}

float ClearanceAt(const World& world, Vec2 p) {
  const SegmentTable s = TableOf(world);
  alignas(64) float best[kLanes];
  for (float& b : best) b = kNoDistance2_m2;
  for (size_t base = 0; base < s.size; base += kLanes) {
    for (int l = 0; l < kLanes; ++l) {
      const size_t i = base + static_cast<size_t>(l);
      const float ex = s.bx[i] - s.ax[i];
      const float ey = s.by[i] - s.ay[i];
      const float inv_len2 = 1.0f / Max(ex * ex + ey * ey, kTinyLength2_m2);
      best[l] = Min(best[l], PointSegmentDistance2(p.x, p.y, s.ax[i], s.ay[i], ex, ey, inv_len2));
    }
  }
  return std::sqrt(ReduceMin(best));
}

MoveClearance SweptAndEndClearance(const World& world, Vec2 p0, Vec2 p1) {
  const SegmentTable s = TableOf(world);
  const float mx = p1.x - p0.x;
  const float my = p1.y - p0.y;
  const float inv_move_len2 = 1.0f / Max(mx * mx + my * my, kTinyLength2_m2);
  alignas(64) float best_swept[kLanes], best_end[kLanes];
  for (int l = 0; l < kLanes; ++l) best_swept[l] = best_end[l] = kNoDistance2_m2;
  for (size_t base = 0; base < s.size; base += kLanes) {
    for (int l = 0; l < kLanes; ++l) {
      const size_t i = base + static_cast<size_t>(l);
      const float sx = s.ax[i];
      const float sy = s.ay[i];
      const float ex = s.bx[i] - sx;
      const float ey = s.by[i] - sy;
      const float inv_len2 = 1.0f / Max(ex * ex + ey * ey, kTinyLength2_m2);
      // Two disjoint segments are closest at an endpoint of one of them.
      const float d_p0 = PointSegmentDistance2(p0.x, p0.y, sx, sy, ex, ey, inv_len2);
      const float d_p1 = PointSegmentDistance2(p1.x, p1.y, sx, sy, ex, ey, inv_len2);
      const float d_a = PointSegmentDistance2(sx, sy, p0.x, p0.y, mx, my, inv_move_len2);
      const float d_b = PointSegmentDistance2(s.bx[i], s.by[i], p0.x, p0.y, mx, my, inv_move_len2);
      // Proper crossing: each segment's endpoints strictly on both sides of the other's line.
      // Touching and collinear contacts are found at distance 0 by the endpoint terms.
      const float o1 = mx * (sy - p0.y) - my * (sx - p0.x);
      const float o2 = mx * (s.by[i] - p0.y) - my * (s.bx[i] - p0.x);
      const float o3 = ex * (p0.y - sy) - ey * (p0.x - sx);
      const float o4 = ex * (p1.y - sy) - ey * (p1.x - sx);
      const bool crosses = (o1 * o2 < 0.0f) && (o3 * o4 < 0.0f);
      const float d = crosses ? 0.0f : Min(Min(d_p0, d_p1), Min(d_a, d_b));
      best_swept[l] = Min(best_swept[l], d);
      best_end[l] = Min(best_end[l], d_p1);
    }
  }
  return {std::sqrt(ReduceMin(best_swept)), std::sqrt(ReduceMin(best_end))};
}

float SweptClearance(const World& world, Vec2 p0, Vec2 p1) {
  return SweptAndEndClearance(world, p0, p1).swept_m;
}

}  // namespace engine
