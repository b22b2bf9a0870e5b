// `results --lineage` and `replay`'s pure parts: one row per member and generation, a job's line
// through the states it took, and the sweep file of schedules that trains that line.
#include "client/query/lineage.h"

#include <gtest/gtest.h>

namespace mcsweep {
namespace {

LineageStep Step(int64_t job, int64_t g, int64_t parent, const std::string& params, double score) {
  LineageStep s;
  s.sweep_id = 1;
  s.job_id = job;
  s.generation = g;
  s.episode = g * 50;
  s.member = job - 1;  // one seed: a member per job
  s.parent_job_id = parent;
  s.parent_member = parent == 0 ? -1 : parent - 1;
  s.params_json = params;
  s.score = score;
  return s;
}

// Two members, one seed: job 2 takes job 1's state at generation 1; at generation 2 both keep.
std::vector<LineageStep> Steps() {
  const std::string a = R"({"episodes":150,"gamma":0.99,"lr":0.001,"policy":"yes"})";
  const std::string b = R"({"episodes":150,"gamma":0.9,"lr":0.004,"policy":"yes"})";
  const std::string c = R"({"episodes":150,"gamma":0.99,"lr":0.0012,"policy":"yes"})";
  return {Step(1, 0, 0, a, NAN),  Step(2, 0, 0, b, NAN),  Step(1, 1, 1, a, -150),
          Step(2, 1, 1, c, -300), Step(1, 2, 1, a, -140), Step(2, 2, 2, c, -130)};
}

TEST(LineageTest, OneRowPerMemberAndGenerationWithTheParametersThatVary) {
  const std::vector<LineageStep> steps = [] {
    std::vector<LineageStep> s = Steps();
    s[3].parent_job_id = 1;  // job 2 took job 1's state at generation 1
    s[3].parent_member = 0;
    return s;
  }();
  EXPECT_EQ(FormatLineage(steps, "csv"),
            "generation,episode,member,from,score,gamma,lr\n"
            "0,0,0,,,0.99,0.001\n"
            "0,0,1,,,0.9,0.004\n"
            "1,50,0,,-150,0.99,0.001\n"
            "1,50,1,0,-300,0.99,0.0012\n"
            "2,100,0,,-140,0.99,0.001\n"
            "2,100,1,,-130,0.99,0.0012\n");
}

TEST(LineageTest, AJobsLineFollowsTheStatesItTookAndReplaysAsSchedules) {
  std::vector<LineageStep> steps = Steps();
  steps[3].parent_job_id = 1;
  steps[3].parent_member = 0;
  auto line = LineOf(steps, 2);
  ASSERT_TRUE(line.ok()) << line.status().message();
  ASSERT_EQ(line->size(), 3u);
  EXPECT_EQ((*line)[0].job_id, 1);  // its first 50 episodes are job 1's
  EXPECT_EQ((*line)[1].job_id, 2);
  EXPECT_EQ((*line)[1].from, 50);
  EXPECT_EQ((*line)[2].job_id, 2);
  EXPECT_EQ(ReplayFile("p-replay-2", "dqn", 7, *line, "Job 2\nreplayed"),
            "# Job 2\n"
            "# replayed\n"
            "name: \"p-replay-2\"\n"
            "algorithm: dqn\n"
            "episodes: 150\n"
            "seeds: [7]\n"
            "parameters:\n"
            "  gamma: 0.99\n"
            "  lr: {schedule: {0: 0.001, 50: 0.0012}}\n"
            "  policy: \"yes\"\n");
  EXPECT_EQ(LineOf(steps, 9).status().code(), Status::Code::kNotFound);
}

}  // namespace
}  // namespace mcsweep
