// The sweep file's population-based training (`method: pbt`, `pbt:`) and parameter schedules
// (`{schedule: ...}`): what they parse to, the jobs they make, and every bad value refused with
// the file, line and key.
#include <gtest/gtest.h>

#include <string>

#include "common/sweep_expansion.h"
#include "common/sweep_identity.h"
#include "common/sweep_spec.h"

namespace mcsweep {
namespace {

AlgorithmParams PbtAlgorithms() {
  ParamSpec lr = DoubleParam("lr", 0.001, Interval::OpenClosed(0, 1), "");
  lr.can_change = true;
  ParamSpec gamma = DoubleParam("gamma", 0.99, Interval::Closed(0, 1), "");
  gamma.can_change = true;
  return {
      {"dqn",
       {lr, gamma, IntListParam("hidden", {24, 48}, 1, 4096, ""),
        IntParam("episodes", 5000, 1, 100000000, ""), IntParam("max_steps", 1000, 1, 100000000, ""),
        IntParam("eval_every", 0, 0, 100000000, "")}}};
}

constexpr const char* kPbt = R"(name: p
algorithm: dqn
episodes: 300
seeds: [1, 2]
seed: 7
method: pbt
parameters:
  lr: {log_uniform: [0.0001, 0.01]}
pbt:
  population: 4
  interval: 100
  mutations:
    lr: {log_uniform: [0.0001, 0.01]}
    gamma: [0.9, 0.95, 0.99]
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

std::string PbtError(const std::string& yaml) {
  auto spec = ParseSweepSpec(yaml, "s.yaml", PbtAlgorithms());
  EXPECT_FALSE(spec.ok()) << yaml;
  return spec.ok() ? "" : spec.status().message();
}

TEST(PbtSpecTest, ParsesWithRaysDefaultsAndSamplesItsPopulationTimesTheSeeds) {
  auto spec = ParseSweepSpec(kPbt, "s.yaml", PbtAlgorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  ASSERT_TRUE(spec->pbt.has_value());
  const PbtSpec& p = *spec->pbt;
  EXPECT_EQ(spec->method, SweepSpec::Method::kPbt);
  EXPECT_EQ(p.population, 4);
  EXPECT_EQ(p.interval, 100);
  EXPECT_DOUBLE_EQ(p.quantile, 0.25);
  EXPECT_DOUBLE_EQ(p.resample_probability, 0.25);
  EXPECT_EQ(p.factors, (std::vector<double>{0.8, 1.2}));
  EXPECT_EQ(p.window, 100);
  ASSERT_EQ(p.mutations.size(), 2u);
  EXPECT_EQ(p.mutations[1].choices.size(), 3u);
  EXPECT_EQ(p.QuantileMembers(4), 1);
  EXPECT_EQ(p.QuantileMembers(8), 2);
  EXPECT_EQ(p.QuantileMembers(2), 1);
  auto jobs = ExpandSweep(*spec, "s.yaml", PbtAlgorithms(), 1000);
  ASSERT_TRUE(jobs.ok()) << jobs.status().message();
  ASSERT_EQ(jobs->size(), 8u);  // 4 members x 2 seeds, seeds innermost
  EXPECT_EQ((*jobs)[0].params.ToJson(), (*jobs)[1].params.ToJson());
  EXPECT_NE((*jobs)[0].params.ToJson(), (*jobs)[2].params.ToJson());
  // gamma, mutated but not given, is drawn from its mutation's list as members start.
  for (const JobSpec& j : *jobs) {
    const double g = j.params.Double("gamma");
    EXPECT_TRUE(g == 0.9 || g == 0.95 || g == 0.99) << g;
  }
  // What PBT does is the sweep's meaning: another quantile is another sweep.
  auto other =
      ParseSweepSpec(Replace(kPbt, "  interval: 100\n", "  interval: 100\n  quantile: 0.5\n"),
                     "s.yaml", PbtAlgorithms());
  ASSERT_TRUE(other.ok()) << other.status().message();
  EXPECT_NE(CanonicalSpec(*spec), CanonicalSpec(*other));
}

TEST(PbtSpecTest, BadValuesNameTheFileLineAndKey) {
  EXPECT_EQ(PbtError(Replace(kPbt, "population: 4", "population: 1")),
            "s.yaml:10: pbt.population: a population of 1 has no other member to learn from; "
            "at least 2");
  EXPECT_EQ(
      PbtError(Replace(kPbt,
                       "  mutations:\n    lr: {log_uniform: [0.0001, 0.01]}\n    gamma: [0.9, "
                       "0.95, 0.99]\n",
                       "")),
      "s.yaml:10: pbt.mutations: missing: which parameters may change, each with what to "
      "resample it from (can change: lr, gamma)");
  EXPECT_EQ(PbtError(Replace(kPbt, "interval: 100", "interval: 300")),
            "s.yaml:11: pbt.interval: 300 episodes: no generation fits in the jobs' 300; "
            "expected fewer");
  EXPECT_EQ(PbtError(Replace(kPbt, "  interval: 100\n", "  interval: 100\n  quantile: 0.6\n")),
            "s.yaml:12: pbt.quantile: expected a number in (0, 0.5] (the bottom and top "
            "quantiles may not overlap), got '0.6'");
  EXPECT_EQ(PbtError(Replace(kPbt, "    gamma: [0.9, 0.95, 0.99]", "    hidden: [[8], [16]]")),
            "s.yaml:14: pbt.mutations.hidden: hidden cannot change during a run; dqn can "
            "change: lr, gamma");
  EXPECT_EQ(PbtError(Replace(kPbt, "    gamma:", "    alpha:")),
            "s.yaml:14: pbt.mutations.alpha: unknown parameter for dqn; those that can "
            "change: lr, gamma");
  EXPECT_EQ(PbtError(Replace(kPbt, "pbt:\n  population",
                             "scheduler: {type: median}\npbt:\n  "
                             "population")),
            "s.yaml:9: scheduler: a pbt sweep pauses at its own intervals; it takes no "
            "scheduler");
  EXPECT_EQ(PbtError(Replace(kPbt, "method: pbt", "method: random\ncount: 3")),
            "s.yaml:11: pbt: only with method: pbt");
  EXPECT_EQ(PbtError(Replace(kPbt, "  population: 4\n", "  population: 4\n  metric: eval\n")),
            "s.yaml:11: pbt.metric: eval needs greedy evaluations: set eval_every to a positive "
            "number of episodes");
  EXPECT_EQ(PbtError(Replace(kPbt, "  population: 4\n", "  population: 4\n  factors: [0.8, -1]\n")),
            "s.yaml:11: pbt.factors: expected a positive number up to 1000");
  EXPECT_EQ(PbtError(Replace(kPbt, "  population: 4\n", "  population: 4\n  window: 101\n")),
            "s.yaml:11: pbt.window: expected an integer in [1, 100], got '101'");
  EXPECT_EQ(PbtError(Replace(kPbt, "  population: 4\n", "  population: 4\n  sync: true\n")),
            "s.yaml:11: pbt.sync: unknown key; expected one of factors, interval, metric, "
            "mutations, population, quantile, resample_probability, synchronous, window");
  EXPECT_EQ(PbtError(Replace(kPbt, "  population: 4\n", "  population: 4\n  synchronous: maybe\n")),
            "s.yaml:11: pbt.synchronous: expected true (every member waits for each generation; "
            "replayable) or false (Ray Tune's asynchronous way; not replayable)");
}

TEST(PbtSpecTest, SynchronousByDefaultAndAsynchronousASweepOfItsOwn) {
  auto together = ParseSweepSpec(kPbt, "s.yaml", PbtAlgorithms());
  auto said =
      ParseSweepSpec(Replace(kPbt, "  population: 4\n", "  population: 4\n  synchronous: true\n"),
                     "s.yaml", PbtAlgorithms());
  auto apart =
      ParseSweepSpec(Replace(kPbt, "  population: 4\n", "  population: 4\n  synchronous: false\n"),
                     "s.yaml", PbtAlgorithms());
  ASSERT_TRUE(together.ok() && said.ok() && apart.ok());
  EXPECT_TRUE(together->pbt->synchronous);
  EXPECT_FALSE(apart->pbt->synchronous);
  // Saying the default is the same sweep; the asynchronous one is another.
  EXPECT_EQ(CanonicalSpec(*together), CanonicalSpec(*said));
  EXPECT_NE(CanonicalSpec(*together), CanonicalSpec(*apart));
}

constexpr const char* kScheduled = R"(name: s
algorithm: dqn
episodes: 300
parameters:
  lr: {schedule: {0: 0.001, 100: 0.0005, 200: 0.00025}}
  gamma: [0.9, 0.99]
)";

TEST(ParamScheduleTest, AScheduleStartsItsJobsAtItsFirstValueAndKeepsItsPoints) {
  auto spec = ParseSweepSpec(kScheduled, "s.yaml", PbtAlgorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  ASSERT_EQ(spec->schedules.size(), 1u);
  const ParamScheduleSpec& s = spec->schedules[0];
  EXPECT_EQ(s.name, "lr");
  ASSERT_EQ(s.points.size(), 3u);
  EXPECT_EQ(s.points[1].first, 100);
  EXPECT_EQ(std::get<double>(s.points[2].second), 0.00025);
  auto jobs = ExpandSweep(*spec, "s.yaml", PbtAlgorithms(), 1000);
  ASSERT_TRUE(jobs.ok());
  ASSERT_EQ(jobs->size(), 2u);
  EXPECT_EQ((*jobs)[0].params.Double("lr"), 0.001);
  auto later =
      ParseSweepSpec(Replace(kScheduled, "200: 0.00025", "200: 0.0002"), "s.yaml", PbtAlgorithms());
  ASSERT_TRUE(later.ok());
  EXPECT_NE(CanonicalSpec(*spec), CanonicalSpec(*later));
}

TEST(ParamScheduleTest, ANegativeUnsortedLateOrUnchangeableScheduleIsRefused) {
  EXPECT_EQ(PbtError(Replace(kScheduled, "100: 0.0005", "-100: 0.0005")),
            "s.yaml:5: parameters.lr.schedule: expected an episode number (0 or more) as each "
            "key, got '-100'");
  EXPECT_EQ(PbtError(Replace(kScheduled, "200: 0.00025", "50: 0.00025")),
            "s.yaml:5: parameters.lr.schedule: episode 50 after episode 100; the episodes "
            "ascend");
  EXPECT_EQ(PbtError(Replace(kScheduled, "{0: 0.001, ", "{10: 0.001, ")),
            "s.yaml:5: parameters.lr.schedule: starts at episode 10; a schedule starts at 0 "
            "(the value the run begins with)");
  EXPECT_EQ(PbtError(Replace(kScheduled, "200: 0.00025", "300: 0.00025")),
            "s.yaml:5: parameters.lr.schedule: episode 300 is past the jobs' last (episodes: "
            "300, counted from 0)");
  EXPECT_EQ(PbtError(Replace(kScheduled, "100: 0.0005", "100: 2")),
            "s.yaml:5: parameters.lr.schedule.100: expected a real number in (0, 1], got 2");
  EXPECT_EQ(PbtError(Replace(kScheduled, "  gamma: [0.9, 0.99]", "  hidden: {schedule: {0: [8]}}")),
            "s.yaml:6: parameters.hidden: hidden cannot change during a run; dqn can change: "
            "lr, gamma");
}

}  // namespace
}  // namespace mcsweep
