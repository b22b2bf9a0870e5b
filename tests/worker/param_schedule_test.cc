// A job's schedule of parameter changes as its worker reads it from the assignment: every claim
// checked (ascending, within the job, only what can change), and the parameters of each episode.
#include "worker/param_schedule.h"

#include <gtest/gtest.h>

namespace mcsweep {
namespace {

wire::JobAssignment Assignment(const std::vector<std::pair<int64_t, std::string>>& changes) {
  wire::JobAssignment a;
  a.set_algorithm("qlearning");
  a.set_params_json(R"({"alpha":0.5,"episodes":30})");
  for (const auto& [episode, params] : changes) {
    wire::ParamChange* c = a.add_changes();
    c->set_episode(episode);
    c->set_params_json(params);
  }
  return a;
}

TEST(ParamScheduleTest, EachEpisodeTrainsWithTheLastChangeAtOrBeforeIt) {
  const TrainerInfo* info = *FindTrainer("qlearning");
  auto s = ParamSchedule::FromAssignment(
      *info, Assignment({{10, R"({"alpha":0.25,"episodes":30})"},
                         {20, R"({"alpha":0.125,"episodes":30,"gamma":0.9})"}}));
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->episodes(), 30);
  EXPECT_EQ(s->At(0).Double("alpha"), 0.5);
  EXPECT_EQ(s->At(9).Double("alpha"), 0.5);
  EXPECT_EQ(s->At(10).Double("alpha"), 0.25);
  EXPECT_EQ(s->At(29).Double("gamma"), 0.9);
  EXPECT_EQ(s->NextChangeAfter(0), 10);
  EXPECT_EQ(s->NextChangeAfter(10), 20);
  EXPECT_EQ(s->NextChangeAfter(20), 0);
}

TEST(ParamScheduleTest, AChangeOutOfOrderPastTheJobOrOfWhatCannotChangeIsRefused) {
  const TrainerInfo* info = *FindTrainer("qlearning");
  const auto error = [&](const std::vector<std::pair<int64_t, std::string>>& changes) {
    auto s = ParamSchedule::FromAssignment(*info, Assignment(changes));
    return s.ok() ? std::string("ok") : s.status().message();
  };
  EXPECT_EQ(error({{20, R"({"episodes":30})"}, {10, R"({"episodes":30})"}}),
            "a parameter change at episode 10: changes ascend, each after 20 and before the "
            "job's 30 episodes");
  EXPECT_EQ(error({{30, R"({"episodes":30})"}}),
            "a parameter change at episode 30: changes ascend, each after 0 and before the job's "
            "30 episodes");
  EXPECT_EQ(error({{5, R"({"alpha":0.5,"bins":10,"episodes":30})"}}),
            "the parameter change at episode 5: bins cannot change during a run");
  EXPECT_NE(error({{5, R"({"alpha":7,"episodes":30})"}}).find("the parameter change at episode 5"),
            std::string::npos);
}

}  // namespace
}  // namespace mcsweep
