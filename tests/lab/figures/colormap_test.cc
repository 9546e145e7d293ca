#include "lab/figures/colormap.h"

#include <limits>

#include <gtest/gtest.h>

namespace figures {
namespace {

TEST(Viridis, EndpointsAndMiddle) {
  EXPECT_EQ(HexColor(Viridis(0.0)), "#440154");
  EXPECT_EQ(HexColor(Viridis(1.0)), "#fde725");
  EXPECT_EQ(HexColor(Viridis(0.5)), "#21908c");
  EXPECT_EQ(HexColor(Viridis(-3.0)), "#440154");  // clamped
  EXPECT_EQ(HexColor(Viridis(7.0)), "#fde725");
  EXPECT_EQ(HexColor(Viridis(std::numeric_limits<double>::quiet_NaN())), "#440154");
}

TEST(Viridis, LuminanceRisesMonotonically) {
  double previous = -1.0;
  for (int i = 0; i <= 200; ++i) {
    const double l = RelativeLuminance(Viridis(i / 200.0));
    EXPECT_GT(l, previous) << "t = " << i / 200.0;
    previous = l;
  }
  EXPECT_LT(RelativeLuminance(Viridis(0.0)), 0.05);  // dark end
  EXPECT_GT(RelativeLuminance(Viridis(1.0)), 0.7);   // light end
}

TEST(RelativeLuminance, BlackWhiteAndGreen) {
  EXPECT_DOUBLE_EQ(RelativeLuminance({0, 0, 0}), 0.0);
  EXPECT_NEAR(RelativeLuminance({1, 1, 1}), 1.0, 1e-12);
  EXPECT_NEAR(RelativeLuminance({0, 1, 0}), 0.7152, 1e-12);
  EXPECT_EQ(HexColor({1, 0.5, 0}), "#ff8000");
}

}  // namespace
}  // namespace figures
