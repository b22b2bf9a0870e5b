// The ETA's estimate of the steps left, on jobs whose episodes get shorter as they learn.
#include "common/eta.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mcsweep {
namespace {

// A job whose episode k costs 10,000 / (k + 1) + 150 steps (long while untrained, then near a
// trained agent's 150), seen from its first episode for `done` of `planned` episodes.
JobSteps Learning(int64_t done, int64_t planned) {
  JobSteps j;
  j.planned = planned;
  j.done = j.seen = done;
  for (int64_t k = 0; k < done; ++k) {
    const int64_t steps = 10000 / (k + 1) + 150;
    j.steps += steps;
    j.recent = UpdateRecentSteps(j.recent, steps);
  }
  return j;
}

int64_t TrueSteps(int64_t from, int64_t to) {
  int64_t s = 0;
  for (int64_t k = from; k < to; ++k) s += 10000 / (k + 1) + 150;
  return s;
}

// One entry for many jobs alike (a million queued that never ran) costs what they would one by
// one.
TEST(EtaTest, AnEntryForJobsAlikeCountsThemAll) {
  std::vector<JobSteps> one_by_one(1000, JobSteps{100, 0, 0, 0, NAN});
  one_by_one.push_back({100, 50, 50, 5000, 80.0});
  const std::vector<JobSteps> counted = {{100, 0, 0, 0, NAN, 1000}, {100, 50, 50, 5000, 80.0}};
  const std::vector<int64_t> whole = {9000, 11000};
  ASSERT_TRUE(RemainingSteps(one_by_one, whole).has_value());
  EXPECT_DOUBLE_EQ(*RemainingSteps(counted, whole), *RemainingSteps(one_by_one, whole));
  EXPECT_DOUBLE_EQ(*RemainingSteps(counted, whole), 1000 * 10000.0 + 50 * 80.0);
}

TEST(EtaTest, TheStepsLeftFollowEachJobsRecentCostNotItsEarlyOne) {
  // 8% in: episodes per second so far would put the rest at 12 times what is left (the early
  // episodes cost 20 times the late ones); the recent cost is within a factor 2 of the truth.
  const JobSteps j = Learning(80, 1000);
  const double left = *RemainingSteps({j}, {});
  const double truth = static_cast<double>(TrueSteps(80, 1000));
  const double by_episodes = static_cast<double>(j.steps) / 80.0 * 920.0;
  EXPECT_LT(left, 2.0 * truth);
  EXPECT_GT(left, 0.5 * truth);
  EXPECT_GT(by_episodes, 2.5 * truth);  // what counting episodes said
}

TEST(EtaTest, AJobNotSeenYetCostsAWholeJobOrTheEstimateIsUnknown) {
  JobSteps queued;
  queued.planned = 1000;
  EXPECT_FALSE(RemainingSteps({queued}, {}).has_value());  // nothing to go by: unknown
  JobSteps barely = Learning(3, 1000);                     // fewer than kEtaMinSeen episodes seen
  EXPECT_FALSE(RemainingSteps({barely}, {}).has_value());
  // A whole job of the sweep ran 100,000 steps: a queued one costs as much, one half run half.
  JobSteps half;
  half.planned = 1000;
  half.done = 500;  // stored before a coordinator restart: none of it seen here
  EXPECT_DOUBLE_EQ(*RemainingSteps({queued, half}, {100000}), 100000 + 50000);
  // Without a whole job, a running one seen enough stands for it.
  const JobSteps running = Learning(100, 1000);
  const double whole = static_cast<double>(running.steps) + 900 * running.recent;
  EXPECT_DOUBLE_EQ(*RemainingSteps({running, queued}, {}), 900 * running.recent + whole);
  // A finished job has nothing left.
  EXPECT_DOUBLE_EQ(*RemainingSteps({Learning(1000, 1000)}, {}), 0.0);
}

}  // namespace
}  // namespace mcsweep
