#include "worker/mountain_car.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mcsweep {
namespace {

// Expected values below come from an independent Python transcription of Gymnasium's step()
// (math.cos, float arithmetic; struct-packed float32 for the continuous variant), printed %.17g.

TEST(MountainCarTest, TraceFromRestMatchesAnIndependentTranscriptionOfGymnasium) {
  MountainCar env;
  env.set_state({-0.5, 0.0});
  const int actions[] = {2, 2, 0, 1};
  const double expected[][2] = {
      {-0.49917684300416926, 0.00082315699583074275},
      {-0.49753668667935325, 0.0016401563248160246},
      {-0.4970917969323474, 0.00044488974700586273},
      {-0.49684550006784745, 0.00024629686449994268},
  };
  for (int i = 0; i < 4; ++i) {
    const StepResult r = env.Step(actions[i]);
    EXPECT_EQ(env.state().position, expected[i][0]) << "step " << i;
    EXPECT_EQ(env.state().velocity, expected[i][1]) << "step " << i;
    EXPECT_EQ(r.reward, -1.0);
    EXPECT_FALSE(r.terminated);
  }
}

TEST(MountainCarTest, VelocityIsClippedToMaxSpeed) {
  MountainCar env;
  env.set_state({-0.9, 0.0699});  // the slope and the push take it past 0.07
  env.Step(2);
  EXPECT_EQ(env.state().velocity, 0.07);
  EXPECT_EQ(env.state().position, -0.9 + 0.07);

  env.set_state({0.0, -0.0699});
  env.Step(0);
  EXPECT_EQ(env.state().velocity, -0.07);
  EXPECT_EQ(env.state().position, -0.07);
}

TEST(MountainCarTest, PositionIsClippedAtTheRightEdgeAndTerminates) {
  MountainCar env;
  env.set_state({0.58, 0.07});
  const StepResult r = env.Step(2);
  EXPECT_EQ(env.state().position, 0.6);
  EXPECT_EQ(env.state().velocity, 0.07);
  EXPECT_TRUE(r.terminated);
}

TEST(MountainCarTest, LeftWallStopsTheCar) {
  MountainCar env;
  env.set_state({-1.19, -0.05});
  env.Step(0);
  EXPECT_EQ(env.state().position, -1.2);
  EXPECT_EQ(env.state().velocity, 0.0);
}

TEST(MountainCarTest, LeftWallKeepsVelocityWhenNotAtTheWall) {
  MountainCar env;
  env.set_state({-1.15, -0.01});
  env.Step(0);
  EXPECT_GT(env.state().position, -1.2);
  EXPECT_LT(env.state().velocity, 0.0);
}

TEST(MountainCarTest, GoalWithNegativeVelocityDoesNotTerminate) {
  MountainCar env;
  env.set_state({0.52, -0.001});
  const StepResult r = env.Step(0);
  EXPECT_EQ(env.state().position, 0.5179730097073544);
  EXPECT_EQ(env.state().velocity, -0.0020269902926456683);
  EXPECT_GE(env.state().position, MountainCar::kGoalPosition);
  EXPECT_FALSE(r.terminated);
}

TEST(MountainCarTest, GoalWithNonNegativeVelocityTerminatesAndLastRewardIsMinusOne) {
  MountainCar env;
  env.set_state({0.49, 0.02});
  const StepResult r = env.Step(2);
  EXPECT_EQ(env.state().position, 0.5107484356665326);
  EXPECT_EQ(env.state().velocity, 0.020748435666532672);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, -1.0);
}

TEST(MountainCarTest, ResetIsUniformInStartRangeWithZeroVelocity) {
  MountainCar env;
  Rng rng(7);
  double sum = 0.0, lo = 1.0, hi = -1.0;
  constexpr int kResets = 20000;
  for (int i = 0; i < kResets; ++i) {
    env.Reset(rng);
    ASSERT_GE(env.state().position, -0.6);
    ASSERT_LT(env.state().position, -0.4);
    ASSERT_EQ(env.state().velocity, 0.0);
    sum += env.state().position;
    lo = std::min(lo, env.state().position);
    hi = std::max(hi, env.state().position);
  }
  EXPECT_NEAR(sum / kResets, -0.5, 0.003);
  EXPECT_LT(lo, -0.599);
  EXPECT_GT(hi, -0.401);
}

TEST(MountainCarContinuousTest, TraceRoundsStateToFloat32AfterEachStep) {
  MountainCarContinuous env;
  env.set_state({-0.5, 0.0});
  const double actions[] = {0.5, 2.0, -0.25};
  const double expected[][3] = {
      {-0.49942684173583984, 0.00057315698359161615, -0.025000000000000001},
      {-0.49753481149673462, 0.0018920262809842825, -0.40000000000000002},
      {-0.49621307849884033, 0.0013217456871643662, -0.0062500000000000003},
  };
  for (int i = 0; i < 3; ++i) {
    const StepResult r = env.Step(actions[i]);
    EXPECT_EQ(env.state().position, expected[i][0]) << "step " << i;
    EXPECT_EQ(env.state().velocity, expected[i][1]) << "step " << i;
    EXPECT_EQ(r.reward, expected[i][2]) << "step " << i;
    EXPECT_FALSE(r.terminated);
    EXPECT_EQ(env.state().position, static_cast<float>(env.state().position));
  }
}

TEST(MountainCarContinuousTest, ForceIsClippedButPenaltyUsesTheRawAction) {
  MountainCarContinuous a, b;
  a.set_state({-0.5, 0.0});
  b.set_state({-0.5, 0.0});
  const StepResult ra = a.Step(3.0);
  const StepResult rb = b.Step(1.0);
  EXPECT_EQ(a.state().position, b.state().position);
  EXPECT_EQ(a.state().velocity, b.state().velocity);
  EXPECT_DOUBLE_EQ(ra.reward, -0.9);
  EXPECT_DOUBLE_EQ(rb.reward, -0.1);
}

TEST(MountainCarContinuousTest, GoalGivesHundredMinusPenalty) {
  MountainCarContinuous env;
  env.set_state({0.44, 0.02});
  const StepResult r = env.Step(2.0);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, 99.599999999999994);
  EXPECT_EQ(env.state().position, 0.46087956428527832);
}

TEST(MountainCarContinuousTest, GoalWithNegativeVelocityDoesNotTerminate) {
  MountainCarContinuous env;
  env.set_state({0.49, -0.02});
  const StepResult r = env.Step(0.0);
  EXPECT_GE(env.state().position, MountainCarContinuous::kGoalPosition);
  EXPECT_LT(env.state().velocity, 0.0);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.reward, 0.0);
}

TEST(MountainCarContinuousTest, LeftWallStopsTheCar) {
  MountainCarContinuous env;
  env.set_state({-1.19, -0.05});
  env.Step(-1.0);
  EXPECT_EQ(env.state().position, static_cast<float>(-1.2));
  EXPECT_EQ(env.state().velocity, 0.0);
}

TEST(MountainCarContinuousTest, ResetStateIsNotRoundedToFloat32) {
  MountainCarContinuous env;
  Rng rng(3);
  int unrounded = 0;
  for (int i = 0; i < 10; ++i) {
    env.Reset(rng);
    if (env.state().position != static_cast<float>(env.state().position)) ++unrounded;
  }
  EXPECT_GT(unrounded, 0);
}

}  // namespace
}  // namespace mcsweep
