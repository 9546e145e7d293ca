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

}  // namespace
}  // namespace engine
