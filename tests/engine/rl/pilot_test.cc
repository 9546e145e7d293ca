#include "engine/rl/pilot.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace engine {
namespace {

IqnNet TinyIqn() {
  NetSpec spec;
  spec.hidden = 16;
  spec.n_cos = 8;
  IqnNet net(spec);
  Rng rng(12);
  net.Init(&rng);
  return net;
}

const Observation kObs = {0.2f, -2.0f, 5.1f, 1.5f, 3.0f, 0.8f, 0.4f};

TEST(Pilot, DecisionIsTheArgmaxOfCvarMeansOverTheSampledTaus) {
  IqnNet net = TinyIqn();
  PilotConfig pc;
  pc.k_policy = 16;
  pc.alpha = 0.3f;
  Pilot pilot(&net, pc);
  Rng rng(4), replay(4);
  const Decision d = pilot.Decide(kObs, &rng);
  // Recompute by hand: the same taus, a separate forward.
  Matrix state(1, 7), taus(1, 16);
  for (int i = 0; i < 7; ++i) state(0, i) = kObs[i];
  for (int j = 0; j < 16; ++j) taus(0, j) = 0.3f * replay.Uniform01f();
  IqnWorkspace ws;
  net.Forward(state, taus, &ws);
  int best = 0;
  for (int a = 0; a < kNumActions; ++a) {
    const float mean = ws.quantiles.col(a).mean();
    EXPECT_NEAR(d.q[a], mean, 1e-5f);
    if (mean > ws.quantiles.col(best).mean()) best = a;
  }
  EXPECT_EQ(d.action, best);
  EXPECT_FLOAT_EQ(d.alpha, 0.3f);
  const Vec2 v = ActionVelocity(best, 1.0f);
  EXPECT_EQ(d.velocity_mps.x, v.x);
  EXPECT_EQ(d.velocity_mps.y, v.y);
  EXPECT_TRUE(d.finite);
}

TEST(Pilot, RtvIsComputedOnTheChosenActionsQuantilesAtFixedTaus) {
  IqnNet net = TinyIqn();
  PilotConfig pc;
  pc.k_policy = 8;
  Pilot pilot(&net, pc);
  Rng rng(1);
  const Decision d = pilot.Decide(kObs, &rng);
  ASSERT_EQ(d.taus, RtvTaus(16));
  ASSERT_EQ(d.quantiles.size(), 12u * 8u);
  Matrix state(1, 7), taus(1, 8);
  for (int i = 0; i < 7; ++i) state(0, i) = kObs[i];
  for (int j = 0; j < 8; ++j) taus(0, j) = d.taus[j];
  IqnWorkspace ws;
  net.Forward(state, taus, &ws);
  float q[8];
  for (int j = 0; j < 8; ++j) {
    q[j] = ws.quantiles(j, d.action);
    EXPECT_NEAR(d.quantiles[d.action * 8 + j], q[j], 1e-5f);
  }
  EXPECT_NEAR(d.rtv, Rtv(q, 16, RtvFormula::kPaper), 1e-5f);
}

TEST(Pilot, ArtFeedsRtvIntoEwafAndResetsPerEpisode) {
  IqnNet net = TinyIqn();
  PilotConfig pc;
  pc.k_policy = 8;
  pc.adaptive = true;
  Pilot pilot(&net, pc);
  EwafAdapter shadow(pc.ewaf);
  Rng rng(2);
  Observation obs = kObs;
  for (int t = 0; t < 10; ++t) {
    obs[1] += 0.3f;
    obs[4] -= 0.25f;
    const Decision d = pilot.Decide(obs, &rng);
    EXPECT_FLOAT_EQ(d.alpha, shadow.alpha());
    shadow.Update(d.rtv);
    EXPECT_FLOAT_EQ(d.next_alpha, shadow.alpha());
  }
  pilot.ResetEpisode();
  EXPECT_NEAR(pilot.alpha(), 0.99778f, 1e-5f);
  pilot.set_fixed_alpha(0.5f);
  EXPECT_FLOAT_EQ(pilot.alpha(), 0.5f);
}

TEST(Pilot, DqnPicksTheLargestQ) {
  NetSpec spec;
  spec.hidden = 16;
  DqnNet net(spec);
  Rng init(3);
  net.Init(&init);
  Pilot pilot(&net, PilotConfig{});
  Rng rng(0);
  const Decision d = pilot.Decide(kObs, &rng);
  Matrix state(1, 7);
  for (int i = 0; i < 7; ++i) state(0, i) = kObs[i];
  DqnWorkspace ws;
  net.Forward(state, &ws);
  Eigen::Index best;
  ws.q.row(0).maxCoeff(&best);
  EXPECT_EQ(d.action, best);
  EXPECT_TRUE(d.quantiles.empty());
}

TEST(Pilot, FlagsNonFiniteDecisions) {
  IqnNet net = TinyIqn();
  net.out.bias(0, 3) = std::nanf("");
  PilotConfig pc;
  pc.k_policy = 4;
  Pilot pilot(&net, pc);
  Rng rng(0);
  EXPECT_FALSE(pilot.Decide(kObs, &rng).finite);
}

// A network whose input is three observations long: Decide() stacks the last three, newest
// first, with the episode's first observation in every slot at its start.
TEST(Pilot, HistoryNetworkSeesTheLastObservationsNewestFirst) {
  NetSpec spec;
  spec.hidden = 16;
  spec.n_cos = 8;
  spec.obs_dim = 3 * kObsDim;
  IqnNet net(spec);
  Rng init(5);
  net.Init(&init);
  PilotConfig pc;
  pc.k_policy = 8;
  Pilot pilot(&net, pc);
  Pilot by_hand(&net, pc);
  ASSERT_EQ(pilot.input_dim(), 3 * kObsDim);
  std::vector<Observation> seq(4, kObs);
  for (int t = 0; t < 4; ++t) seq[t][0] += 0.1f * static_cast<float>(t + 1);
  auto stacked = [&](int t) {  // [o_t, o_t-1, o_t-2], clamped at the first step
    std::vector<float> in;
    for (int back = 0; back < 3; ++back) {
      const Observation& o = seq[std::max(0, t - back)];
      in.insert(in.end(), o.begin(), o.end());
    }
    return in;
  };
  for (int episode = 0; episode < 2; ++episode) {
    pilot.ResetEpisode();
    for (int t = 0; t < 4; ++t) {
      Rng a(30 + t), b(30 + t);
      const Decision d = pilot.Decide(seq[t], &a);
      const std::vector<float> in = stacked(t);
      const Decision e = by_hand.DecideOnInput(in.data(), &b);
      EXPECT_EQ(d.q, e.q) << "episode " << episode << " step " << t;
    }
  }
  // The history matters: the same last observation after a different past decides differently.
  pilot.ResetEpisode();
  Rng a(7), b(7);
  const Decision fresh = pilot.Decide(seq[3], &a);
  const std::vector<float> in = stacked(3);
  EXPECT_NE(fresh.q, by_hand.DecideOnInput(in.data(), &b).q);
}

}  // namespace
}  // namespace engine
