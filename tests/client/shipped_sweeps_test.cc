// Every sweep file shipped under deploy/sweeps parses, validates and expands.
#include <gtest/gtest.h>

#include <filesystem>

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

}  // namespace
}  // namespace mcsweep
