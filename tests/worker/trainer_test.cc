#include "worker/trainer.h"

#include <gtest/gtest.h>

namespace mcsweep {
namespace {

TEST(TrainerRegistryTest, FindsQLearningWithThePaperDefaults) {
  auto info = FindTrainer("qlearning");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ((*info)->environment, "MountainCar-v0");
  auto params = ResolveParams("qlearning", (*info)->params, {});
  ASSERT_TRUE(params.ok());
  EXPECT_EQ(params->Double("alpha"), 0.5);
  EXPECT_EQ(params->Double("gamma"), 0.8);
  EXPECT_EQ(params->Double("epsilon"), 0.5);
  EXPECT_EQ(params->Double("epsilon_decay"), 0.002);
  EXPECT_EQ(params->Double("epsilon_min"), 0.01);
  EXPECT_EQ(params->Int("bins"), 25);
  EXPECT_EQ(params->Choice("policy"), "epsilon_greedy");
  EXPECT_EQ(params->Int("episodes"), 5000);
  EXPECT_EQ(params->Int("max_steps"), 25000);
}

// The algorithms' declarations (common/algorithms/, what the query side reads) and the trainers
// that run them are one list: the same names in the same order, each trainer with its
// declaration's parameters and environment, and building from them.
TEST(TrainerRegistryTest, EveryDeclaredAlgorithmHasItsTrainerAndNoTrainerIsUndeclared) {
  ASSERT_EQ(Trainers().size(), Algorithms().size());
  for (size_t i = 0; i < Algorithms().size(); ++i) {
    const AlgorithmSpec& spec = Algorithms()[i];
    const TrainerInfo& trainer = Trainers()[i];
    EXPECT_EQ(trainer.name, spec.name);
    EXPECT_EQ(trainer.environment, spec.environment);
    ASSERT_EQ(trainer.params.size(), spec.params.size()) << spec.name;
    for (size_t k = 0; k < spec.params.size(); ++k) {
      EXPECT_EQ(trainer.params[k].name, spec.params[k].name);
      EXPECT_EQ(trainer.params[k].can_change, spec.params[k].can_change);
    }
    auto params = ResolveParams(spec.name, spec.params, {});
    ASSERT_TRUE(params.ok()) << spec.name;
    EXPECT_NE(trainer.create(*params, 1), nullptr) << spec.name;
    EXPECT_GT(spec.cost(*params).bytes, 0) << spec.name;
  }
  EXPECT_EQ(RegisteredAlgorithms().size(), Algorithms().size());
}

TEST(TrainerRegistryTest, UnknownAlgorithmListsTheKnownOnes) {
  auto info = FindTrainer("sarsa");
  ASSERT_FALSE(info.ok());
  EXPECT_EQ(info.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(info.status().message().find("'sarsa'"), std::string::npos);
  EXPECT_NE(info.status().message().find("qlearning"), std::string::npos);
}

TEST(TrainerRegistryTest, EveryTrainerDeclaresEpisodesAndMaxSteps) {
  for (const TrainerInfo& info : Trainers()) {
    EXPECT_NE(FindParamSpec(info.params, kEpisodesParam), nullptr) << info.name;
    EXPECT_NE(FindParamSpec(info.params, kMaxStepsParam), nullptr) << info.name;
  }
}

class CountingTrainer : public Trainer {
 public:
  EpisodeResult TrainEpisode() override {
    EpisodeResult r;
    r.episode = n_++;
    return r;
  }
  std::string SaveCheckpoint() const override { return ""; }
  Status RestoreCheckpoint(std::string_view) override { return Status::Ok(); }
  std::string SaveModel() const override { return ""; }

 private:
  int64_t n_ = 0;
};

TEST(RunTrainerTest, HandsEveryEpisodeToTheCallbackInOrder) {
  CountingTrainer t;
  std::vector<int64_t> seen;
  const int64_t ran = RunTrainer(t, 5, [&](const EpisodeResult& r) {
    seen.push_back(r.episode);
    EXPECT_GE(r.seconds, 0.0);
    return true;
  });
  EXPECT_EQ(ran, 5);
  EXPECT_EQ(seen, (std::vector<int64_t>{0, 1, 2, 3, 4}));
}

TEST(RunTrainerTest, StopsWhenTheCallbackReturnsFalse) {
  CountingTrainer t;
  int calls = 0;
  EXPECT_EQ(RunTrainer(t, 100, [&](const EpisodeResult&) { return ++calls < 3; }), 3);
}

TEST(RunTrainerTest, StopsWhenTheStopFlagIsSet) {
  CountingTrainer t;
  std::atomic<bool> stop{false};
  const int64_t ran = RunTrainer(
      t, 100,
      [&](const EpisodeResult& r) {
        if (r.episode == 6) stop = true;
        return true;
      },
      &stop);
  EXPECT_EQ(ran, 7);
}

}  // namespace
}  // namespace mcsweep
