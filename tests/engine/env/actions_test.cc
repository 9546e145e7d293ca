#include "engine/env/actions.h"

#include <cmath>

#include <gtest/gtest.h>

namespace engine {
namespace {

TEST(Actions, SpeedsAreExponentiallySpaced) {
  // (e^{1/3} - 1) / (e - 1) = 0.395612 / 1.718282 = 0.230237;
  // (e^{2/3} - 1) / (e - 1) = 0.947734 / 1.718282 = 0.551559 (the 0.5208 quoted in the notes
  // does not follow from the formula).
  EXPECT_NEAR(ActionSpeed(0, 1.0f), 0.230237f, 1e-5f);
  EXPECT_NEAR(ActionSpeed(1, 1.0f), 0.551559f, 1e-5f);
  EXPECT_FLOAT_EQ(ActionSpeed(2, 1.0f), 1.0f);
  EXPECT_NEAR(ActionSpeed(1, 2.0f), 1.103118f, 1e-5f);  // scales with v_max
}

TEST(Actions, IndexIsDirectionTimesThreePlusSpeed) {
  EXPECT_EQ(kNumActions, 12);
  const float v[3] = {ActionSpeed(0, 1.0f), ActionSpeed(1, 1.0f), ActionSpeed(2, 1.0f)};
  const float dir_x[4] = {1, 0, -1, 0};  // +x, +y, -x, -y
  const float dir_y[4] = {0, 1, 0, -1};
  for (int a = 0; a < kNumActions; ++a) {
    const Vec2 vel = ActionVelocity(a, 1.0f);
    EXPECT_FLOAT_EQ(vel.x, dir_x[a / 3] * v[a % 3]) << a;
    EXPECT_FLOAT_EQ(vel.y, dir_y[a / 3] * v[a % 3]) << a;
  }
  // Spot checks by hand.
  EXPECT_FLOAT_EQ(ActionVelocity(2, 1.0f).x, 1.0f);    // +x, full speed
  EXPECT_FLOAT_EQ(ActionVelocity(5, 1.0f).y, 1.0f);    // +y, full speed
  EXPECT_FLOAT_EQ(ActionVelocity(6, 1.0f).x, -v[0]);   // -x, slow
  EXPECT_FLOAT_EQ(ActionVelocity(10, 1.0f).y, -v[1]);  // -y, medium
}

}  // namespace
}  // namespace engine
