#include "engine/env/geometry.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace engine {
namespace {

constexpr float kEps = 1e-5f;

void ExpectPoint(Vec2 p, float x, float y) {
  EXPECT_NEAR(p.x, x, kEps);
  EXPECT_NEAR(p.y, y, kEps);
}

TEST(Geometry, MakeRectHasFourCornersCounterClockwise) {
  const Obstacle r = MakeRect(1.0f, 2.0f, 0.5f, 0.4f);
  ASSERT_EQ(r.points.size(), 4u);
  EXPECT_TRUE(r.closed);
  ExpectPoint(r.points[0], 0.75f, 1.8f);
  ExpectPoint(r.points[1], 1.25f, 1.8f);
  ExpectPoint(r.points[2], 1.25f, 2.2f);
  ExpectPoint(r.points[3], 0.75f, 2.2f);
}

TEST(Geometry, MakeRotatedRectRotatesAboutItsCentre) {
  // A 2 x 1 rectangle at (1, 1) turned by 90 degrees becomes 1 wide and 2 tall.
  const Obstacle r = MakeRotatedRect(1.0f, 1.0f, 2.0f, 1.0f, static_cast<float>(M_PI / 2));
  ASSERT_EQ(r.points.size(), 4u);
  ExpectPoint(r.points[0], 1.5f, 0.0f);  // (-1, -0.5) rotated -> (0.5, -1)
  ExpectPoint(r.points[1], 1.5f, 2.0f);
  ExpectPoint(r.points[2], 0.5f, 2.0f);
  ExpectPoint(r.points[3], 0.5f, 0.0f);
}

TEST(Geometry, AppendSegmentsClosedGivesNOpenGivesNMinusOne) {
  std::vector<Segment> segments;
  AppendSegments(MakeRect(0.0f, 0.0f, 1.0f, 1.0f), &segments);
  ASSERT_EQ(segments.size(), 4u);
  ExpectPoint(segments[3].a, -0.5f, 0.5f);  // the closing edge returns to the first corner
  ExpectPoint(segments[3].b, -0.5f, -0.5f);
  AppendSegments(MakePolyline({{0, 0}, {1, 0}, {1, 1}}, false), &segments);
  EXPECT_EQ(segments.size(), 6u);
  AppendSegments(MakePolyline({{0, 0}, {1, 0}, {1, 1}}, true), &segments);
  EXPECT_EQ(segments.size(), 9u);
  AppendSegments(MakePolyline({}, true), &segments);
  EXPECT_EQ(segments.size(), 9u);
}

TEST(Geometry, PointSegmentDistanceProjectsOrClampsToAnEnd) {
  const Segment s{{0, 0}, {2, 0}};
  EXPECT_NEAR(PointSegmentDistance({1, 0.5f}, s), 0.5f, kEps);  // perpendicular foot inside
  EXPECT_NEAR(PointSegmentDistance({3, 0}, s), 1.0f, kEps);     // beyond b
  EXPECT_NEAR(PointSegmentDistance({-3, 4}, s), 5.0f, kEps);    // beyond a: 3-4-5
  EXPECT_NEAR(PointSegmentDistance({1, 0}, s), 0.0f, kEps);
  const Segment point{{1, 1}, {1, 1}};  // degenerate: distance to the point
  EXPECT_NEAR(PointSegmentDistance({4, 5}, point), 5.0f, kEps);
}

TEST(Geometry, SegmentSegmentDistance) {
  const Segment s{{0, 0}, {2, 0}};
  EXPECT_EQ(SegmentSegmentDistance(s, {{1, -1}, {1, 1}}), 0.0f);               // crossing
  EXPECT_NEAR(SegmentSegmentDistance(s, {{1, 0}, {1, 1}}), 0.0f, kEps);        // T touching
  EXPECT_NEAR(SegmentSegmentDistance(s, {{0, 0.3f}, {2, 0.3f}}), 0.3f, kEps);  // parallel
  EXPECT_NEAR(SegmentSegmentDistance(s, {{3, 0}, {5, 0}}), 1.0f, kEps);        // collinear gap
  EXPECT_NEAR(SegmentSegmentDistance(s, {{1, 0}, {3, 0}}), 0.0f, kEps);        // collinear overlap
  // An end of the second segment is closest to the middle of the first.
  EXPECT_NEAR(SegmentSegmentDistance(s, {{1, 0.2f}, {1, 3}}), 0.2f, kEps);
  EXPECT_NEAR(SegmentSegmentDistance({{1, 0.2f}, {1, 3}}, s), 0.2f, kEps);  // symmetric
  // Skew, no crossing: the closest pair is the end (2, 0) and the end (3, 1).
  EXPECT_NEAR(SegmentSegmentDistance(s, {{3, 1}, {3, 5}}), std::sqrt(2.0f), kEps);
}

TEST(Geometry, RaySegmentDistance) {
  const Segment wall{{2, -1}, {2, 1}};
  EXPECT_NEAR(RaySegmentDistance({0, 0}, {1, 0}, wall), 2.0f, kEps);
  EXPECT_LT(RaySegmentDistance({0, 0}, {-1, 0}, wall), 0.0f);  // behind the origin
  EXPECT_LT(RaySegmentDistance({0, 2}, {1, 0}, wall), 0.0f);   // passes above it
  EXPECT_NEAR(RaySegmentDistance({0, 0}, {0, 1}, {{-1, 1}, {1, 1}}), 1.0f, kEps);
  EXPECT_LT(RaySegmentDistance({0, 0}, {1, 0}, {{1, 0}, {3, 0}}), 0.0f);  // parallel: missed
  // Through an end point exactly, and just beyond it within the 1e-3 parameter tolerance (the
  // wall is 2 m long, so 1e-3 of it is 2 mm).
  EXPECT_NEAR(RaySegmentDistance({0, 1}, {1, 0}, wall), 2.0f, kEps);
  EXPECT_NEAR(RaySegmentDistance({0, 1.001f}, {1, 0}, wall), 2.0f, kEps);
  EXPECT_LT(RaySegmentDistance({0, 1.01f}, {1, 0}, wall), 0.0f);
}

}  // namespace
}  // namespace engine
