#include "worker/qlearning.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mcsweep {
namespace {

QLearningConfig PaperConfig() { return QLearningConfig{}; }

// The paper's table 2: five updates in the first episode with alpha 0.5 and gamma 0.8.
TEST(QLearningTest, ReplaysPaperTableTwo) {
  QLearning q(PaperConfig(), 1);
  const int s0 = 24 * 25 + 24;
  const int s1 = 10 * 25 + 12;
  q.Update(s0, 0, -1, s1, false);
  EXPECT_EQ(q.q(s0, 0), -0.5);
  q.Update(s1, 0, -1, s1, false);
  EXPECT_EQ(q.q(s1, 0), -0.5);
  q.Update(s1, 1, -1, s1, false);
  EXPECT_EQ(q.q(s1, 1), -0.5);
  q.Update(s1, 2, -1, s1, false);
  EXPECT_EQ(q.q(s1, 2), -0.5);
  q.Update(s1, 1, -1, s1, false);  // -0.5 + 0.5 * (-1 + 0.8 * -0.5 - (-0.5))
  EXPECT_DOUBLE_EQ(q.q(s1, 1), -0.95);
  EXPECT_EQ(q.q(s1, 0), -0.5);
}

TEST(QLearningTest, TerminalNextStateHasNoBootstrapTarget) {
  QLearning q(PaperConfig(), 1);
  const int s = 5, next = 6;
  q.Update(next, 0, -1, next, false);  // make max Q(next) = 0 still (others zero) ...
  q.Update(next, 1, -1, next, false);
  q.Update(next, 2, -1, next, false);  // ... now max Q(next) = -0.5 < 0
  ASSERT_LT(std::max({q.q(next, 0), q.q(next, 1), q.q(next, 2)}), 0.0);
  q.Update(s, 2, -1, next, true);
  EXPECT_EQ(q.q(s, 2), -0.5);  // 0 + 0.5 * (-1 - 0): the -0.4 of gamma * max is left out
  q.Update(s, 1, -1, next, false);
  EXPECT_LT(q.q(s, 1), -0.5);
}

TEST(QLearningTest, GreedyActionTakesTheFirstOfTies) {
  QLearning q(PaperConfig(), 1);
  EXPECT_EQ(q.GreedyAction(0), 0);
  q.Update(0, 0, -1, 1, true);  // Q(0,0) = -0.5, Q(0,1) = Q(0,2) = 0
  EXPECT_EQ(q.GreedyAction(0), 1);
}

TEST(QLearningTest, StateIndexBinsPositionAndVelocity) {
  QLearning q(PaperConfig(), 1);
  EXPECT_EQ(q.StateIndex({-1.2, -0.07}), 0);
  EXPECT_EQ(q.StateIndex({0.6, 0.07}), 24 * 25 + 24);  // the top edges fall in the last bin
  EXPECT_EQ(q.StateIndex({-1.2 + 1.8 / 25 * 10.5, 0.0}), 10 * 25 + 12);
  EXPECT_EQ(q.StateIndex({-1.2 + 1.8 / 25 * 0.99, -0.07 + 0.14 / 25 * 1.01}), 1);
}

TEST(QLearningTest, EpsilonDecaysLinearlyToItsFloorAfter245Episodes) {
  QLearningConfig c = PaperConfig();
  c.max_steps = 10;
  QLearning q(c, 1);
  for (int i = 0; i < 244; ++i) q.TrainEpisode();
  EXPECT_GT(q.epsilon(), 0.01);
  q.TrainEpisode();
  EXPECT_NEAR(q.epsilon(), 0.01, 1e-12);
  const EpisodeResult r = q.TrainEpisode();
  EXPECT_NEAR(r.epsilon, 0.01, 1e-12);
  EXPECT_EQ(q.epsilon(), 0.01);
}

TEST(QLearningTest, StepLimitCutsAnEpisodeWithoutReachingTheGoal) {
  QLearningConfig c = PaperConfig();
  c.max_steps = 50;
  QLearning q(c, 3);
  const EpisodeResult r = q.TrainEpisode();
  EXPECT_EQ(r.steps, 50);
  EXPECT_EQ(r.total_reward, -50.0);
  EXPECT_FALSE(r.reached_goal);
  EXPECT_EQ(r.episode, 0);
  EXPECT_EQ(r.epsilon, 0.5);
}

TEST(QLearningTest, SameSeedGivesTheSameEpisodesBitForBit) {
  QLearningConfig c = PaperConfig();
  QLearning a(c, 42), b(c, 42), other(c, 43);
  bool differs = false;
  for (int i = 0; i < 50; ++i) {
    const EpisodeResult ra = a.TrainEpisode(), rb = b.TrainEpisode(), ro = other.TrainEpisode();
    ASSERT_EQ(ra.total_reward, rb.total_reward);
    ASSERT_EQ(ra.steps, rb.steps);
    if (ra.steps != ro.steps) differs = true;
  }
  EXPECT_TRUE(differs);
}

TEST(QLearningTest, PaperBaselineLearnsToReachTheGoalFaster) {
  QLearning q(PaperConfig(), 1);
  double first = 0, last = 0;
  int reached = 0;
  for (int i = 0; i < 600; ++i) {
    const EpisodeResult r = q.TrainEpisode();
    if (i < 20) first += r.total_reward / 20;
    if (i >= 500) {
      last += r.total_reward / 100;
      reached += r.reached_goal;
    }
  }
  EXPECT_GT(last, first * 0.25);  // rewards are negative: at least 4x fewer steps
  EXPECT_EQ(reached, 100);
}

TEST(QLearningTest, RandomPolicyNeverUsesEpsilonAndDoesNotImprove) {
  QLearningConfig c = PaperConfig();
  c.policy = QPolicy::kRandom;
  c.max_steps = 2000;
  QLearning q(c, 5);
  double early = 0, late = 0;
  for (int i = 0; i < 400; ++i) {
    const EpisodeResult r = q.TrainEpisode();
    EXPECT_EQ(r.epsilon, 1.0);
    (i < 200 ? early : late) += r.total_reward / 200;
  }
  EXPECT_NEAR(late, early, 0.15 * -early);
}

TEST(QLearningTest, GreedyPolicyReportsZeroEpsilon) {
  QLearningConfig c = PaperConfig();
  c.policy = QPolicy::kGreedy;
  c.max_steps = 100;
  QLearning q(c, 5);
  EXPECT_EQ(q.TrainEpisode().epsilon, 0.0);
}

}  // namespace
}  // namespace mcsweep
