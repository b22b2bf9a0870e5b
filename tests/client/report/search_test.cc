// The optimisation history and the parameters' importance on hand-made results.
#include "client/report/search.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mcsweep {
namespace {

JobResult Job(int64_t id, const std::string& params, double score, int64_t episodes = 100,
              const std::string& status = "done") {
  JobResult j;
  j.job_id = id;
  j.params_json = params;
  j.final_moving_average = episodes > 0 ? score : NAN;
  j.episodes = episodes;
  j.status = status;
  return j;
}

TEST(SearchTest, AConfigurationScoresTheMeanOfItsSeedsInTheOrderItWasTried) {
  const std::vector<JobResult> jobs = {
      Job(3, "{\"x\":2}", -30), Job(1, "{\"x\":1}", -10), Job(2, "{\"x\":1}", -20),
      Job(4, "{\"x\":2}", -50, 10, "stopped"), Job(5, "{\"x\":3}", 0, 0, "failed")};
  const auto configs = ScoreConfigurations(jobs);
  ASSERT_EQ(configs.size(), 2u);  // x = 3 has no episodes
  EXPECT_EQ(configs[0].params_json, "{\"x\":1}");
  EXPECT_EQ(configs[0].score, -15);
  EXPECT_EQ(configs[0].seeds, 2);
  EXPECT_FALSE(configs[0].stopped);
  EXPECT_EQ(configs[1].score, -40);
  EXPECT_TRUE(configs[1].stopped);
  EXPECT_EQ(BestSoFar(configs), (std::vector<double>{-15, -15}));
  EXPECT_EQ(BestSoFar({{"a", 1, -5, 1}, {"b", 2, -9, 1}, {"c", 3, -1, 1}}),
            (std::vector<double>{-5, -5, -1}));
}

// A search with `metric: eval` ranks by the last evaluation; so do its history and importance.
TEST(SearchTest, WithEvaluationsAConfigurationScoresItsLastEvaluation) {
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
  const auto by_reward = ScoreConfigurations(jobs, ScoreMetric::kReward);
  EXPECT_EQ(by_reward[0].score, -250);
  EXPECT_EQ(BestSoFar(by_reward), (std::vector<double>{-250, -100}));
  // A job that never ran does not stop a sweep counting as evaluated.
  jobs.push_back(Job(4, "{\"x\":3}", 0, 0, "failed"));
  EXPECT_EQ(DefaultScoreMetric(jobs), ScoreMetric::kEval);
}

TEST(SearchTest, TheParameterTheScoreDependsOnExplainsItsVariance) {
  // 40 configurations: the score is -x^2 (x from -2 to 1.9); y alternates and does nothing.
  std::vector<JobResult> jobs;
  for (int i = 0; i < 40; ++i) {
    const double x = -2 + 0.1 * i;
    const std::string y = i % 2 == 0 ? "\"a\"" : "\"b\"";
    jobs.push_back(Job(i + 1, "{\"x\":" + std::to_string(x) + ",\"y\":" + y + "}", -x * x));
  }
  const auto imp = ParameterImportance(ScoreConfigurations(jobs), {"y", "x"});
  ASSERT_EQ(imp.size(), 2u);
  EXPECT_EQ(imp[0].parameter, "x");    // most important first
  EXPECT_EQ(imp[0].groups, 8);         // 40 / 5 configurations a bin
  EXPECT_GT(imp[0].eta_squared, 0.9);  // 8 bins leave some spread inside each
  EXPECT_EQ(imp[1].parameter, "y");
  EXPECT_EQ(imp[1].groups, 2);
  EXPECT_LT(imp[1].eta_squared, 0.05);
  // A choice that decides the score explains all of it.
  std::vector<JobResult> chosen;
  for (int i = 0; i < 12; ++i) {
    chosen.push_back(Job(
        i + 1,
        "{\"k\":\"" + std::string(i % 3 == 0 ? "a" : "b") + "\",\"i\":" + std::to_string(i) + "}",
        i % 3 == 0 ? -1.0 : -9.0));
  }
  const auto by_choice = ParameterImportance(ScoreConfigurations(chosen), {"k"});
  EXPECT_DOUBLE_EQ(by_choice[0].eta_squared, 1.0);
  EXPECT_TRUE(ParameterImportance({}, {"k"}).empty());
}

}  // namespace
}  // namespace mcsweep
