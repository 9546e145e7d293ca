#include "engine/env/world.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "engine/rng.h"

namespace engine {
namespace {

constexpr float kEps = 1e-5f;

World MakeTestWorld(float half_width_m, std::vector<Obstacle> obstacles) {
  World w;
  w.arena_half_width_m = half_width_m;
  w.obstacles = std::move(obstacles);
  w.BuildSegments();
  return w;
}

void ExpectLasers(const std::array<float, 4>& got, float px, float py, float nx, float ny) {
  EXPECT_NEAR(got[0], px, kEps) << "+x";
  EXPECT_NEAR(got[1], py, kEps) << "+y";
  EXPECT_NEAR(got[2], nx, kEps) << "-x";
  EXPECT_NEAR(got[3], ny, kEps) << "-y";
}

TEST(World, BuildSegmentsPutsWallsFirstAndPadsFarAway) {
  const World w =
      MakeTestWorld(4.0f, {MakeRect(1, 1, 1, 1), MakePolyline({{0, 0}, {1, 0}}, false)});
  EXPECT_EQ(w.n_segments, 4 + 4 + 1);
  ASSERT_EQ(w.ax.size(), 16u);
  ASSERT_EQ(w.by.size(), 16u);
  // Bottom wall, then counter-clockwise.
  EXPECT_EQ(w.ax[0], -4.0f);
  EXPECT_EQ(w.ay[0], -4.0f);
  EXPECT_EQ(w.bx[0], 4.0f);
  EXPECT_EQ(w.by[0], -4.0f);
  EXPECT_EQ(w.ax[3], -4.0f);
  EXPECT_EQ(w.ay[3], 4.0f);
  EXPECT_EQ(w.ax[4], 0.5f);  // first corner of the rectangle
  EXPECT_EQ(w.ay[4], 0.5f);
  EXPECT_EQ(w.bx[8], 1.0f);  // the polyline
  for (size_t i = 9; i < 16; ++i) {
    EXPECT_EQ(w.ax[i], w.bx[i]);  // degenerate
    EXPECT_EQ(w.ay[i], w.by[i]);
    EXPECT_GE(std::fabs(w.ax[i]), 1e5f);  // far away
  }
  // Exactly 16 real segments need no padding; 17 need a second block.
  EXPECT_EQ(MakeTestWorld(4, {MakeRect(0, 0, 1, 1), MakeRect(2, 2, 1, 1), MakeRect(-2, 2, 1, 1)})
                .ax.size(),
            16u);
  EXPECT_EQ(MakeTestWorld(4, {MakeRect(0, 0, 1, 1), MakeRect(2, 2, 1, 1), MakeRect(-2, 2, 1, 1),
                              MakePolyline({{0, 3}, {1, 3}}, false)})
                .ax.size(),
            32u);
}

TEST(CastLasers, EmptyArenaReadsTheWallsClippedToRange) {
  const World w = MakeTestWorld(4.0f, {});
  ExpectLasers(CastLasers(w, {0, 0}, 4.0f), 4, 4, 4, 4);  // walls exactly at range
  // The -x wall (5 m) and the -y wall (4.5 m) are beyond the 4 m range.
  ExpectLasers(CastLasers(w, {1, 0.5f}, 4.0f), 3, 3.5f, 4, 4);
  ExpectLasers(CastLasers(w, {1, 0.5f}, 2.0f), 2, 2, 2, 2);
  const World small = MakeTestWorld(2.0f, {});
  ExpectLasers(CastLasers(small, {0.5f, -1}, 4.0f), 1.5f, 3, 2.5f, 1);
}

TEST(CastLasers, BoxAtKnownDistance) {
  const World w = MakeTestWorld(4.0f, {MakeRect(2, 0, 1, 1), MakeRect(0, 1.5f, 1, 1)});
  ExpectLasers(CastLasers(w, {0, 0}, 4.0f), 1.5f, 1.0f, 4, 4);
  // From inside the first box the beams hit its own walls.
  ExpectLasers(CastLasers(w, {2, 0.1f}, 4.0f), 0.5f, 0.4f, 0.5f, 0.6f);
}

TEST(CastLasers, BeamThroughACornerHits) {
  // Square x in [1, 2], y in [0, 1]. A beam along y = 0 runs on the bottom edge (parallel, not a
  // hit) and meets the left edge exactly at its end (1, 0).
  const World w = MakeTestWorld(4.0f, {MakeRect(1.5f, 0.5f, 1, 1)});
  EXPECT_NEAR(CastLasers(w, {0, 0}, 4.0f)[0], 1.0f, kEps);
  EXPECT_NEAR(CastLasers(w, {0, 1}, 4.0f)[0], 1.0f, kEps);
  // 0.5 mm beyond the corner is inside the 1e-3 tolerance of a 1 m edge; 1 cm is a miss.
  EXPECT_NEAR(CastLasers(w, {0, 1.0005f}, 4.0f)[0], 1.0f, kEps);
  EXPECT_NEAR(CastLasers(w, {0, 1.01f}, 4.0f)[0], 4.0f, kEps);
  // A diamond's vertex (1.5, 0): the rotated corners are not exactly on y = 0, the tolerance
  // keeps the beam from slipping between the two edges.
  const World d = MakeTestWorld(4.0f, {MakeRotatedRect(2, 0, std::sqrt(0.5f), std::sqrt(0.5f),
                                                       static_cast<float>(M_PI / 4))});
  EXPECT_NEAR(CastLasers(d, {0, 0}, 4.0f)[0], 1.5f, 1e-4f);
  EXPECT_NEAR(CastLasers(d, {3, 0}, 4.0f)[2], 0.5f, 1e-4f);
}

TEST(ClearanceAt, HandComputed) {
  EXPECT_NEAR(ClearanceAt(MakeTestWorld(4.0f, {}), {1, 0.5f}), 3.0f, kEps);
  const World w = MakeTestWorld(4.0f, {MakeRect(2, 0, 1, 1)});
  EXPECT_NEAR(ClearanceAt(w, {0, 0}), 1.5f, kEps);
  EXPECT_NEAR(ClearanceAt(w, {2.8f, 0.9f}), 0.5f, kEps);   // corner (2.5, 0.5): 0.3-0.4-0.5
  EXPECT_NEAR(ClearanceAt(w, {2, 0.1f}), 0.4f, kEps);      // inside: the top edge
  EXPECT_NEAR(ClearanceAt(w, {3.9f, -3.5f}), 0.1f, kEps);  // the +x wall
}

TEST(SweptClearance, HandComputed) {
  EXPECT_NEAR(SweptClearance(MakeTestWorld(4.0f, {}), {0, 0}, {1, 0}), 3.0f, kEps);
  const World wall = MakeTestWorld(4.0f, {MakePolyline({{1, -1}, {1, 1}}, false)});
  EXPECT_EQ(SweptClearance(wall, {0, 0}, {2, 0}), 0.0f);                // crosses
  EXPECT_NEAR(SweptClearance(wall, {0, 0}, {0.5f, 0}), 0.5f, kEps);     // stops short
  EXPECT_NEAR(SweptClearance(wall, {0, 0}, {1, 0}), 0.0f, kEps);        // ends on it
  EXPECT_NEAR(SweptClearance(wall, {0, 1.5f}, {2, 1.5f}), 0.5f, kEps);  // passes its end
  const World rail = MakeTestWorld(4.0f, {MakePolyline({{-1, 0.3f}, {1, 0.3f}}, false)});
  EXPECT_NEAR(SweptClearance(rail, {-0.5f, 0}, {0.5f, 0}), 0.3f, kEps);  // parallel
  // The end of a segment pointing at the middle of the move: both ends of the move are far
  // (sqrt(0.5^2 + 0.2^2) = 0.539) but the path passes 0.2 m from it.
  const World post = MakeTestWorld(4.0f, {MakePolyline({{0.5f, 0.2f}, {0.5f, 1}}, false)});
  EXPECT_NEAR(SweptClearance(post, {0, 0}, {1, 0}), 0.2f, kEps);
  EXPECT_NEAR(ClearanceAt(post, {1, 0}), std::sqrt(0.29f), kEps);
  // A zero-length move is the clearance of the point.
  EXPECT_NEAR(SweptClearance(post, {0.5f, 0}, {0.5f, 0}), 0.2f, kEps);
}

// The vectorised kernels against the scalar reference functions on random worlds.
class KernelsVsScalar : public ::testing::Test {
 protected:
  void SetUp() override {
    Rng rng(12345);
    auto u = [&](float lo, float hi) { return static_cast<float>(rng.Uniform(lo, hi)); };
    for (int w = 0; w < 10; ++w) {
      std::vector<Obstacle> obstacles;
      const int n = static_cast<int>(rng.UniformInt(0, 24));
      for (int i = 0; i < n; ++i) {
        if (rng.UniformInt(0, 1) == 0) {
          obstacles.push_back(
              MakeRotatedRect(u(-3, 3), u(-3, 3), u(0.1f, 1), u(0.1f, 1), u(0, 3.2f)));
        } else {
          obstacles.push_back(MakePolyline({{u(-4, 4), u(-4, 4)}, {u(-4, 4), u(-4, 4)}}, false));
        }
      }
      worlds_.push_back(MakeTestWorld(4.0f, obstacles));
      std::vector<Segment> segments;
      AppendSegments(MakePolyline({{-4, -4}, {4, -4}, {4, 4}, {-4, 4}}, true), &segments);
      for (const Obstacle& o : obstacles) AppendSegments(o, &segments);
      segments_.push_back(segments);
    }
    for (int i = 0; i < 3000; ++i) points_.push_back({u(-3.99f, 3.99f), u(-3.99f, 3.99f)});
    for (int i = 0; i < 3000; ++i) moves_.push_back({u(-0.5f, 0.5f), u(-0.5f, 0.5f)});
  }
  std::vector<World> worlds_;
  std::vector<std::vector<Segment>> segments_;
  std::vector<Vec2> points_;
  std::vector<Vec2> moves_;
};

TEST_F(KernelsVsScalar, ClearanceAt) {
  for (size_t w = 0; w < worlds_.size(); ++w) {
    ASSERT_EQ(worlds_[w].n_segments, static_cast<int>(segments_[w].size()));
    for (Vec2 p : points_) {
      float expected = 1e9f;
      for (const Segment& s : segments_[w])
        expected = std::min(expected, PointSegmentDistance(p, s));
      ASSERT_NEAR(ClearanceAt(worlds_[w], p), expected, 1e-5f + 1e-5f * expected);
    }
  }
}

TEST_F(KernelsVsScalar, SweptClearance) {
  for (size_t w = 0; w < worlds_.size(); ++w) {
    for (size_t i = 0; i < points_.size(); ++i) {
      const Vec2 p0 = points_[i];
      const Vec2 p1{p0.x + moves_[i].x, p0.y + moves_[i].y};
      float expected = 1e9f;
      for (const Segment& s : segments_[w])
        expected = std::min(expected, SegmentSegmentDistance({p0, p1}, s));
      ASSERT_NEAR(SweptClearance(worlds_[w], p0, p1), expected, 1e-5f + 1e-5f * expected);
    }
  }
}

TEST_F(KernelsVsScalar, CastLasers) {
  const Vec2 dirs[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  int hits_short_of_range = 0;
  for (size_t w = 0; w < worlds_.size(); ++w) {
    for (Vec2 p : points_) {
      const std::array<float, 4> got = CastLasers(worlds_[w], p, 4.0f);
      for (int k = 0; k < 4; ++k) {
        float expected = 4.0f;
        for (const Segment& s : segments_[w]) {
          const float t = RaySegmentDistance(p, dirs[k], s);
          if (t >= 0.0f) expected = std::min(expected, t);
        }
        ASSERT_NEAR(got[k], expected, 1e-4f) << "beam " << k << " at " << p.x << ", " << p.y;
        hits_short_of_range += expected < 4.0f;
      }
    }
  }
  EXPECT_GT(hits_short_of_range, 10000);  // the comparison is not all empty beams
}

}  // namespace
}  // namespace engine
