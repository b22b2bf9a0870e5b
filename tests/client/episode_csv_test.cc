#include "client/tools/episode_csv.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mcsweep {
namespace {

TEST(EpisodeCsvTest, RowMatchesHeaderAndLeavesMissingFieldsEmpty) {
  EpisodeResult r;
  r.episode = 3;
  r.total_reward = -154;
  r.steps = 154;
  r.reached_goal = true;
  r.epsilon = 0.494;
  r.seconds = 0.25;
  EXPECT_EQ(EpisodeCsvRow(r), "3,-154,154,1,0.494,0.25,\n");
  r.epsilon = std::nan("");
  r.eval_reward = -110.5;
  r.reached_goal = false;
  EXPECT_EQ(EpisodeCsvRow(r), "3,-154,154,0,,0.25,-110.5\n");
}

}  // namespace
}  // namespace mcsweep
