// Every sweep file shipped under deploy/sweeps parses, validates and expands.
#include <gtest/gtest.h>

#include <filesystem>

#include "common/sweep_expansion.h"
#include "common/sweep_spec.h"
#include "tests/testutil.h"
#include "worker/trainer.h"

namespace mcsweep {
namespace {

TEST(ShippedSweepsTest, EveryFileIsValid) {
  AlgorithmParams algorithms;
  for (const TrainerInfo& t : Trainers()) algorithms[t.name] = t.params;
  int files = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(MCSWEEP_SOURCE_DIR) + "/deploy/sweeps")) {
    if (entry.path().extension() != ".yaml") continue;
    ++files;
    const std::string text = test::ReadFile(entry.path());
    auto spec = ParseSweepSpec(text, entry.path().filename().string(), algorithms);
    ASSERT_TRUE(spec.ok()) << spec.status().message();
    auto jobs = ExpandSweep(*spec, entry.path().string(), algorithms, 100000);
    ASSERT_TRUE(jobs.ok()) << jobs.status().message();
    EXPECT_GT(jobs->size(), 0u);
  }
  EXPECT_GE(files, 10);
}

TEST(ShippedSweepsTest, PaperGridHoldsTheBaselineAndBothSweeps) {
  AlgorithmParams algorithms;
  for (const TrainerInfo& t : Trainers()) algorithms[t.name] = t.params;
  const std::string path = std::string(MCSWEEP_SOURCE_DIR) + "/deploy/sweeps/qlearning-paper.yaml";
  auto spec = ParseSweepSpec(test::ReadFile(path), path, algorithms);
  ASSERT_TRUE(spec.ok());
  auto jobs = ExpandSweep(*spec, path, algorithms, 100000);
  ASSERT_TRUE(jobs.ok());
  EXPECT_EQ(jobs->size(), 5u * 7 * 3);
  int baseline = 0;
  for (const JobSpec& j : *jobs) {
    if (j.params.Double("alpha") == 0.5 && j.params.Double("gamma") == 0.8) ++baseline;
  }
  EXPECT_EQ(baseline, 3);
}

// The main job under successive halving is the main job's grid, with rungs at 555 and 1,666.
TEST(ShippedSweepsTest, TheHalvingMainJobRunsTheMainJobsGridWithTwoRungs) {
  AlgorithmParams algorithms;
  for (const TrainerInfo& t : Trainers()) algorithms[t.name] = t.params;
  const std::string dir = std::string(MCSWEEP_SOURCE_DIR) + "/deploy/sweeps/";
  auto full = ParseSweepSpec(test::ReadFile(dir + "qlearning-paper.yaml"), "full", algorithms);
  auto halving =
      ParseSweepSpec(test::ReadFile(dir + "qlearning-paper-halving.yaml"), "halving", algorithms);
  ASSERT_TRUE(full.ok() && halving.ok());
  auto a = ExpandSweep(*full, "full", algorithms, 100000);
  auto b = ExpandSweep(*halving, "halving", algorithms, 100000);
  ASSERT_EQ(a->size(), b->size());
  for (size_t i = 0; i < a->size(); ++i) {
    EXPECT_EQ((*a)[i].params.ToJson(), (*b)[i].params.ToJson());
    EXPECT_EQ((*a)[i].seed, (*b)[i].seed);
  }
  ASSERT_TRUE(halving->scheduler.has_value());
  EXPECT_EQ(halving->scheduler->kind, SchedulerSpec::Kind::kSuccessiveHalving);
  EXPECT_EQ(halving->scheduler->min_episodes, 500);
  auto random =
      ParseSweepSpec(test::ReadFile(dir + "qlearning-random-300.yaml"), "random", algorithms);
  ASSERT_TRUE(random.ok());
  EXPECT_EQ(ExpandSweep(*random, "random", algorithms, 100000)->size(), 900u);
  EXPECT_EQ(random->distributions.size(), 4u);  // alpha, gamma, epsilon, epsilon_decay
}

}  // namespace
}  // namespace mcsweep
