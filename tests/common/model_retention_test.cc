#include "common/model_retention.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tests/common/scored.h"

namespace mcsweep {
namespace {

// A job of configuration `config` (its params) with a training score (no evaluation).
JobResult Job(int64_t id, int config, double score, JobStatus status = JobStatus::kDone) {
  JobResult r;
  r.job_id = id;
  r.params_json = "{\"alpha\":" + std::to_string(config) + "}";
  r.seed = static_cast<uint64_t>(id);
  r.status = status;
  r.episodes = 100;
  r.final_moving_average = score;
  r.scores = {score};
  r.best_reward = score;
  return r;
}

// Ranked by the default objective: reward.
std::vector<int64_t> ModelsToDrop(const std::vector<JobResult>& results, const ModelsRule& rule) {
  return mcsweep::ModelsToDrop(results, rule, Objective());
}

ModelsRule Best(int64_t n, bool per_configuration) {
  ModelsRule rule;
  rule.keep = ModelsRule::Keep::kBest;
  rule.best = n;
  rule.per_configuration = per_configuration;
  return rule;
}

// Three configurations of two seeds: c0 scores -150, c1 -120, c2 -200 (the means).
std::vector<JobResult> ThreeConfigurations() {
  return {Job(1, 0, -140), Job(2, 0, -160), Job(3, 1, -100),
          Job(4, 1, -140), Job(5, 2, -190), Job(6, 2, -210)};
}

TEST(ModelRetentionTest, PerSweepKeepsEveryJobOfTheBestConfigurations) {
  const std::vector<JobResult> jobs = ThreeConfigurations();
  EXPECT_EQ(ModelsToDrop(jobs, Best(1, false)), (std::vector<int64_t>{1, 2, 5, 6}));
  EXPECT_EQ(ModelsToDrop(jobs, Best(2, false)), (std::vector<int64_t>{5, 6}));
  EXPECT_TRUE(ModelsToDrop(jobs, Best(3, false)).empty());
  ModelsRule all;
  all.keep = ModelsRule::Keep::kAll;
  EXPECT_TRUE(ModelsToDrop(jobs, all).empty());
  ModelsRule none;
  none.keep = ModelsRule::Keep::kNone;
  EXPECT_EQ(ModelsToDrop(jobs, none).size(), 6u);
}

TEST(ModelRetentionTest, PerConfigurationKeepsEachOnesBestSeeds) {
  EXPECT_EQ(ModelsToDrop(ThreeConfigurations(), Best(1, true)), (std::vector<int64_t>{2, 4, 6}));
  // A failed job has no score: it ranks last among its configuration's.
  std::vector<JobResult> jobs = {Job(1, 0, NAN, JobStatus::kFailed), Job(2, 0, -150),
                                 Job(3, 0, -170)};
  EXPECT_EQ(ModelsToDrop(jobs, Best(1, true)), (std::vector<int64_t>{1, 3}));
  // Equal scores: the lower id stays.
  jobs = {Job(1, 0, -150), Job(2, 0, -150)};
  EXPECT_EQ(ModelsToDrop(jobs, Best(1, true)), (std::vector<int64_t>{2}));
}

// What runs still can change nothing dropped: a configuration with a job not ended is never
// dropped, nor ranked, so the pruning done as the sweep goes keeps what one pass at the end does.
TEST(ModelRetentionTest, OnlyWhatCanNoLongerChangeIsDropped) {
  std::vector<JobResult> jobs = ThreeConfigurations();
  jobs[3].status = JobStatus::kRunning;  // c1, the best so far, has a job running
  // Of the ended c0 and c2, only c2 falls outside the best 1: c0 might still be the best.
  EXPECT_EQ(ModelsToDrop(jobs, Best(1, false)), (std::vector<int64_t>{5, 6}));
  // With c1's running job to end far below, c0 becomes the best: still nothing of c0 dropped.
  jobs[3].status = JobStatus::kDone;
  jobs[3].final_moving_average = -400;
  jobs[3].scores = {-400};
  EXPECT_EQ(ModelsToDrop(jobs, Best(1, false)), (std::vector<int64_t>{3, 4, 5, 6}));
  // Per configuration: a running job keeps its place, the ended ones are ranked among
  // themselves.
  jobs = {Job(1, 0, -150), Job(2, 0, -120), Job(3, 0, -100, JobStatus::kRunning)};
  EXPECT_EQ(ModelsToDrop(jobs, Best(1, true)), (std::vector<int64_t>{1}));
  EXPECT_TRUE(ModelsToDrop(jobs, Best(2, true)).empty());
}

// The sweep's objective ranks them, as `results --by-config` does: by evaluation, a job still
// running without one yet changes nothing; minimised, the lowest is kept.
TEST(ModelRetentionTest, RanksByTheSweepsObjective) {
  std::vector<JobResult> jobs = {Job(1, 0, -100), Job(2, 1, -200), Job(3, 2, -300)};
  jobs[0].last_eval = -180;
  jobs[1].last_eval = -110;
  jobs[2].status = JobStatus::kRunning;  // no evaluation yet
  const Objective eval = ObjectiveOf(Objective::Kind::kEval);
  EXPECT_EQ(mcsweep::ModelsToDrop(test::Scored(jobs, eval.kind), Best(1, false), eval),
            (std::vector<int64_t>{1}));
  jobs[2].status = JobStatus::kDone;
  const Objective loss = ObjectiveOf(Objective::Kind::kMetric, "loss", true);
  EXPECT_EQ(mcsweep::ModelsToDrop(jobs, Best(1, false), loss), (std::vector<int64_t>{1, 2}));
}

}  // namespace
}  // namespace mcsweep
