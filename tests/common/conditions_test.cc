// Conditional parameters: a parameter that exists only where another has a value. A grid
// expands only the combinations that exist, a random search and TPE draw a parameter only where
// its condition holds (the other draws as they were), a trainer's own conditions apply where the
// sweep varies what they name, and a bad condition is refused with its file, line and key.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "common/sweep_expansion.h"
#include "common/sweep_identity.h"
#include "common/sweep_spec.h"
#include "common/tpe.h"

namespace mcsweep {
namespace {

// Q-learning's shape: bins read only under policy: epsilon_greedy, as its epsilon is.
AlgorithmParams ConditionalAlgorithms() {
  ParamSpec bins = IntParam("bins", 25, 2, 1000, "");
  bins.only_when = {{"policy", {std::string("epsilon_greedy")}}};
  return {{"qlearning",
           {
               DoubleParam("alpha", 0.5, Interval::OpenClosed(0, 1), ""),
               DoubleParam("gamma", 0.8, Interval::Closed(0, 1), ""),
               bins,
               ChoiceParam("policy", "epsilon_greedy", {"epsilon_greedy", "greedy", "random"}, ""),
               IntParam("episodes", 50, 1, 100000000, ""),
               IntParam("max_steps", 100, 1, 100000000, ""),
           }}};
}

StatusOr<std::vector<JobSpec>> ExpandConditional(const std::string& yaml) {
  auto spec = ParseSweepSpec(yaml, "s.yaml", ConditionalAlgorithms());
  if (!spec.ok()) return spec.status();
  return ExpandSweep(*spec, "s.yaml", ConditionalAlgorithms(), 100000);
}

std::string RefusedConditional(const std::string& yaml) {
  auto spec = ParseSweepSpec(yaml, "s.yaml", ConditionalAlgorithms());
  EXPECT_FALSE(spec.ok()) << yaml;
  return spec.ok() ? "" : spec.status().message();
}

TEST(ConditionsTest, AGridExpandsOnlyTheCombinationsThatExist) {
  const std::string grid = R"(name: g
algorithm: qlearning
seeds: [1, 2]
parameters:
  policy: [epsilon_greedy, greedy]
  alpha: {values: [0.1, 0.2], when: {policy: epsilon_greedy}}
  gamma: [0.9, 0.99]
)";
  auto spec = ParseSweepSpec(grid, "s.yaml", ConditionalAlgorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_EQ(spec->JobCount(),
            (2 * 2 + 2) * 2);  // (epsilon_greedy x alpha x gamma) + greedy x gamma
  auto jobs = ExpandConditional(grid);
  ASSERT_TRUE(jobs.ok()) << jobs.status().message();
  ASSERT_EQ(static_cast<int64_t>(jobs->size()), spec->JobCount());
  std::set<std::string> configs;
  for (const JobSpec& j : *jobs) {
    configs.insert(j.params.ToJson());
    const bool greedy = j.params.Choice("policy") == "greedy";
    EXPECT_EQ(j.params.Has("alpha"), !greedy) << j.params.ToJson();
    EXPECT_EQ(j.params.Has("bins"), !greedy);  // the trainer's own condition
    EXPECT_TRUE(j.params.Has("gamma"));
  }
  EXPECT_EQ(configs.size(), 6u);
  // The first combinations in file order: the greedy ones collapse onto their first.
  EXPECT_EQ((*jobs)[0].params.Double("alpha"), 0.1);
  EXPECT_EQ((*jobs)[8].params.Choice("policy"), "greedy");
  EXPECT_EQ((*jobs)[8].params.Double("gamma"), 0.9);
  EXPECT_EQ((*jobs)[10].params.Double("gamma"), 0.99);
}

TEST(ConditionsTest, ARandomSearchDrawsAParameterOnlyWhereItsConditionHolds) {
  const std::string plain = R"(name: r
algorithm: qlearning
method: random
count: 40
seed: 5
parameters:
  policy: [epsilon_greedy, greedy, random]
  alpha: {uniform: [0.1, 0.9]}
  gamma: {uniform: [0.5, 0.99]}
)";
  std::string conditional = plain;
  conditional.replace(conditional.find("alpha: {uniform: [0.1, 0.9]}"), 28,
                      "alpha: {uniform: [0.1, 0.9], when: {policy: [epsilon_greedy, random]}}");
  auto a = ExpandConditional(plain), b = ExpandConditional(conditional);
  ASSERT_TRUE(a.ok() && b.ok()) << b.status().message();
  ASSERT_EQ(a->size(), b->size());
  int greedy = 0;
  for (size_t i = 0; i < a->size(); ++i) {
    const ParamSet& x = (*a)[i].params;
    const ParamSet& y = (*b)[i].params;
    EXPECT_EQ(x.Choice("policy"), y.Choice("policy"));
    EXPECT_EQ(x.Double("gamma"), y.Double("gamma"));  // every other draw as it was
    if (y.Choice("policy") == "greedy") {
      ++greedy;
      EXPECT_FALSE(y.Has("alpha"));
    } else {
      EXPECT_EQ(y.Double("alpha"), x.Double("alpha"));
    }
  }
  EXPECT_GT(greedy, 5);
}

TEST(ConditionsTest, TheTrainersOwnConditionsApplyWhereTheSweepVariesWhatTheyName) {
  // Fixed at a value it holds for: bins is in every job.
  auto all = ExpandConditional("name: f\nalgorithm: qlearning\nparameters:\n  bins: [10, 20]\n");
  ASSERT_TRUE(all.ok());
  EXPECT_TRUE((*all)[0].params.Has("bins"));
  // Fixed at one it does not: in no job, and refused where the file gives it.
  auto none = ExpandConditional(
      "name: f\nalgorithm: qlearning\nparameters:\n  policy: greedy\n"
      "  alpha: [0.1, 0.2]\n");
  ASSERT_TRUE(none.ok()) << none.status().message();
  EXPECT_FALSE((*none)[0].params.Has("bins"));
  EXPECT_NE(RefusedConditional(
                "name: f\nalgorithm: qlearning\nparameters:\n  policy: greedy\n  bins: 30\n")
                .find("s.yaml: parameters.bins: qlearning reads it only where policy is "
                      "epsilon_greedy, and policy is greedy in every job; leave it out"),
            std::string::npos);
}

TEST(ConditionsTest, ABadConditionIsRefusedWithItsFileLineAndKey) {
  const std::string head =
      "name: b\nalgorithm: qlearning\nparameters:\n  policy: [greedy, random]\n";
  EXPECT_NE(RefusedConditional(head + "  alpha: {values: [0.1], when: {lr: 1}}\n")
                .find("s.yaml:5: parameters.alpha.when.lr: unknown parameter"),
            std::string::npos);
  EXPECT_NE(RefusedConditional(head + "  alpha: {values: [0.1], when: {policy: epsilon_greedy}}\n")
                .find("s.yaml:5: parameters.alpha.when.policy: epsilon_greedy is a value policy "
                      "has in no job of this sweep"),
            std::string::npos);
  EXPECT_NE(RefusedConditional(head + "  alpha: {values: [0.1], when: {policy: sometimes}}\n")
                .find("s.yaml:5: parameters.alpha.when.policy:"),
            std::string::npos);
  EXPECT_NE(RefusedConditional(head + "  alpha: {values: [0.1, 0.2], when: {gamma: 0.5}}\n"
                                      "  gamma: {values: [0.5, 0.6], when: {alpha: 0.1}}\n")
                .find("parameters.alpha.when: a cycle: alpha when gamma when alpha"),
            std::string::npos);
  EXPECT_NE(RefusedConditional(head + "  alpha: {values: [0.1], when: {alpha: 0.1}}\n")
                .find("parameters.alpha.when.alpha: a parameter cannot depend on itself"),
            std::string::npos);
  EXPECT_NE(RefusedConditional(head + "  alpha: {when: {policy: greedy}}\n")
                .find("s.yaml:5: parameters.alpha: when: needs"),
            std::string::npos);
  EXPECT_NE(
      RefusedConditional(head + "  alpha: {values: [0.1], range: [1], when: {policy: greedy}}\n")
          .find("parameters.alpha.range: with when:, expected one of"),
      std::string::npos);
  EXPECT_NE(RefusedConditional(head + "  episodes: {values: [10], when: {policy: greedy}}\n")
                .find("parameters.episodes.when: every job needs its episodes"),
            std::string::npos);
  EXPECT_NE(RefusedConditional(
                "name: n\nalgorithm: qlearning\nmethod: nsga2\ncount: 4\nparameters:\n"
                "  policy: [greedy, random]\n  alpha: {uniform: [0.1, 0.5], when: {policy: "
                "greedy}}\n")
                .find("conditional parameters need method grid, random or tpe"),
            std::string::npos);
  EXPECT_NE(RefusedConditional(
                "name: m\nalgorithm: qlearning\nmethod: tpe\ncount: 4\ntpe: {multivariate: "
                "true}\nparameters:\n  policy: [greedy, random]\n  alpha: {uniform: [0.1, "
                "0.5], when: {policy: greedy}}\n")
                .find("conditional parameters need the univariate one"),
            std::string::npos);
}

TEST(ConditionsTest, AConditionIsPartOfTheSweepsIdentity) {
  const auto identity = [](const std::string& alpha) {
    return CanonicalSpec(*ParseSweepSpec(
        "name: i\nalgorithm: qlearning\nparameters:\n  policy: [greedy, random]\n  alpha: " +
            alpha + "\n",
        "s.yaml", ConditionalAlgorithms()));
  };
  const std::string when = "{values: [0.1, 0.2], when: {policy: greedy}}";
  EXPECT_NE(identity("[0.1, 0.2]"), identity(when));
  EXPECT_NE(identity(when), identity("{values: [0.1, 0.2], when: {policy: random}}"));
  EXPECT_EQ(identity(when), identity("{when: {policy: [greedy]}, values: [0.1, 0.2]}"));
}

TEST(ConditionsTest, TpeModelsAParameterOverTheTrialsThatHaveIt) {
  // x exists in half the trials; where it does, the best are near 0.3. The trials without it
  // score best of all, which must not pull x's good side towards their placeholder.
  ParamDistribution x;
  x.name = "x";
  x.lo = 0;
  x.hi = 1;
  const ParamSpec spec = DoubleParam("x", 0.5, Interval::Closed(0, 1), "");
  std::vector<TpeTrial> history;
  for (int i = 0; i < 40; ++i) {
    const double v = (i % 20) / 20.0;
    TpeTrial t{{v}, -(v - 0.3) * (v - 0.3), {}, {}};
    if (i % 2 == 1) {
      t.values = {0.95};
      t.score = 10;
      t.absent = {true};
    }
    history.push_back(t);
  }
  TpeOptions options;
  options.startup = 10;
  const auto proposed = ProposeTpeBatch({x}, {&spec}, history, 8, 7, 5, options);
  ASSERT_EQ(proposed.size(), 8u);
  double spread = 0;
  for (const auto& p : proposed) spread += std::abs(std::get<double>(p[0]) - 0.3) / 8;
  EXPECT_LT(spread, 0.25);  // modelled on the placeholders, it would be near 0.65
  // The same history and seed give the same batch.
  EXPECT_EQ(proposed, ProposeTpeBatch({x}, {&spec}, history, 8, 7, 5, options));
}

}  // namespace
}  // namespace mcsweep
