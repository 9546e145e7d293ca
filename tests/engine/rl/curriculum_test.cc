#include "engine/rl/curriculum.h"

#include <gtest/gtest.h>

namespace engine {
namespace {

TEST(Curriculum, WindowedSwitchNeedsAFullWindowAtTheThreshold) {
  Curriculum c(0.8f, 5);
  c.Record(true);
  c.Record(true);
  c.Record(true);
  c.Record(true);
  EXPECT_EQ(c.stage(), 1);  // 4/4 but the window is not full yet
  c.Record(false);          // 4/5 = 0.8
  EXPECT_EQ(c.stage(), 2);
  for (int i = 0; i < 10; ++i) c.Record(false);
  EXPECT_EQ(c.stage(), 2);  // never goes back
  EXPECT_DOUBLE_EQ(c.success_rate(), 0.0);
}

TEST(Curriculum, WindowForgetsOldFailures) {
  Curriculum c(0.8f, 5);
  for (int i = 0; i < 20; ++i) c.Record(false);
  for (int i = 0; i < 3; ++i) c.Record(true);
  EXPECT_EQ(c.stage(), 1);
  c.Record(true);  // last five: F T T T T = 0.8
  EXPECT_EQ(c.stage(), 2);
}

TEST(Curriculum, CumulativeRuleCountsEveryEpisode) {
  Curriculum c(0.8f, 0);  // the reference's rule
  for (int i = 0; i < 20; ++i) c.Record(false);
  for (int i = 0; i < 60; ++i) c.Record(true);
  EXPECT_EQ(c.stage(), 1);  // 60 / 80 = 0.75
  for (int i = 0; i < 20; ++i) c.Record(true);
  EXPECT_EQ(c.stage(), 2);  // 80 / 100 = 0.8
}

TEST(Curriculum, SerializeRoundTrip) {
  Curriculum a(0.8f, 5);
  for (bool s : {true, false, true, true}) a.Record(s);
  ByteWriter w;
  a.Serialize(&w);
  Curriculum b(0.8f, 5);
  ByteReader r(w.bytes().data(), w.bytes().size());
  ASSERT_TRUE(b.Deserialize(&r));
  EXPECT_EQ(b.episodes(), 4);
  EXPECT_DOUBLE_EQ(b.success_rate(), a.success_rate());
  a.Record(true);
  b.Record(true);
  EXPECT_EQ(a.stage(), b.stage());
  EXPECT_EQ(a.stage(), 2);
}

TEST(StartCurriculum, MovesOutOneStepPerWindowAtTheThreshold) {
  StartCurriculum c(/*window=*/4, /*success=*/0.75f, /*step=*/0.25f);
  EXPECT_EQ(c.level(), 0.0f);
  for (bool s : {true, true, false}) c.Record(s);
  EXPECT_EQ(c.level(), 0.0f);  // window not full
  c.Record(true);              // 3 of 4 = 0.75
  EXPECT_EQ(c.level(), 0.25f);
  // The next window is judged on its own episodes: 2 of 4 stays.
  for (bool s : {true, false, true, false}) c.Record(s);
  EXPECT_EQ(c.level(), 0.25f);
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 4; ++i) c.Record(true);
  EXPECT_EQ(c.level(), 1.0f);
  EXPECT_EQ(c.moves(), 4);
  for (int i = 0; i < 8; ++i) c.Record(true);
  EXPECT_EQ(c.level(), 1.0f);  // capped
}

TEST(StartCurriculum, NeverMovesBackAndLevelDoesNotDrift) {
  StartCurriculum c(1, 0.5f, 0.1f);
  for (int i = 0; i < 10; ++i) c.Record(true);
  EXPECT_EQ(c.level(), 1.0f);  // 10 x 0.1 summed in floats would be 1.0000001
  StartCurriculum d(2, 0.5f, 0.1f);
  d.Record(true);
  d.Record(true);
  for (int i = 0; i < 20; ++i) d.Record(false);
  EXPECT_FLOAT_EQ(d.level(), 0.1f);
}

TEST(StartCurriculum, SerializeRoundTripAndRefusesForeignBytes) {
  StartCurriculum a(5, 0.6f, 0.2f);
  for (bool s : {true, true, true, true, false, true, true}) a.Record(s);
  ByteWriter w;
  a.Serialize(&w);
  StartCurriculum b(5, 0.6f, 0.2f);
  ByteReader r(w.bytes().data(), w.bytes().size());
  ASSERT_TRUE(b.Deserialize(&r));
  EXPECT_EQ(b.level(), a.level());
  for (bool s : {true, true, false}) {
    a.Record(s);
    b.Record(s);
  }
  EXPECT_EQ(a.level(), b.level());
  EXPECT_FLOAT_EQ(a.level(), 0.4f);
  // Two episodes pending do not fit a window of 2.
  StartCurriculum small(2, 0.6f, 0.2f);
  ByteReader r2(w.bytes().data(), w.bytes().size());
  EXPECT_FALSE(small.Deserialize(&r2));
}

}  // namespace
}  // namespace engine
