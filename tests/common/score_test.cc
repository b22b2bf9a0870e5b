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
  j.scores = {j.final_moving_average};
  j.episodes = episodes;
  j.status = status;
  return j;
}

TEST(ScoreTest, AConfigurationScoresTheMeanOfItsSeedsInTheOrderItWasTried) {
  const std::vector<JobResult> jobs = {
      Job(3, "{\"x\":2}", -30), Job(1, "{\"x\":1}", -10), Job(2, "{\"x\":1}", -20),
      Job(4, "{\"x\":2}", -50, 10, JobStatus::kStopped), Job(5, "{\"x\":3}", 0, 0)};
  const auto configs = ScoreConfigurations(jobs, Objective());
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
  const auto configs = ScoreConfigurations(jobs, Objective());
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
  // The rule's words as every ranking of a default sweep has printed them.
  EXPECT_EQ(RankingRule(Objective()),
            "ranked by mean final_ma100 over seeds (each job's mean reward of its last 100 "
            "episodes); stopped or unfinished configurations after finished ones");
  Objective eval;
  eval.kind = Objective::Kind::kEval;
  EXPECT_EQ(RankingRule(eval),
            "ranked by mean eval over seeds (each job's last greedy evaluation); stopped or "
            "unfinished configurations after finished ones");
}

TEST(ScoreTest, AFailedJobHasNoScoreAndAStoppedOrCancelledOneScoresWhatItReached) {
  const std::vector<JobResult> jobs = {Job(1, "{\"x\":1}", -10, 100, JobStatus::kFailed),
                                       Job(2, "{\"x\":1}", -20, 40, JobStatus::kCancelled),
                                       Job(3, "{\"x\":2}", -90, 100, JobStatus::kFailed)};
  EXPECT_TRUE(std::isnan(JobScore(jobs[0])));
  EXPECT_EQ(JobScore(jobs[1]), -20);
  const auto configs = ScoreConfigurations(jobs, Objective());
  EXPECT_EQ(configs[0].score, -20);
  EXPECT_EQ(configs[0].seeds, 1);
  EXPECT_EQ(configs[1].seeds, 0);
}

// A minimised objective ranks the lowest first, everywhere: its best seed, its configurations,
// the best so far; a configuration scored part of the way still ranks after the finished ones.
TEST(ScoreTest, AMinimisedObjectiveRanksTheLowestFirst) {
  Objective distance;
  distance.kind = Objective::Kind::kMetric;
  distance.metric = "distance";
  distance.minimize = true;
  const std::vector<JobResult> jobs = {Job(1, "{\"x\":1}", 0.3), Job(2, "{\"x\":1}", 0.1),
                                       Job(3, "{\"x\":2}", 0.5), Job(4, "{\"x\":3}", 0.2),
                                       Job(5, "{\"x\":4}", 0.01, 50, JobStatus::kStopped)};
  const auto configs = ScoreConfigurations(jobs, distance);
  ASSERT_EQ(configs.size(), 4u);
  EXPECT_EQ(configs[0].best_seed, 2u);  // 0.1 beats 0.3
  EXPECT_EQ(configs[0].best_job_score, 0.1);
  EXPECT_EQ(BestFirst(configs), (std::vector<size_t>{0, 2, 1, 3}));  // 0.2 mean, 0.2, 0.5; stopped
  EXPECT_EQ(BestSoFar(configs), (std::vector<double>{0.2, 0.2, 0.2, 0.2}));
  // Maximised, the same scores rank the other way.
  distance.minimize = false;
  EXPECT_EQ(BestFirst(ScoreConfigurations(jobs, distance)), (std::vector<size_t>{1, 0, 2, 3}));
  EXPECT_EQ(RankingRule(Objective()).find("lowest"), std::string::npos);
  distance.minimize = true;
  EXPECT_NE(RankingRule(distance).find("final_distance over seeds, lowest first"),
            std::string::npos);
}

// over_seeds: mean, median, the worst seed, or a quantile from the worst, whichever way is
// better; the ranking follows.
TEST(ScoreTest, SeedsAggregateAsTheObjectiveSays) {
  const std::vector<JobResult> jobs = {Job(1, "{\"x\":1}", -100), Job(2, "{\"x\":1}", -110),
                                       Job(3, "{\"x\":1}", -300), Job(4, "{\"x\":2}", -150),
                                       Job(5, "{\"x\":2}", -160), Job(6, "{\"x\":2}", -170)};
  const auto score = [&](const std::string& over, bool minimize = false) {
    Objective o = *WithOverSeeds(Objective(), over);
    o.minimize = minimize;
    const auto configs = ScoreConfigurations(jobs, o);
    return std::make_pair(configs[0].score, BestFirst(configs).front());
  };
  EXPECT_EQ(score("mean"), std::make_pair(-170.0, size_t{1}));  // the bad seed drags x = 1 down
  EXPECT_EQ(score("median"), std::make_pair(-110.0, size_t{0}));
  EXPECT_EQ(score("min"), std::make_pair(-300.0, size_t{1}));  // x = 2's worst seed is -170
  // q = 0.25 of three: a quarter of the way from the worst to the middle one.
  EXPECT_EQ(score("quantile(0.25)").first, -300 + 0.5 * (-110 - -300));
  EXPECT_EQ(score("quantile(1)").first, -100);
  // Minimised, the worst seed is the highest value.
  EXPECT_EQ(score("min", true).first, -100);
  EXPECT_EQ(score("mean", true).first, -170);
  EXPECT_FALSE(WithOverSeeds(Objective(), "quantile(1.5)"));
  EXPECT_FALSE(WithOverSeeds(Objective(), "quantile()"));
  EXPECT_FALSE(WithOverSeeds(Objective(), "max"));
  EXPECT_EQ(WithOverSeeds(Objective(), "quantile(0.1)")->OverSeedsName(), "quantile(0.1)");
}

TEST(ScoreTest, AnObjectiveNamesItsColumnAsTheTablesDo) {
  Objective o;
  EXPECT_EQ(o.Column(), "final_ma100");
  o.window = 50;
  EXPECT_EQ(o.Column(), "reward_ma50");
  o.kind = Objective::Kind::kSteps;
  EXPECT_EQ(o.Column(), "steps_ma50");
  o.kind = Objective::Kind::kMetric;
  o.metric = "distance";
  EXPECT_EQ(o.Column(), "distance_ma50");
  o.window = 100;
  EXPECT_EQ(o.Column(), "final_distance");
  o.kind = Objective::Kind::kEval;
  EXPECT_EQ(o.Column(), "eval");
}

TEST(ScoreTest, BestFirstRanksByScoreThenTheConfigurationTriedFirstAndUnscoredLast) {
  const std::vector<JobResult> jobs = {Job(1, "{\"x\":1}", -5, 0), Job(2, "{\"x\":2}", -7),
                                       Job(3, "{\"x\":3}", -3), Job(4, "{\"x\":4}", -7),
                                       Job(5, "{\"x\":5}", -9, 10, JobStatus::kFailed)};
  const auto configs = ScoreConfigurations(jobs, Objective());
  // -3 first; the two -7s in the order tried; x = 1 (no episodes) and x = 5 (failed) last, in
  // the order tried.
  EXPECT_EQ(BestFirst(configs), (std::vector<size_t>{2, 1, 3, 0, 4}));
  EXPECT_TRUE(RanksAbove(configs[1], configs[3]));
  EXPECT_FALSE(RanksAbove(configs[3], configs[1]));
  EXPECT_FALSE(RanksAbove(configs[0], configs[0]));
}

}  // namespace
}  // namespace mcsweep
