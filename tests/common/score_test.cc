// A job's and a configuration's score, their ranking and the best so far, on hand-made results.
#include "common/score.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mcsweep {
namespace {

JobResult Job(int64_t id, const std::string& params, double score, int64_t episodes = 100,
              JobStatus status = JobStatus::kDone) {
  JobResult j;
  j.job_id = id;
  j.params_json = params;
  j.seed = static_cast<uint64_t>(id);
  j.final_moving_average = episodes > 0 ? score : NAN;
  j.episodes = episodes;
  j.status = status;
  return j;
}

TEST(ScoreTest, AConfigurationScoresTheMeanOfItsSeedsInTheOrderItWasTried) {
  const std::vector<JobResult> jobs = {
      Job(3, "{\"x\":2}", -30), Job(1, "{\"x\":1}", -10), Job(2, "{\"x\":1}", -20),
      Job(4, "{\"x\":2}", -50, 10, JobStatus::kStopped), Job(5, "{\"x\":3}", 0, 0)};
  const auto configs = ScoreConfigurations(jobs, ScoreMetric::kReward);
  ASSERT_EQ(configs.size(), 3u);
  EXPECT_EQ(configs[0].params_json, "{\"x\":1}");
  EXPECT_EQ(configs[0].score, -15);
  EXPECT_EQ(configs[0].seeds, 2);
  EXPECT_EQ(configs[0].jobs, (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(configs[1].jobs, (std::vector<int64_t>{3, 4}));  // in the order given
  EXPECT_EQ(configs[0].best_seed, 1u);
  EXPECT_EQ(configs[0].best_job_score, -10);
  EXPECT_FALSE(configs[0].stopped);
  EXPECT_EQ(configs[1].score, -40);
  EXPECT_TRUE(configs[1].stopped);
  EXPECT_EQ(configs[2].seeds, 0);  // x = 3 has no episodes
  EXPECT_TRUE(std::isnan(configs[2].score));
  const auto scored = OnlyScored(configs);
  ASSERT_EQ(scored.size(), 2u);
  EXPECT_EQ(BestSoFar(scored), (std::vector<double>{-15, -15}));
  EXPECT_EQ(BestSoFar(configs).back(), -15);  // a configuration without a score changes nothing
}

// One rule names the best: a configuration scored where a scheduler stopped it (or before it
// finished) ranks after every one that ran to the end, however high its early score; the best
// so far follows the same rule, and the header of every ranking says so.
TEST(ScoreTest, AConfigurationScoredPartOfTheWayRanksAfterTheCompleteOnes) {
  const std::vector<JobResult> jobs = {Job(1, "{\"x\":1}", -120, 66, JobStatus::kStopped),
                                       Job(2, "{\"x\":1}", -130, 66, JobStatus::kStopped),
                                       Job(3, "{\"x\":2}", -180, 200),
                                       Job(4, "{\"x\":2}", -170, 200),
                                       Job(5, "{\"x\":3}", -150, 200),
                                       Job(6, "{\"x\":3}", -110, 90, JobStatus::kRunning),
                                       Job(7, "{\"x\":4}", -300, 200)};
  const auto configs = ScoreConfigurations(jobs, ScoreMetric::kReward);
  ASSERT_EQ(configs.size(), 4u);
  EXPECT_FALSE(configs[0].complete);
  EXPECT_EQ(configs[0].episodes, 66);
  EXPECT_TRUE(configs[1].complete);
  EXPECT_EQ(configs[1].episodes, 200);
  EXPECT_FALSE(configs[2].complete);  // one of its seeds still runs
  EXPECT_TRUE(configs[3].complete);
  // x = 2 (-175) and x = 4 (-300) ran to the end; x = 1 (-125) and x = 3 (-130) did not.
  EXPECT_EQ(BestFirst(configs), (std::vector<size_t>{1, 3, 0, 2}));
  EXPECT_EQ(BestSoFar(configs), (std::vector<double>{-125, -175, -175, -175}));
  EXPECT_NE(RankingRule(ScoreMetric::kEval).find("last greedy evaluation"), std::string::npos);
  EXPECT_NE(RankingRule(ScoreMetric::kReward).find("final_ma100"), std::string::npos);
}

TEST(ScoreTest, AFailedJobHasNoScoreAndAStoppedOrCancelledOneScoresWhatItReached) {
  const std::vector<JobResult> jobs = {Job(1, "{\"x\":1}", -10, 100, JobStatus::kFailed),
                                       Job(2, "{\"x\":1}", -20, 40, JobStatus::kCancelled),
                                       Job(3, "{\"x\":2}", -90, 100, JobStatus::kFailed)};
  EXPECT_TRUE(std::isnan(JobScore(jobs[0], ScoreMetric::kReward)));
  EXPECT_EQ(JobScore(jobs[1], ScoreMetric::kReward), -20);
  const auto configs = ScoreConfigurations(jobs, ScoreMetric::kReward);
  EXPECT_EQ(configs[0].score, -20);
  EXPECT_EQ(configs[0].seeds, 1);
  EXPECT_EQ(configs[1].seeds, 0);
}

// A search with `metric: eval` ranks by the last evaluation; so do its history and importance.
TEST(ScoreTest, WithEvaluationsAConfigurationScoresItsLastEvaluation) {
  std::vector<JobResult> jobs = {Job(1, "{\"x\":1}", -300), Job(2, "{\"x\":1}", -200),
                                 Job(3, "{\"x\":2}", -100)};
  EXPECT_EQ(DefaultScoreMetric(jobs), ScoreMetric::kReward);  // no evaluations
  jobs[0].last_eval = -110;
  jobs[1].last_eval = -130;
  EXPECT_EQ(DefaultScoreMetric(jobs), ScoreMetric::kReward);  // job 3 has none
  jobs[2].last_eval = -150;
  EXPECT_EQ(DefaultScoreMetric(jobs), ScoreMetric::kEval);
  const auto by_eval = ScoreConfigurations(jobs, ScoreMetric::kEval);
  ASSERT_EQ(by_eval.size(), 2u);
  EXPECT_EQ(by_eval[0].score, -120);
  EXPECT_EQ(by_eval[1].score, -150);
  EXPECT_EQ(BestSoFar(by_eval), (std::vector<double>{-120, -120}));
  EXPECT_EQ(BestFirst(by_eval), (std::vector<size_t>{0, 1}));
  const auto by_reward = ScoreConfigurations(jobs, ScoreMetric::kReward);
  EXPECT_EQ(by_reward[0].score, -250);
  EXPECT_EQ(BestSoFar(by_reward), (std::vector<double>{-250, -100}));
  EXPECT_EQ(BestFirst(by_reward), (std::vector<size_t>{1, 0}));  // the metric decides "best"
  // A job that never ran does not stop a sweep counting as evaluated.
  jobs.push_back(Job(4, "{\"x\":3}", 0, 0, JobStatus::kQueued));
  EXPECT_EQ(DefaultScoreMetric(jobs), ScoreMetric::kEval);
  EXPECT_EQ(ScoreMetricName(ScoreMetric::kEval), "eval");
  EXPECT_EQ(ScoreMetricName(ScoreMetric::kReward), "reward");
}

TEST(ScoreTest, BestFirstRanksByScoreThenTheConfigurationTriedFirstAndUnscoredLast) {
  const std::vector<JobResult> jobs = {Job(1, "{\"x\":1}", -5, 0), Job(2, "{\"x\":2}", -7),
                                       Job(3, "{\"x\":3}", -3), Job(4, "{\"x\":4}", -7),
                                       Job(5, "{\"x\":5}", -9, 10, JobStatus::kFailed)};
  const auto configs = ScoreConfigurations(jobs, ScoreMetric::kReward);
  // -3 first; the two -7s in the order tried; x = 1 (no episodes) and x = 5 (failed) last, in
  // the order tried.
  EXPECT_EQ(BestFirst(configs), (std::vector<size_t>{2, 1, 3, 0, 4}));
  EXPECT_TRUE(RanksAbove(configs[1], configs[3]));
  EXPECT_FALSE(RanksAbove(configs[3], configs[1]));
  EXPECT_FALSE(RanksAbove(configs[0], configs[0]));
}

}  // namespace
}  // namespace mcsweep
