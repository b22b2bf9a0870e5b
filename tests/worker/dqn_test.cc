#include "worker/dqn.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace mcsweep {
namespace {

DqnConfig Small() {
  DqnConfig c;
  c.max_steps = 200;
  return c;
}

TEST(DqnTest, DefaultsAreThePapersTableThree) {
  auto info = FindTrainer("dqn");
  ASSERT_TRUE(info.ok());
  auto params = ResolveParams("dqn", (*info)->params, {});
  ASSERT_TRUE(params.ok());
  const DqnConfig c = DqnConfig::FromParams(*params);
  EXPECT_EQ(c.lr, 0.001);
  EXPECT_EQ(c.gamma, 0.99);
  EXPECT_EQ(c.epsilon, 0.5);
  EXPECT_EQ(c.epsilon_decay, 0.002);
  EXPECT_EQ(c.epsilon_min, 0.01);
  EXPECT_EQ(c.hidden, (std::vector<int>{24, 48}));
  EXPECT_EQ(c.batch_size, 120);
  EXPECT_EQ(c.replay_size, 20000);
  EXPECT_EQ(c.target_update, 0);
  EXPECT_FALSE(c.double_dqn);
  EXPECT_FALSE(c.huber);
  EXPECT_EQ(c.gradient_steps, 1);
  EXPECT_EQ(c.exploration_steps, 0);
  EXPECT_EQ(c.max_grad_norm, 0);
  EXPECT_FALSE(c.scale_inputs);
  EXPECT_FALSE(c.lr_linear);
  EXPECT_EQ(params->Int("episodes"), 5000);
  EXPECT_EQ(c.max_steps, 1000);
  EXPECT_EQ(c.eval.every, 0);
}

TEST(DqnTest, NetworkIsTwoTwentyFourFortyEightThree) {
  Dqn dqn(Small(), 1);
  EXPECT_EQ(dqn.network().num_params(), 2 * 24 + 24 + 24 * 48 + 48 + 48 * 3 + 3);
}

TEST(DqnTest, TrainStepLowersTheLossOnAFixedMemory) {
  Dqn dqn(Small(), 2);
  Rng rng(4);
  for (int i = 0; i < 500; ++i) {
    const float s[2] = {float(rng.Uniform(-1.2, 0.6)), float(rng.Uniform(-0.07, 0.07))};
    dqn.replay().Add(s, int(rng.UniformInt(3)), -1.0f, s, false);
  }
  float first = 0, last = 0;
  for (int i = 0; i < 300; ++i) {
    const float loss = dqn.TrainStep();
    if (i < 10) first += loss;
    if (i >= 290) last += loss;
  }
  EXPECT_LT(last, first);
}

TEST(DqnTest, SameSeedSameEpisodesBitForBit) {
  Dqn a(Small(), 7), b(Small(), 7);
  for (int i = 0; i < 3; ++i) {
    const EpisodeResult ra = a.TrainEpisode(), rb = b.TrainEpisode();
    EXPECT_EQ(ra.steps, rb.steps);
    EXPECT_EQ(ra.total_reward, rb.total_reward);
  }
  EXPECT_EQ(a.network().params(), b.network().params());
}

TEST(DqnTest, EvaluationDoesNotChangeTraining) {
  DqnConfig with_eval = Small();
  with_eval.eval = {2, 3};
  Dqn a(Small(), 3), b(with_eval, 3);
  for (int i = 0; i < 4; ++i) {
    const EpisodeResult ra = a.TrainEpisode(), rb = b.TrainEpisode();
    EXPECT_EQ(ra.total_reward, rb.total_reward);
    EXPECT_TRUE(std::isnan(ra.eval_reward));
    EXPECT_EQ(std::isnan(rb.eval_reward), i % 2 == 0) << i;
    if (!std::isnan(rb.eval_reward)) {
      EXPECT_GE(rb.eval_reward, -200.0);  // Gymnasium's 200-step limit
      EXPECT_LT(rb.eval_reward, 0.0);
    }
  }
  EXPECT_EQ(a.network().params(), b.network().params());
}

TEST(DqnTest, TargetNetworkDoubleDqnAndHuberChangeTheRun) {
  DqnConfig plain = Small(), fancy = Small();
  fancy.target_update = 100;
  fancy.double_dqn = true;
  fancy.huber = true;
  Dqn a(plain, 5), b(fancy, 5);
  a.TrainEpisode();
  b.TrainEpisode();
  EXPECT_NE(a.network().params(), b.network().params());
}

// SB3's schedule: epsilon falls linearly over env steps, not per episode, then stays at the floor.
TEST(DqnTest, LinearExplorationFallsOverEnvSteps) {
  DqnConfig c = Small();
  c.epsilon = 1.0;
  c.epsilon_min = 0.07;
  c.exploration_steps = 1000;
  Dqn dqn(c, 3);
  int64_t steps = 0;
  for (int i = 0; i < 3; ++i) {
    steps += dqn.TrainEpisode().steps;
    EXPECT_DOUBLE_EQ(dqn.epsilon(), 1.0 + static_cast<double>(steps) / 1000 * (0.07 - 1.0)) << i;
  }
  for (int i = 0; i < 3; ++i) dqn.TrainEpisode();
  EXPECT_GE(steps, 200);
  EXPECT_EQ(dqn.epsilon(), 0.07);  // past 1,000 steps
}

TEST(DqnTest, GradientStepsRunThatManyStepsAtEachTrainingPoint) {
  for (const int k : {1, 3}) {
    DqnConfig c = Small();
    c.gradient_steps = k;
    c.train_every = 4;
    Dqn dqn(c, 5);
    const EpisodeResult r = dqn.TrainEpisode();
    ASSERT_EQ(r.steps, 200);
    // Training points: the steps from 120 (a batch stored) to 200 that are multiples of 4.
    EXPECT_EQ(dqn.gradient_steps_taken(), 21 * k) << k;
  }
}

TEST(DqnTest, LinearLearningRateFallsOverTheRunsEpisodes) {
  DqnConfig c = Small();
  c.lr = 0.004;
  c.lr_linear = true;
  c.episodes = 4;
  Dqn dqn(c, 2);
  for (int e = 0; e < 4; ++e) {
    dqn.TrainEpisode();
    EXPECT_FLOAT_EQ(dqn.learning_rate(), 0.004 * (1.0 - e / 4.0)) << e;
  }
  Dqn constant(Small(), 2);
  constant.TrainEpisode();
  EXPECT_FLOAT_EQ(constant.learning_rate(), 0.001);
}

TEST(DqnTest, GradNormScaleIsTorchsClipCoefficient) {
  Mlp<float>::Vector g(2);
  g << 3.0f, 4.0f;  // norm 5
  EXPECT_NEAR(GradNormScale(g, 1.0), 1.0 / (5.0 + 1e-6), 1e-12);
  EXPECT_EQ(GradNormScale(g, 10.0), 1.0);
}

TEST(DqnTest, MaxGradNormChangesTheRunOnlyWhenItBinds) {
  DqnConfig loose = Small(), tight = Small();
  loose.max_grad_norm = 1e6;
  tight.max_grad_norm = 1e-4;
  Dqn plain(Small(), 6), a(loose, 6), b(tight, 6);
  plain.TrainEpisode();
  a.TrainEpisode();
  b.TrainEpisode();
  EXPECT_EQ(plain.network().params(), a.network().params());
  EXPECT_NE(plain.network().params(), b.network().params());
}

// Scaled, the stored velocities use the whole of [-1, 1]; raw they stay within +-0.07.
TEST(DqnTest, ScaledInputsAreStoredScaled) {
  for (const bool scaled : {false, true}) {
    DqnConfig c = Small();
    c.scale_inputs = scaled;
    Dqn dqn(c, 8);
    dqn.TrainEpisode();
    const ReplayBuffer& replay = dqn.replay();
    ASSERT_EQ(replay.size(), 200);
    float position = 0, speed = 0;
    for (int64_t i = 0; i < replay.size(); ++i) {
      position = std::max(position, std::fabs(replay.state(i, 0)));
      speed = std::max(speed, std::fabs(replay.state(i, 1)));
    }
    EXPECT_LE(position, scaled ? 1.0f : 1.2f);
    if (scaled) {
      EXPECT_GT(speed, 0.07f);
      EXPECT_LE(speed, 1.0f);
    } else {
      EXPECT_LE(speed, 0.07f);
    }
  }
}

// The paper's setting with its 1,000-step limit: a few hundred episodes learn to reach the goal
// in far fewer steps than the first episodes take.
TEST(DqnTest, ImprovesOnItsFirstEpisodes) {
  DqnConfig c;
  Dqn dqn(c, 1);
  double first = 0, last = 0;
  int reached = 0;
  for (int i = 0; i < 150; ++i) {
    const EpisodeResult r = dqn.TrainEpisode();
    if (i < 10) first += r.total_reward / 10;
    if (i >= 120) {
      last += r.total_reward / 30;
      reached += r.reached_goal;
    }
  }
  EXPECT_GT(last, first + 200) << "first " << first << " last " << last;
  EXPECT_GE(reached, 25);
}

}  // namespace
}  // namespace mcsweep
