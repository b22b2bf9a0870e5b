#include "worker/a2c.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace mcsweep {
namespace {

// The actor's loss as a function of its head's two raw outputs.
double ActorLoss(double action, double mean, double raw_std, double advantage, double entropy) {
  const double std = GaussianHead::Std(raw_std);
  const double h = std::log(std) + 0.5 * std::log(2 * M_PI * M_E);
  return -advantage * GaussianHead::LogProb(action, mean, std) - entropy * h;
}

TEST(GaussianHeadTest, LogProbIsTheNormalDensity) {
  EXPECT_NEAR(GaussianHead::LogProb(0.0, 0.0, 1.0), -0.5 * std::log(2 * M_PI), 1e-15);
  EXPECT_NEAR(std::exp(GaussianHead::LogProb(1.3, 0.5, 0.4)),
              std::exp(-0.5 * 4.0) / (0.4 * std::sqrt(2 * M_PI)), 1e-15);
}

TEST(GaussianHeadTest, StdIsPositiveAndBoundedAwayFromZero) {
  EXPECT_GE(GaussianHead::Std(-1000), GaussianHead::kMinStd);
  EXPECT_NEAR(GaussianHead::Std(0), std::log(2.0) + GaussianHead::kMinStd, 1e-15);
  EXPECT_NEAR(GaussianHead::Std(50), 50 + GaussianHead::kMinStd, 1e-9);
}

TEST(GaussianHeadTest, LossGradientMatchesFiniteDifferences) {
  const double cases[][5] = {
      // action, mean, raw_std, advantage, entropy
      {0.3, -0.2, 0.1, 1.5, 0.0},
      {-1.7, 0.4, -2.0, -0.7, 0.0},
      {0.0, 0.0, 1.5, 2.0, 0.01},
      {2.5, 1.0, -0.5, 0.3, 0.5},
  };
  constexpr double kH = 1e-6;
  for (const auto& c : cases) {
    double d_mean, d_raw;
    GaussianHead::LossGrad(c[0], c[1], c[2], c[3], c[4], &d_mean, &d_raw);
    const double num_mean = (ActorLoss(c[0], c[1] + kH, c[2], c[3], c[4]) -
                             ActorLoss(c[0], c[1] - kH, c[2], c[3], c[4])) /
                            (2 * kH);
    const double num_raw = (ActorLoss(c[0], c[1], c[2] + kH, c[3], c[4]) -
                            ActorLoss(c[0], c[1], c[2] - kH, c[3], c[4])) /
                           (2 * kH);
    EXPECT_NEAR(d_mean, num_mean, 1e-6 * std::max(1.0, std::fabs(num_mean)));
    EXPECT_NEAR(d_raw, num_raw, 1e-6 * std::max(1.0, std::fabs(num_raw)));
  }
}

TEST(A2cTest, DefaultsAreThePapersTableFour) {
  auto info = FindTrainer("a2c");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ((*info)->environment, "MountainCarContinuous-v0");
  auto params = ResolveParams("a2c", (*info)->params, {});
  ASSERT_TRUE(params.ok());
  const A2cConfig c = A2cConfig::FromParams(*params);
  EXPECT_EQ(c.actor_lr, 1e-4);
  EXPECT_EQ(c.critic_lr, 5e-3);
  EXPECT_EQ(c.gamma, 0.99);
  EXPECT_EQ(c.actor_hidden, (std::vector<int>{40, 40}));
  EXPECT_EQ(c.critic_hidden, (std::vector<int>{400, 400}));
  EXPECT_EQ(c.entropy, 0.0);
  EXPECT_FALSE(c.scale_inputs);
  EXPECT_FALSE(c.clip_actions);
  EXPECT_FALSE(c.tanh_actions);
  EXPECT_FALSE(c.lr_linear);
  EXPECT_EQ(params->Int("episodes"), 1000);
  EXPECT_EQ(c.max_steps, 1000);
}

TEST(A2cTest, NetworksHaveThePapersShapes) {
  A2cConfig c;
  A2c a2c(c, 1);
  EXPECT_EQ(a2c.actor().num_params(), 2 * 40 + 40 + 40 * 40 + 40 + 40 * 2 + 2);
  EXPECT_EQ(a2c.critic().num_params(), 2 * 400 + 400 + 400 * 400 + 400 + 400 + 1);
}

TEST(A2cTest, SameSeedSameEpisodesBitForBit) {
  A2cConfig c;
  c.critic_hidden = {32, 32};
  c.max_steps = 300;
  A2c a(c, 9), b(c, 9);
  for (int i = 0; i < 2; ++i) {
    const EpisodeResult ra = a.TrainEpisode(), rb = b.TrainEpisode();
    EXPECT_EQ(ra.total_reward, rb.total_reward);
    EXPECT_EQ(ra.steps, rb.steps);
  }
  EXPECT_EQ(a.actor().params(), b.actor().params());
}

TEST(A2cTest, EveryStepUpdatesBothNetworks) {
  A2cConfig c;
  c.critic_hidden = {16};
  A2c a2c(c, 2);
  const auto actor = a2c.actor().params(), critic = a2c.critic().params();
  a2c.TrainStep();
  EXPECT_NE(a2c.actor().params(), actor);
  EXPECT_NE(a2c.critic().params(), critic);
}

// The environment charges 0.1 a^2 a step on the action it is given (and adds 100 at the goal):
// unclipped, the policy's noise (std softplus(0) = 0.69 at first) pays for force it cannot apply;
// clipped, no step costs more than 0.1.
TEST(A2cTest, ClippedActionsNeverPayForForceBeyondTheRange) {
  for (const bool clip : {false, true}) {
    A2cConfig c;
    c.critic_hidden = {16};
    c.clip_actions = clip;
    A2c a2c(c, 3);
    double costliest = 0;
    for (int i = 0; i < 2000; ++i) {
      const StepResult step = a2c.TrainStep();
      if (!step.terminated) costliest = std::min(costliest, step.reward);
    }
    if (clip) {
      EXPECT_GE(costliest, -0.1 - 1e-12);
    } else {
      EXPECT_LT(costliest, -0.2);  // some sampled |a| above 1.4
    }
  }
}

// Squashed, every applied action is inside (-1, 1) and smaller means cost less: the mean action
// is tanh of the mean, and the run is not the clipped one.
TEST(A2cTest, TanhActionsSquashWhatTheEnvironmentGets) {
  A2cConfig squashed, clipped;
  squashed.critic_hidden = clipped.critic_hidden = {16};
  squashed.tanh_actions = true;
  clipped.clip_actions = true;
  A2c a(squashed, 3), b(clipped, 3);
  double costliest = 0;
  int full = 0;  // steps charged the full 0.1 of |a| = 1
  for (int i = 0; i < 2000; ++i) {
    const StepResult sa = a.TrainStep(), sb = b.TrainStep();
    if (!sa.terminated) costliest = std::min(costliest, sa.reward);
    if (!sb.terminated && sb.reward == -0.1) ++full;
  }
  EXPECT_GT(costliest, -0.1);
  EXPECT_GT(full, 20);  // clipped, every sampled action past 1 pays the full 0.1
  EXPECT_NE(a.actor().params(), b.actor().params());
  const CarState s{-0.5, 0.01};
  Mlp<float>::Matrix in(2, 1);
  in << static_cast<float>(s.position), static_cast<float>(s.velocity);
  const double mean = a.actor().Forward(in)(0, 0);
  EXPECT_DOUBLE_EQ(a.MeanAction(s), std::tanh(mean));
}

TEST(A2cTest, LinearLearningRatesFallOverTheRunsEpisodes) {
  A2cConfig c;
  c.critic_hidden = {16};
  c.max_steps = 50;
  c.lr_linear = true;
  c.episodes = 5;
  A2c a2c(c, 2);
  for (int e = 0; e < 5; ++e) {
    a2c.TrainEpisode();
    EXPECT_FLOAT_EQ(a2c.actor_lr(), 1e-4 * (1.0 - e / 5.0)) << e;
    EXPECT_FLOAT_EQ(a2c.critic_lr(), 5e-3 * (1.0 - e / 5.0)) << e;
  }
}

// A strong entropy bonus widens the policy's standard deviation step after step; with max_std the
// actor's loss stops widening it at the cap, a soft one: Adam's momentum carries it a little past.
TEST(A2cTest, MaxStdStopsTheEntropyBonusWideningThePolicy) {
  auto std_at_start = [](A2c& a2c) {
    A2c::Matrix s(2, 1);
    s << -0.5f, 0.0f;
    return GaussianHead::Std(a2c.actor().Forward(s)(1, 0));
  };
  double widest[2] = {0, 0};
  for (const bool capped : {false, true}) {
    A2cConfig c;
    c.critic_hidden = {16};
    c.scale_inputs = true;
    c.entropy = 5.0;
    c.actor_lr = 1e-4;
    c.max_std = capped ? 1.0 : 0.0;
    A2c a2c(c, 4);
    for (int i = 0; i < 1500; ++i) {
      a2c.TrainStep();
      widest[capped] = std::max(widest[capped], std_at_start(a2c));
    }
  }
  EXPECT_GT(widest[false], 3.0);  // 5.7
  EXPECT_LT(widest[true], 1.5);   // 1.28
}

// A good setting (inputs scaled, an entropy bonus) learns to reach the goal within a short run;
// without the bonus the same seed settles on doing nothing, the paper's figure 9.
TEST(A2cTest, GoodSettingLearnsToReachTheGoalInAShortRun) {
  A2cConfig good;
  good.scale_inputs = true;
  good.entropy = 0.1;
  A2c a2c(good, 6);
  int goals = 0;
  for (int e = 0; e < 20; ++e) {
    const EpisodeResult r = a2c.TrainEpisode();
    if (r.reached_goal) {
      ++goals;
      EXPECT_GT(r.total_reward, 0.0);  // the +100 outweighs the energy spent
    }
  }
  EXPECT_GE(goals, 10);
}

TEST(A2cTest, WithoutExplorationBonusItSettlesOnDoingNothing) {
  // The paper's finding, over seeds: a single seed can still stumble onto the goal early.
  A2cConfig c;
  c.scale_inputs = true;
  int settled = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    A2c a2c(c, seed);
    EpisodeResult r;
    for (int e = 0; e < 12; ++e) r = a2c.TrainEpisode();
    // Almost no energy spent: the car barely moves.
    if (!r.reached_goal && r.total_reward > -1.0) ++settled;
  }
  EXPECT_GE(settled, 4);
}

}  // namespace
}  // namespace mcsweep
