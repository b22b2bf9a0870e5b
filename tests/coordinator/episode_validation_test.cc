#include "coordinator/episode_validation.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mcsweep {
namespace {

const EpisodeBounds kDiscrete{"MountainCar-v0", 10, 200};
const EpisodeBounds kContinuous{"MountainCarContinuous-v0", 10, 999};

EpisodeResult Cut(int64_t episode, int64_t steps) {
  EpisodeResult e;
  e.episode = episode;
  e.steps = steps;
  e.total_reward = -static_cast<double>(steps);
  return e;
}

std::string Why(const EpisodeBounds& b, const EpisodeResult& e) {
  const Status s = CheckEpisodeClaim(b, e);
  EXPECT_FALSE(s.ok());
  return s.message();
}

TEST(EpisodeValidationTest, EpisodesAsTheEnvironmentMakesThemPass) {
  EXPECT_TRUE(CheckEpisodeClaim(kDiscrete, Cut(0, 200)).ok());  // cut by the step limit
  EpisodeResult goal = Cut(9, 117);
  goal.reached_goal = true;
  goal.epsilon = 0.5;
  goal.eval_reward = -110.5;
  EXPECT_TRUE(CheckEpisodeClaim(kDiscrete, goal).ok());
  EpisodeResult continuous;
  continuous.episode = 3;
  continuous.steps = 999;
  continuous.total_reward = -12.5;  // no goal: only the energy charged
  EXPECT_TRUE(CheckEpisodeClaim(kContinuous, continuous).ok());
  continuous.reached_goal = true;
  continuous.steps = 120;
  continuous.total_reward = 93.2;
  EXPECT_TRUE(CheckEpisodeClaim(kContinuous, continuous).ok());
}

TEST(EpisodeValidationTest, EachRuleNamesWhatIsWrong) {
  EXPECT_EQ(Why(kDiscrete, Cut(-5, 200)), "episode -5: index outside [0, 10)");
  EXPECT_EQ(Why(kDiscrete, Cut(int64_t{1} << 62, 200)),
            "episode 4611686018427387904: index outside [0, 10)");
  EXPECT_EQ(Why(kDiscrete, Cut(0, 201)), "episode 0: 201 steps outside [1, 200]");
  EXPECT_EQ(Why(kDiscrete, Cut(0, 150)),
            "episode 0: ended after 150 steps without the goal or the step limit 200");
  EpisodeResult forged = Cut(1, 200);
  forged.total_reward = -3;
  EXPECT_EQ(Why(kDiscrete, forged), "episode 1: total reward -3 is not minus its 200 steps");
  EpisodeResult epsilon = Cut(1, 200);
  epsilon.epsilon = 1.5;
  EXPECT_EQ(Why(kDiscrete, epsilon), "episode 1: epsilon 1.5 outside [0, 1]");
  EpisodeResult eval = Cut(1, 200);
  eval.eval_reward = 0;
  EXPECT_EQ(Why(kDiscrete, eval), "episode 1: evaluation reward 0 outside [-200, -1]");
  EpisodeResult nan = Cut(1, 200);
  nan.total_reward = std::nan("");
  EXPECT_NE(Why(EpisodeBounds{"", 10, 200}, nan).find("not finite"), std::string::npos);
  EpisodeResult rich;
  rich.episode = 0;
  rich.steps = 999;
  rich.total_reward = 5;
  EXPECT_EQ(Why(kContinuous, rich),
            "episode 0: total reward 5 above 0, the most it can be without the goal");
}

TEST(EpisodeValidationTest, ABatchMustCountUpByOne) {
  EXPECT_TRUE(CheckBatchClaim(kDiscrete, {Cut(3, 200), Cut(4, 200), Cut(5, 200)}).ok());
  const Status gap = CheckBatchClaim(kDiscrete, {Cut(3, 200), Cut(5, 200)});
  EXPECT_EQ(gap.message(), "episode 5: follows episode 3 in its batch");
  EXPECT_FALSE(CheckBatchClaim(kDiscrete, {Cut(4, 200), Cut(4, 200)}).ok());
}

}  // namespace
}  // namespace mcsweep
