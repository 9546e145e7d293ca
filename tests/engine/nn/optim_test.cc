#include "engine/nn/optim.h"

#include <vector>

#include <gtest/gtest.h>

#include "engine/nn/tensor.h"

namespace engine {
namespace {

// Owns the storage behind a ParamList so tests can set values and gradients directly.
struct Buffers {
  std::vector<std::vector<float>> values, grads;
  ParamList Params() {
    ParamList list;
    for (size_t i = 0; i < values.size(); ++i) {
      list.push_back({values[i].data(), grads[i].data(), static_cast<int64_t>(values[i].size())});
    }
    return list;
  }
};

TEST(Adam, TwoStepsMatchHandComputation) {
  // Two spans, so the per-span moment bookkeeping is exercised too.
  Buffers buf{{{1.0f, -2.0f}, {0.5f}}, {{0.1f, -0.2f}, {0.0f}}};
  AdamConfig config;
  config.lr = 0.1f;
  Adam adam(config, buf.Params());
  ASSERT_EQ(adam.m.size(), 2u);
  ASSERT_EQ(adam.m[0].size(), 2u);
  ASSERT_EQ(adam.v[1].size(), 1u);

  // Step 1: m_hat = g and v_hat = g^2, so each parameter moves by lr * g / (|g| + eps), i.e.
  // lr * sign(g) short of lr * eps / |g|: 1 - 0.1 * 0.1 / (0.1 + 1e-8) = 0.90000001. A zero
  // gradient gives m = 0 and no move.
  adam.Step();
  EXPECT_EQ(adam.step_count, 1);
  EXPECT_NEAR(buf.values[0][0], 0.90000001f, 1e-7);
  EXPECT_NEAR(buf.values[0][1], -1.90000000f, 1e-7);
  EXPECT_EQ(buf.values[1][0], 0.5f);
  // The moments carry the float betas: 1 - 0.999f is 0.00099998713, 1.3e-5 below 0.001 (torch's
  // Python betas are doubles, but b^t in the bias correction uses the same beta, so the step
  // agrees).
  EXPECT_NEAR(adam.m[0][0], 0.01f, 1e-8);
  EXPECT_NEAR(adam.v[0][1], 4e-5f, 4e-5 * 2e-5);

  // Step 2 with g = (0.3, 0.1, -0.4):
  //   m = 0.9 m + 0.1 g = (0.039, -0.008, -0.04)
  //   v = 0.999 v + 0.001 g^2 = (9.999e-5, 4.996e-5, 1.6e-4)
  //   bias corrections 1 - 0.9^2 = 0.19 and 1 - 0.999^2 = 0.001999
  //   p0 -= 0.1 * (0.039 / 0.19) / sqrt(9.999e-5 / 0.001999) = 0.1 * 0.205263 / 0.223652
  //   -> 0.90000001 - 0.0917781 = 0.8082219; likewise p1 = -1.8733663, p2 = 0.5744137.
  buf.grads = {{0.3f, 0.1f}, {-0.4f}};
  adam.Step();
  EXPECT_EQ(adam.step_count, 2);
  EXPECT_NEAR(buf.values[0][0], 0.808221902f, 2e-6);
  EXPECT_NEAR(buf.values[0][1], -1.873366303f, 2e-6);
  EXPECT_NEAR(buf.values[1][0], 0.574413680f, 2e-6);
  EXPECT_NEAR(adam.m[1][0], -0.04f, 4e-8);
  EXPECT_NEAR(adam.v[0][0], 9.999e-5f, 9.999e-5 * 2e-5);
}

TEST(Adam, FirstStepMovesByLearningRateTimesSign) {
  Buffers buf{{{0.0f, 0.0f, 0.0f}}, {{1e-3f, -50.0f, 3.0f}}};
  AdamConfig config;  // lr 2e-4
  Adam adam(config, buf.Params());
  adam.Step();
  // Exactly lr * g / (|g| + eps): eps still shows at |g| = 1e-3 (a 1e-5 relative shortfall).
  EXPECT_NEAR(buf.values[0][0], -2e-4 * 1e-3 / (1e-3 + 1e-8), 1e-10);
  EXPECT_NEAR(buf.values[0][1], 2e-4, 1e-10);
  EXPECT_NEAR(buf.values[0][2], -2e-4, 1e-10);
}

TEST(GradNorm, GlobalNormOverAllSpans) {
  Buffers buf{{{0.0f}, {0.0f}}, {{3.0f}, {-4.0f}}};
  EXPECT_FLOAT_EQ(GlobalGradNorm(buf.Params()), 5.0f);
}

TEST(GradNorm, ClipScalesNormFiveToHalf) {
  Buffers buf{{{0.0f}, {0.0f}}, {{3.0f}, {-4.0f}}};
  const float norm = ClipGradNorm(buf.Params(), 0.5f);
  EXPECT_FLOAT_EQ(norm, 5.0f);
  // scale = 0.5 / (5 + 1e-6)
  const float scale = 0.5f / (5.0f + 1e-6f);
  EXPECT_FLOAT_EQ(buf.grads[0][0], 3.0f * scale);
  EXPECT_FLOAT_EQ(buf.grads[1][0], -4.0f * scale);
  EXPECT_NEAR(GlobalGradNorm(buf.Params()), 0.5f, 1e-6);
}

TEST(GradNorm, ClipLeavesSmallGradientsUntouched) {
  Buffers buf{{{0.0f, 0.0f}}, {{0.3f, 0.4f}}};  // norm 0.5: scale 0.6 / 0.500001 > 1
  ClipGradNorm(buf.Params(), 0.6f);
  EXPECT_EQ(buf.grads[0][0], 0.3f);
  EXPECT_EQ(buf.grads[0][1], 0.4f);
}

TEST(GradNorm, ClipAtExactlyMaxNormFollowsTorch) {
  // torch scales whenever max_norm / (norm + 1e-6) < 1, so a norm equal to max_norm is still
  // multiplied by 0.5 / 0.500001.
  Buffers buf{{{0.0f, 0.0f}}, {{0.3f, 0.4f}}};
  ClipGradNorm(buf.Params(), 0.5f);
  EXPECT_LT(buf.grads[0][0], 0.3f);
  EXPECT_NEAR(buf.grads[0][0], 0.3f * 0.5f / 0.500001f, 1e-7);
}

TEST(TargetUpdate, SoftUpdateBlends) {
  Buffers src{{{1.0f, 2.0f}, {10.0f}}, {{0.0f, 0.0f}, {0.0f}}};
  Buffers dst{{{3.0f, -1.0f}, {0.0f}}, {{0.0f, 0.0f}, {0.0f}}};
  SoftUpdate(src.Params(), dst.Params(), 0.01f);
  // 0.01 * 1 + 0.99 * 3 = 2.98; 0.01 * 2 + 0.99 * -1 = -0.97; 0.01 * 10 = 0.1
  EXPECT_FLOAT_EQ(dst.values[0][0], 2.98f);
  EXPECT_FLOAT_EQ(dst.values[0][1], -0.97f);
  EXPECT_FLOAT_EQ(dst.values[1][0], 0.1f);
  EXPECT_EQ(src.values[0][0], 1.0f);  // the source is read only
}

// Spans larger than one 16k chunk and of odd sizes, with varied values and gradients.
Buffers MakeNet(float offset) {
  Buffers b;
  for (int size : {40000, 7, 16384, 513}) {
    std::vector<float> v(static_cast<size_t>(size)), g(static_cast<size_t>(size));
    for (int i = 0; i < size; ++i) {
      v[static_cast<size_t>(i)] = offset + 0.001f * static_cast<float>(i % 97) - 0.05f;
      g[static_cast<size_t>(i)] = 0.01f * static_cast<float>((i * 7919) % 211 - 105);
    }
    b.values.push_back(v);
    b.grads.push_back(g);
  }
  return b;
}

TEST(Adam, FusedStepWithSoftUpdateMatchesStepThenSoftUpdate) {
  Buffers online_a = MakeNet(0.0f), target_a = MakeNet(0.3f);
  Buffers online_b = MakeNet(0.0f), target_b = MakeNet(0.3f);
  Buffers online_c = MakeNet(0.0f), target_c = MakeNet(0.3f);
  Adam a(AdamConfig{}, online_a.Params()), b(AdamConfig{}, online_b.Params()),
      c(AdamConfig{}, online_c.Params());
  for (int step = 0; step < 3; ++step) {
    a.Step();
    SoftUpdate(online_a.Params(), target_a.Params(), 0.01f);
    b.StepWithSoftUpdate(target_b.Params(), 0.01f, 1);
    c.StepWithSoftUpdate(target_c.Params(), 0.01f, 2);
  }
  EXPECT_EQ(b.step_count, 3);
  for (size_t s = 0; s < online_a.values.size(); ++s) {
    for (size_t i = 0; i < online_a.values[s].size(); ++i) {
      // The same formula (a fused multiply-add may round the last bit differently) ...
      ASSERT_NEAR(online_b.values[s][i], online_a.values[s][i], 1e-6f) << s << " " << i;
      ASSERT_NEAR(target_b.values[s][i], target_a.values[s][i], 1e-6f) << s << " " << i;
      ASSERT_NEAR(b.v[s][i], a.v[s][i], 1e-9f);
      // ... and bit for bit the same on one thread and on two.
      ASSERT_EQ(online_c.values[s][i], online_b.values[s][i]) << s << " " << i;
      ASSERT_EQ(target_c.values[s][i], target_b.values[s][i]) << s << " " << i;
      ASSERT_EQ(c.m[s][i], b.m[s][i]);
    }
  }
  // The step moved the weights (a test of nothing would pass the comparisons above too).
  EXPECT_NE(online_b.values[0][5], MakeNet(0.0f).values[0][5]);
}

TEST(TargetUpdate, CopyParamsCopiesValuesNotGradients) {
  Buffers src{{{1.0f, 2.0f}, {3.0f}}, {{5.0f, 5.0f}, {5.0f}}};
  Buffers dst{{{0.0f, 0.0f}, {0.0f}}, {{0.0f, 0.0f}, {0.0f}}};
  CopyParams(src.Params(), dst.Params());
  EXPECT_EQ(dst.values, src.values);
  EXPECT_EQ(dst.grads[0][0], 0.0f);
}

}  // namespace
}  // namespace engine
