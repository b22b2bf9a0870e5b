// The parameters' importance on hand-made results.
#include "client/report/importance.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/common/scored.h"

namespace mcsweep {
namespace {

JobResult Job(int64_t id, const std::string& params, double score, int64_t episodes = 100,
              JobStatus status = JobStatus::kDone) {
  JobResult j;
  j.job_id = id;
  j.params_json = params;
  j.final_moving_average = episodes > 0 ? score : NAN;
  j.episodes = episodes;
  j.status = status;
  return j;
}

TEST(ImportanceTest, TheParameterTheScoreDependsOnExplainsItsVariance) {
  // 40 configurations: the score is -x^2 (x from -2 to 1.9); y alternates and does nothing.
  std::vector<JobResult> jobs;
  for (int i = 0; i < 40; ++i) {
    const double x = -2 + 0.1 * i;
    const std::string y = i % 2 == 0 ? "\"a\"" : "\"b\"";
    jobs.push_back(Job(i + 1, "{\"x\":" + std::to_string(x) + ",\"y\":" + y + "}", -x * x));
  }
  const auto imp =
      ParameterImportance(ScoreConfigurations(test::Scored(jobs), Objective()), {"y", "x"});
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
  const auto by_choice =
      ParameterImportance(ScoreConfigurations(test::Scored(chosen), Objective()), {"k"});
  EXPECT_DOUBLE_EQ(by_choice[0].eta_squared, 1.0);
  EXPECT_TRUE(ParameterImportance({}, {"k"}).empty());
}

}  // namespace
}  // namespace mcsweep
