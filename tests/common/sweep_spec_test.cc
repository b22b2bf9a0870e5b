#include "common/sweep_spec.h"

#include <gtest/gtest.h>

#include <set>

#include "common/sweep_expansion.h"
#include "common/sweep_identity.h"
#include "common/tpe.h"

namespace mcsweep {
namespace {

AlgorithmParams Algorithms() {
  return {
      {"qlearning",
       {
           DoubleParam("alpha", 0.5, Interval::OpenClosed(0, 1), ""),
           DoubleParam("gamma", 0.8, Interval::Closed(0, 1), ""),
           IntParam("bins", 25, 2, 1000, ""),
           ChoiceParam("policy", "epsilon_greedy", {"epsilon_greedy", "greedy", "random"}, ""),
           IntParam("episodes", 5000, 1, 100000000, ""),
           IntParam("max_steps", 25000, 1, 100000000, ""),
           IntParam("eval_every", 0, 0, 100000000, ""),
       }},
      {"dqn",
       {
           DoubleParam("lr", 0.001, Interval::OpenClosed(0, 1), ""),
           IntListParam("hidden", {24, 48}, 1, 4096, ""),
           BoolParam("double_dqn", false, ""),
           IntParam("episodes", 5000, 1, 100000000, ""),
           IntParam("max_steps", 1000, 1, 100000000, ""),
       }},
  };
}

StatusOr<std::vector<JobSpec>> Expand(const std::string& yaml, int64_t max_jobs = 100000) {
  auto spec = ParseSweepSpec(yaml, "s.yaml", Algorithms());
  if (!spec.ok()) return spec.status();
  return ExpandSweep(*spec, "s.yaml", Algorithms(), max_jobs);
}

std::string Error(const std::string& yaml, int64_t max_jobs = 100000) {
  auto jobs = Expand(yaml, max_jobs);
  EXPECT_FALSE(jobs.ok()) << yaml;
  return jobs.ok() ? "" : jobs.status().message();
}

TEST(SweepSpecTest, GridIsTheCartesianProductTimesSeedsInFileOrder) {
  auto jobs = Expand(R"(
name: t
algorithm: qlearning
episodes: 100
seeds: [7, 8]
parameters:
  alpha: [0.1, 0.2, 0.3]
  gamma: 0.9
  policy: [greedy, random]
)");
  ASSERT_TRUE(jobs.ok()) << jobs.status().message();
  ASSERT_EQ(jobs->size(), 3u * 2 * 2);
  // alpha slowest, then policy, seeds innermost.
  EXPECT_EQ((*jobs)[0].params.Double("alpha"), 0.1);
  EXPECT_EQ((*jobs)[0].params.Choice("policy"), "greedy");
  EXPECT_EQ((*jobs)[0].seed, 7u);
  EXPECT_EQ((*jobs)[1].seed, 8u);
  EXPECT_EQ((*jobs)[2].params.Choice("policy"), "random");
  EXPECT_EQ((*jobs)[4].params.Double("alpha"), 0.2);
  EXPECT_EQ((*jobs)[11].params.Double("alpha"), 0.3);
  for (const JobSpec& j : *jobs) {
    EXPECT_EQ(j.params.Double("gamma"), 0.9);
    EXPECT_EQ(j.params.Int("episodes"), 100);
    EXPECT_EQ(j.params.Int("bins"), 25);  // the trainer's default
  }
}

TEST(SweepSpecTest, NoAxesIsOneConfigurationAndRepeatsAreSeedsFromZero) {
  auto jobs = Expand("name: t\nalgorithm: qlearning\nrepeats: 3\n");
  ASSERT_TRUE(jobs.ok());
  ASSERT_EQ(jobs->size(), 3u);
  EXPECT_EQ((*jobs)[0].seed, 0u);
  EXPECT_EQ((*jobs)[2].seed, 2u);
}

TEST(SweepSpecTest, ListParameterIsOneValueAndListOfListsIsAnAxis) {
  auto one = Expand("name: t\nalgorithm: dqn\nparameters:\n  hidden: [64, 64]\n");
  ASSERT_TRUE(one.ok()) << one.status().message();
  ASSERT_EQ(one->size(), 1u);
  EXPECT_EQ((*one)[0].params.IntList("hidden"), (std::vector<int64_t>{64, 64}));
  auto axis = Expand("name: t\nalgorithm: dqn\nparameters:\n  hidden: [[24, 48], [32]]\n");
  ASSERT_TRUE(axis.ok()) << axis.status().message();
  ASSERT_EQ(axis->size(), 2u);
  EXPECT_EQ((*axis)[1].params.IntList("hidden"), (std::vector<int64_t>{32}));
}

TEST(SweepSpecTest, RandomSearchIsDeterministicInRangeAndCounted) {
  const std::string yaml = R"(
name: r
algorithm: qlearning
method: random
count: 50
seed: 11
seeds: [1, 2]
parameters:
  alpha: {log_uniform: [0.01, 1.0]}
  gamma: {uniform: [0.5, 0.99]}
  bins: {uniform: [10, 40]}
  policy: {choice: [greedy, epsilon_greedy]}
)";
  auto a = Expand(yaml), b = Expand(yaml);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_EQ(a->size(), 100u);
  std::set<std::string> policies;
  for (size_t i = 0; i < a->size(); ++i) {
    const ParamSet& p = (*a)[i].params;
    EXPECT_EQ(p.ToJson(), (*b)[i].params.ToJson());
    EXPECT_GE(p.Double("alpha"), 0.01);
    EXPECT_LE(p.Double("alpha"), 1.0);
    EXPECT_GE(p.Double("gamma"), 0.5);
    EXPECT_LT(p.Double("gamma"), 0.99);
    EXPECT_GE(p.Int("bins"), 10);
    EXPECT_LE(p.Int("bins"), 40);
    policies.insert(p.Choice("policy"));
  }
  EXPECT_EQ(policies.size(), 2u);
  // Each sampled configuration runs with every seed.
  EXPECT_EQ((*a)[0].params.ToJson(), (*a)[1].params.ToJson());
  EXPECT_NE((*a)[0].params.ToJson(), (*a)[2].params.ToJson());
  auto other = Expand([&] {
    std::string y = yaml;
    y.replace(y.find("seed: 11"), 8, "seed: 12");
    return y;
  }());
  EXPECT_NE((*other)[0].params.ToJson(), (*a)[0].params.ToJson());
}

TEST(SweepSpecTest, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nparameters:\n  alhpa: [0.1]\n"),
            "s.yaml:4: parameters.alhpa: unknown parameter for qlearning (did you mean alpha?); "
            "known: alpha, gamma, bins, policy, episodes, max_steps, eval_every");
  // A misspelt key: the nearest named, where one is clearly it.
  EXPECT_NE(Error("name: t\nalgorithm: qlearning\nepsiodes: 10\n")
                .find("s.yaml:3: epsiodes: unknown key (did you mean episodes?); expected one of"),
            std::string::npos);
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nzzz: 10\n").find("did you mean"),
            std::string::npos);
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nparameters:\n  alpha: [0.1, 1.5]\n"),
            "s.yaml:4: parameters.alpha: expected a real number in (0, 1], got 1.5");
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nparameters:\n  bins: fine\n"),
            "s.yaml:4: parameters.bins: expected an integer in [2, 1000], got 'fine'");
  EXPECT_EQ(Error("name: t\nalgorithm: sarsa\n"),
            "s.yaml:2: algorithm: unknown algorithm 'sarsa'; expected one of dqn, qlearning (or "
            "program, with program: NAME, for a trainer of one's own)");
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nepisodes: 0\n"),
            "s.yaml:3: episodes: expected an integer in [1, 100000000], got 0");
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nparameters:\n  alpha: []\n"),
            "s.yaml:4: parameters.alpha: an empty list makes an empty grid");
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nseeds: [1, 1]\n"),
            "s.yaml:3: seeds: seed 1 is listed twice");
  EXPECT_EQ(Error("algorithm: qlearning\n"), "s.yaml: name: missing");
  EXPECT_NE(Error("name: t\nalgorithm: qlearning\nfoo: 1\n").find("s.yaml:3: foo: unknown key"),
            std::string::npos);
  EXPECT_NE(Error("name: t\nalgorithm: qlearning\nmethod: random\n").find("count: missing"),
            std::string::npos);
  EXPECT_NE(Error("name: t\nalgorithm: qlearning\nmethod: random\ncount: 2\nparameters:\n"
                  "  alpha: {normal: [0, 1]}\n")
                .find("s.yaml:6: parameters.alpha: unknown distribution 'normal'"),
            std::string::npos);
  EXPECT_NE(Error("name: t\nalgorithm: qlearning\nmethod: random\ncount: 2\nparameters:\n"
                  "  alpha: {log_uniform: [0, 1]}\n")
                .find("expected a real number in (0, 1], got 0"),
            std::string::npos);
}

TEST(SweepSpecTest, YamlSyntaxErrorNamesTheLine) {
  const std::string msg = Error("name: t\nalgorithm: qlearning\nparameters:\n  alpha: [0.1, 0.2\n");
  EXPECT_EQ(msg.rfind("s.yaml:", 0), 0u) << msg;
  EXPECT_NE(msg.find("YAML syntax error"), std::string::npos) << msg;
}

TEST(SweepSpecTest, GridOverTheLimitIsRejectedBeforeExpanding) {
  std::string yaml = "name: t\nalgorithm: qlearning\nrepeats: 200\nparameters:\n";
  yaml += "  alpha: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]\n";
  yaml += "  gamma: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]\n";
  yaml += "  bins: [2, 3, 4, 5, 6, 7, 8, 9, 10, 11]\n";
  EXPECT_EQ(Error(yaml), "s.yaml: the sweep has 200000 jobs, over the limit of 100000");
  EXPECT_TRUE(Expand(yaml, 200000).ok());
}

// What a careless editor saves: a Latin-1 byte in a comment, a UTF-16 file. Named with its line,
// before YAML sees it; UTF-8 itself (a name in another script) is fine.
TEST(SweepSpecTest, TextThatIsNotUtf8IsRejectedWithItsLine) {
  EXPECT_EQ(Error("name: x\n# caf\xe9\nalgorithm: qlearning\n"),
            "s.yaml:2: byte 0xe9 is not UTF-8 text; save the file as UTF-8");
  EXPECT_EQ(Error(std::string("\xff\xfen\0a\0m\0e\0", 10)),
            "s.yaml:1: byte 0xff is not UTF-8 text; save the file as UTF-8");
  EXPECT_EQ(Error("name: x\nalgorithm: qlearning\n\xed\xa0\x80\n"),  // a UTF-16 surrogate
            "s.yaml:3: byte 0xed is not UTF-8 text; save the file as UTF-8");
  EXPECT_EQ(Error(std::string("name: x\0\n", 9)),
            "s.yaml:1: byte 0x00 is not UTF-8 text; save the file as UTF-8");
  EXPECT_TRUE(Expand("name: \xce\xb1-sweep \xe2\x9c\x93\nalgorithm: qlearning\n").ok());
}

TEST(SweepSpecTest, AKeyTwiceOrASecondDocumentIsAnError) {
  EXPECT_EQ(Error("name: x\nalgorithm: qlearning\nparameters:\n  alpha: [0.1, 0.2]\n"
                  "  alpha: [0.3]\n"),
            "s.yaml:5: parameters.alpha: given twice (first at s.yaml:4)");
  EXPECT_EQ(Error("name: x\nalgorithm: qlearning\nname: y\n"),
            "s.yaml:3: name: given twice (first at s.yaml:1)");
  EXPECT_EQ(Error("name: x\nalgorithm: qlearning\n---\nname: y\n"),
            "s.yaml:4: a second YAML document; a sweep file holds one");
}

TEST(SweepSpecTest, ASchedulerSectionIsParsedWithItsDefaultsResolved) {
  auto spec = ParseSweepSpec(
      "name: x\nalgorithm: qlearning\nepisodes: 5400\nscheduler:\n  type: hyperband\n", "s.yaml",
      Algorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  ASSERT_TRUE(spec->scheduler.has_value());
  EXPECT_EQ(spec->scheduler->kind, SchedulerSpec::Kind::kHyperband);
  EXPECT_EQ(spec->scheduler->eta, 3);
  EXPECT_EQ(spec->scheduler->min_episodes, 200);  // 5400 / 27
  EXPECT_EQ(spec->scheduler->window, 100);
  EXPECT_FALSE(spec->scheduler->per_job);
  auto median = ParseSweepSpec(
      "name: x\nalgorithm: qlearning\nscheduler: {type: median, window: 20, per_job: true}\n",
      "s.yaml", Algorithms());
  ASSERT_TRUE(median.ok()) << median.status().message();
  EXPECT_EQ(median->scheduler->grace_episodes, 500);  // the trainer's 5000 episodes / 10
  EXPECT_EQ(median->scheduler->interval, 500);
  EXPECT_EQ(median->scheduler->min_peers, 3);
  EXPECT_EQ(median->scheduler->window, 20);
  EXPECT_TRUE(median->scheduler->per_job);
  EXPECT_FALSE(ParseSweepSpec("name: x\nalgorithm: qlearning\n", "s.yaml", Algorithms())
                   ->scheduler.has_value());
}

TEST(SweepSpecTest, ABadSchedulerNamesItsLineAndKey) {
  const std::string head = "name: x\nalgorithm: qlearning\nepisodes: 100\n";
  EXPECT_EQ(Error(head + "scheduler:\n  type: pbt\n"),
            "s.yaml:5: scheduler.type: expected median, successive_halving, hyperband or asha, "
            "got 'pbt'");
  EXPECT_EQ(Error(head + "scheduler:\n  eta: 3\n"), "s.yaml:5: scheduler.type: missing");
  EXPECT_EQ(Error(head + "scheduler:\n  type: median\n  eta: 3\n"),
            "s.yaml:6: scheduler.eta: unknown key for median; expected one of grace_episodes, "
            "interval, metric, min_peers, mode, per_job, type, window");
  EXPECT_EQ(Error(head + "scheduler:\n  type: asha\n  eta: 1\n"),
            "s.yaml:6: scheduler.eta: expected an integer in [2, 100], got '1'");
  EXPECT_EQ(Error(head + "scheduler:\n  type: asha\n  window: 101\n"),
            "s.yaml:6: scheduler.window: expected an integer in [1, 100], got '101'");
  EXPECT_EQ(Error(head + "scheduler:\n  type: successive_halving\n  min_episodes: 40\n"),
            "s.yaml:5: scheduler.min_episodes: no rung fits: the first rung is at least 40 "
            "episodes and the last at most episodes / eta = 33");
  EXPECT_EQ(Error(head + "scheduler:\n  type: median\n  metric: eval\n"),
            "s.yaml:6: scheduler.metric: eval needs greedy evaluations: set eval_every to a "
            "positive number of episodes");
  EXPECT_TRUE(Expand(head + "parameters: {eval_every: 10}\nscheduler:\n  type: median\n"
                            "  metric: eval\n")
                  .ok());
  EXPECT_EQ(Error(head + "scheduler:\n  type: median\n  per_job: maybe\n"),
            "s.yaml:6: scheduler.per_job: expected true or false");
  EXPECT_EQ(Error("name: x\nalgorithm: qlearning\nparameters:\n  episodes: [100, 200]\n"
                  "scheduler: {type: asha}\n"),
            "s.yaml:5: scheduler: needs the same episodes in every job; episodes is swept here");
  EXPECT_EQ(Error(head + "scheduler: asha\n"),
            "s.yaml:4: scheduler: expected a mapping with a type");
  // Worst case: a pause at every episode of a long run.
  EXPECT_EQ(Error("name: x\nalgorithm: qlearning\nepisodes: 100000000\nscheduler: {type: median, "
                  "grace_episodes: 1, interval: 1}\n"),
            "s.yaml:4: scheduler: 99999999 rungs (from grace_episodes 1 every interval 1 up to "
            "100000000 episodes); at most 1000: take a larger interval");
  EXPECT_TRUE(Expand(head + "scheduler: {type: median, grace_episodes: 1, interval: 1}\n").ok())
      << "99 rungs";
}

TEST(SweepSpecTest, ATpeSearchExpandsItsFirstBatchAndPlansTheRest) {
  const std::string text = R"(name: t
algorithm: qlearning
method: tpe
count: 10
seed: 4
seeds: [1, 2]
parameters:
  alpha: {log_uniform: [0.01, 1.0]}
  bins: {uniform: [10, 40]}
  policy: [greedy, random]
  eval_every: 100
tpe: {batch: 4, startup: 3, candidates: 12, multivariate: true, metric: eval, window: 50}
)";
  auto spec = ParseSweepSpec(text, "s.yaml", Algorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_EQ(spec->method, SweepSpec::Method::kTpe);
  EXPECT_EQ(spec->JobCount(), 20);
  EXPECT_EQ(spec->tpe_batch, 4);
  EXPECT_EQ(spec->tpe_startup, 3);
  EXPECT_EQ(spec->tpe_candidates, 12);
  EXPECT_TRUE(spec->tpe_multivariate);
  EXPECT_EQ(spec->objective.kind, Objective::Kind::kEval);
  EXPECT_EQ(spec->objective.window, 50);
  EXPECT_EQ(TpeBatchCount(*spec), 3);  // 4 + 4 + 2
  auto first = ExpandSweep(*spec, "s.yaml", Algorithms(), 100);
  ASSERT_TRUE(first.ok()) << first.status().message();
  ASSERT_EQ(first->size(), 8u);  // the first batch's 4 configurations x 2 seeds
  EXPECT_EQ((*first)[0].params.ToJson(), (*first)[1].params.ToJson());
  EXPECT_EQ((*first)[1].seed, 2u);
  auto last = ExpandTpeBatch(*spec, "s.yaml", Algorithms(), {}, 2);
  ASSERT_TRUE(last.ok());
  EXPECT_EQ(last->size(), 4u);  // the last batch: 2 configurations
  EXPECT_FALSE(ExpandTpeBatch(*spec, "s.yaml", Algorithms(), {}, 3).ok());
  // Over --max-jobs counts every batch.
  EXPECT_FALSE(ExpandSweep(*spec, "s.yaml", Algorithms(), 19).ok());
}

TEST(SweepSpecTest, BadTpeSettingsNameTheirLineAndKey) {
  const std::string head = "name: x\nalgorithm: qlearning\n";
  EXPECT_EQ(Error(head + "method: tpe\nparameters: {alpha: {uniform: [0.1, 1]}}\n"),
            "s.yaml: count: missing (method: tpe)");
  EXPECT_EQ(Error(head + "tpe: {batch: 2}\n"), "s.yaml:3: tpe: only with method: tpe");
  EXPECT_EQ(Error(head + "method: tpe\ncount: 4\ntpe: {batch: 0}\n"),
            "s.yaml:5: tpe.batch: expected an integer in [1, 1000], got '0'");
  EXPECT_EQ(Error(head + "method: tpe\ncount: 4\ntpe: {candidates: 1000000}\n"),
            "s.yaml:5: tpe.candidates: expected an integer in [1, 1000], got '1000000'");
  EXPECT_EQ(Error(head + "method: tpe\ncount: 4\ntpe: {gamma: 0.1}\n"),
            "s.yaml:5: tpe.gamma: unknown key; expected one of batch, candidates, metric, "
            "mode, multivariate, startup, window");
  EXPECT_EQ(Error(head + "method: tpe\ncount: 4\ntpe: {metric: loss}\n"),
            "s.yaml:5: tpe.metric: expected reward, eval, steps or env_steps");
  EXPECT_EQ(Error(head + "method: bayes\n"),
            "s.yaml:3: method: expected grid, random, tpe, nsga2, cmaes or pbt, got 'bayes'");
}

TEST(SweepSpecTest, AFileOverOneMebibyteIsRefusedUnread) {
  std::string big = "name: x\nalgorithm: qlearning\n";
  big += "# " + std::string(kMaxSweepFileBytes, 'x') + "\n";
  EXPECT_EQ(Error(big),
            "s.yaml: " + std::to_string(big.size()) + " bytes; a sweep file has at most 1 MiB");
}

}  // namespace
}  // namespace mcsweep

namespace mcsweep {
namespace {

std::string Identity(const std::string& yaml) {
  auto spec = ParseSweepSpec(yaml, "s.yaml", Algorithms());
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  return spec.ok() ? CanonicalSpec(*spec) : "";
}

TEST(SweepSpecTest, AnAliasInsideTheNodeItNamesIsRefusedWithItsLineAndKey) {
  // A cycle in the node graph: every walk over it recursed until the stack was gone (SIGSEGV).
  EXPECT_EQ(Error("name: q\nalgorithm: qlearning\nepisodes: 10\nparameters: &p\n  alpha: *p\n"),
            "s.yaml:5: parameters.alpha: an alias inside the node it names (a cycle); an alias "
            "may only repeat a node that ends before it");
  // Deeper, through a sequence, and as a key.
  EXPECT_NE(Error("name: q\nalgorithm: qlearning\nparameters:\n  alpha: &a [0.1, [0.2, *a]]\n")
                .find("s.yaml:4: parameters.alpha: an alias inside the node it names"),
            std::string::npos);
  EXPECT_NE(Error("&r {name: q, *r : 1}\n").find("s.yaml:1: an alias inside"), std::string::npos);
}

TEST(SweepSpecTest, AnAliasOfAFinishedNodeIsTakenAndExpansionIsBounded) {
  auto jobs = Expand(R"(
name: t
algorithm: qlearning
seeds: &s [1, 2]
parameters:
  alpha: &a [0.1, 0.2]
  gamma: *a
  bins: 10
)");
  ASSERT_TRUE(jobs.ok()) << jobs.status().message();
  ASSERT_EQ(jobs->size(), 2u * 2 * 2);
  EXPECT_EQ((*jobs)[2].params.Double("gamma"), 0.2);

  // Nine levels of ten aliases each: a few hundred bytes that expand to 10^9 nodes.
  std::string laughs = "name: q\nalgorithm: qlearning\nl0: &l0 [0.1]\n";
  for (int i = 1; i <= 9; ++i) {
    laughs += "l" + std::to_string(i) + ": &l" + std::to_string(i) + " [";
    for (int j = 0; j < 10; ++j) laughs += (j ? ", *l" : "*l") + std::to_string(i - 1);
    laughs += "]\n";
  }
  EXPECT_NE(Error(laughs).find(": l6: aliases expand the file to over 1000000 nodes"),
            std::string::npos)
      << Error(laughs);
}

TEST(SweepIdentityTest, TheSameMeaningInOtherWordsIsTheSameSweep) {
  const std::string base = Identity(
      "name: g\nalgorithm: qlearning\nseeds: [1, 2]\nparameters:\n  alpha: [0.1, 0.5]\n"
      "  gamma: 0.9\n");
  EXPECT_EQ(base, Identity("# a comment\nalgorithm: qlearning   # inline\nname: g\n"
                           "parameters:\n  gamma: 0.90\n  alpha:\n    - 1e-1\n    - 0.5\n"
                           "seeds:\n  - 1\n  - 2\n"));
  // Anything that changes a job, a seed or the order of the jobs is another sweep.
  for (const std::string other :
       {"name: g\nalgorithm: qlearning\nseeds: [1, 3]\nparameters:\n  alpha: [0.1, 0.5]\n"
        "  gamma: 0.9\n",
        "name: g\nalgorithm: qlearning\nseeds: [1, 2]\nparameters:\n  alpha: [0.5, 0.1]\n"
        "  gamma: 0.9\n",
        "name: g\nalgorithm: qlearning\nseeds: [1, 2]\nparameters:\n  alpha: [0.1, 0.5]\n"
        "  gamma: 0.99\n",
        "name: h\nalgorithm: qlearning\nseeds: [1, 2]\nparameters:\n  alpha: [0.1, 0.5]\n"
        "  gamma: 0.9\n",
        "name: g\nalgorithm: qlearning\nseeds: [1, 2]\nepisodes: 10\nparameters:\n"
        "  alpha: [0.1, 0.5]\n  gamma: 0.9\n",
        "name: g\nalgorithm: qlearning\nseeds: [1, 2]\nparameters:\n  alpha: [0.1, 0.5]\n"
        "  gamma: 0.9\nscheduler:\n  type: successive_halving\n"}) {
    EXPECT_NE(base, Identity(other)) << other;
  }
}

}  // namespace
}  // namespace mcsweep

namespace mcsweep {
namespace {

std::string ParseError(const std::string& yaml) {
  auto spec = ParseSweepSpec(yaml, "s.yaml", Algorithms());
  return spec.ok() ? "" : spec.status().message();
}

TEST(SweepSpecTest, ADistributionInAGridOrAMisspeltOneIsNamedAsSuch) {
  const std::string head = "name: d\nalgorithm: qlearning\n";
  EXPECT_EQ(ParseError(head + "parameters:\n  alpha: {log_uniform: [0.01, 1]}\n"),
            "s.yaml:4: parameters.alpha: {log_uniform: ...} is a distribution, drawn from only by "
            "a search: add method: random (or method: tpe) and count: N; a grid takes a value or a "
            "list");
  EXPECT_EQ(ParseError(head + "parameters:\n  alpha: {loguniform: [0.01, 1]}\n"),
            "s.yaml:4: parameters.alpha: unknown distribution 'loguniform' (did you mean "
            "log_uniform?); a parameter takes a value, a list of values, or with method: random "
            "or tpe {uniform|log_uniform|choice: ...}");
  EXPECT_EQ(ParseError(head + "method: random\ncount: 2\nparameters:\n"
                              "  alpha: {unifrom: [0.01, 1]}\n"),
            "s.yaml:6: parameters.alpha: unknown distribution 'unifrom' (did you mean uniform?); "
            "expected uniform, log_uniform or choice");
}

}  // namespace
}  // namespace mcsweep

namespace mcsweep {
namespace {

// The one rule the report and the dashboard draw parameter axes by.
TEST(SweepSpecTest, LogAxesAreTheLogUniformDrawsAndGridsOverDecades) {
  auto search = ParseSweepSpec(
      "name: s\nalgorithm: dqn\nmethod: random\ncount: 4\nparameters:\n"
      "  lr: {log_uniform: [0.0005, 0.002]}\n  hidden: {choice: [[24], [48]]}\n",
      "s.yaml", Algorithms());
  ASSERT_TRUE(search.ok()) << search.status().message();
  // Log-uniform though its range is less than a decade: the file says how it is drawn.
  EXPECT_EQ(LogScaleParameters(*search), (std::vector<std::string>{"lr"}));
  auto grid = ParseSweepSpec(
      "name: g\nalgorithm: qlearning\nparameters:\n  alpha: [0.001, 0.01, 0.1, 1.0]\n"
      "  gamma: [0.9, 0.99]\n  bins: [2, 20, 200, 1000]\n",
      "g.yaml", Algorithms());
  ASSERT_TRUE(grid.ok()) << grid.status().message();
  EXPECT_EQ(LogScaleParameters(*grid), (std::vector<std::string>{"alpha", "bins"}));
  EXPECT_TRUE(ValuesSpanDecades({0.001, 0.5}));
  EXPECT_FALSE(ValuesSpanDecades({0.01, 1.0}));  // exactly two decades: not more
  EXPECT_FALSE(ValuesSpanDecades({-1, 1000}));   // a log axis holds positive values only
  EXPECT_FALSE(ValuesSpanDecades({}));
  EXPECT_EQ(MethodName(search->method), "random");
}

// models: all, none or the best N, per sweep (the default, 10) or per configuration; anything
// else is refused with file, line and key. The default adds nothing to a sweep's identity, so
// files written before the key keep theirs; another rule is another sweep.
TEST(SweepSpecTest, ModelsKeyChoosesWhichAgentsAreKept) {
  const std::string head = "name: m\nalgorithm: qlearning\n";
  auto parse = [&](const std::string& models) {
    return ParseSweepSpec(head + models, "s.yaml", Algorithms());
  };
  auto plain = parse("");
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->models.keep, ModelsRule::Keep::kBest);
  EXPECT_EQ(plain->models.best, 10);
  EXPECT_FALSE(plain->models.per_configuration);
  EXPECT_EQ(parse("models: all\n")->models.keep, ModelsRule::Keep::kAll);
  EXPECT_EQ(parse("models: none\n")->models.keep, ModelsRule::Keep::kNone);
  auto per = parse("models: {best: 3, per: configuration}\n");
  ASSERT_TRUE(per.ok()) << per.status().message();
  EXPECT_EQ(per->models.best, 3);
  EXPECT_TRUE(per->models.per_configuration);
  EXPECT_FALSE(parse("models:\n  best: 3\n  per: sweep\n")->models.per_configuration);

  const std::vector<std::pair<std::string, std::string>> bad = {
      {"models: some\n",
       "s.yaml:3: models: expected all, none or a mapping {best: N, per: sweep | configuration}, "
       "got 'some'"},
      {"models: [1]\n",
       "s.yaml:3: models: expected all, none or a mapping {best: N, per: sweep | configuration}"},
      {"models: {best: 0}\n",
       "s.yaml:3: models.best: expected an integer in [1, 1000000], got '0'"},
      {"models: {per: sweep}\n", "s.yaml:3: models.best: missing"},
      {"models: {best: 2, per: seed}\n", "s.yaml:3: models.per: expected sweep or configuration"},
      {"models: {best: 2, keep: 1}\n", "s.yaml:3: models.keep: unknown key; expected best or per"},
  };
  for (const auto& [text, message] : bad) {
    auto spec = parse(text);
    ASSERT_FALSE(spec.ok()) << text;
    EXPECT_EQ(spec.status().message(), message);
  }

  EXPECT_EQ(CanonicalSpec(*plain), CanonicalSpec(*parse("models: {best: 10, per: sweep}\n")));
  EXPECT_EQ(CanonicalSpec(*plain).find("models"), std::string::npos);
  EXPECT_NE(CanonicalSpec(*plain), CanonicalSpec(*parse("models: all\n")));
  EXPECT_NE(CanonicalSpec(*per), CanonicalSpec(*parse("models: {best: 3}\n")));
}

TEST(SweepSpecTest, AProgramsParametersAreTypedByTheirValues) {
  auto spec = ParseSweepSpec(R"(
name: cartpole
algorithm: program
program: cartpole-numpy
timeout: 30
episodes: 200
seeds: [1, 2]
parameters:
  lr: [0.001, 0.01, 1]
  layers: [[32, 32], [64]]
  optimizer: [adam, sgd]
  batch: 64
  double_q: true
)",
                             "s.yaml", Algorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_EQ(spec->program, "cartpole-numpy");
  EXPECT_EQ(spec->timeout_seconds, 30);
  auto jobs = ExpandSweep(*spec, "s.yaml", Algorithms(), 1000);
  ASSERT_TRUE(jobs.ok()) << jobs.status().message();
  ASSERT_EQ(jobs->size(), 3u * 2 * 2 * 2);
  // An integer among reals is a real; words a choice; a list of lists an axis of lists.
  EXPECT_EQ((*jobs)[0].params.ToJson(),
            R"({"batch":64,"double_q":true,"episodes":200,"layers":[32,32],"lr":0.001,)"
            R"("optimizer":"adam"})");
  EXPECT_EQ(jobs->back().params.ToJson(),
            R"({"batch":64,"double_q":true,"episodes":200,"layers":[64],"lr":1.0,)"
            R"("optimizer":"sgd"})");
  // The default timeout, and a search over a program's parameters.
  auto search = ParseSweepSpec(R"(
name: s
algorithm: program
program: p
episodes: 10
method: random
count: 5
parameters:
  lr: {log_uniform: [1e-4, 1e-1]}
  width: {choice: [16, 32]}
)",
                               "s.yaml", Algorithms());
  ASSERT_TRUE(search.ok()) << search.status().message();
  EXPECT_EQ(search->timeout_seconds, 600);
  auto drawn = ExpandSweep(*search, "s.yaml", Algorithms(), 1000);
  ASSERT_TRUE(drawn.ok()) << drawn.status().message();
  ASSERT_EQ(search->distributions[0].draw, SweepSpec::Draw::kLogUniform);
  for (const JobSpec& job : *drawn) {
    // Drawn within the range, not one of its ends taken as a choice.
    EXPECT_GT(job.params.Double("lr"), 1e-4);
    EXPECT_LT(job.params.Double("lr"), 1e-1);
    EXPECT_TRUE(job.params.Int("width") == 16 || job.params.Int("width") == 32);
  }
}

TEST(SweepSpecTest, AProgramIsANameNeverAPathOrACommand) {
  const std::string head = "name: t\nalgorithm: program\nepisodes: 5\nprogram: ";
  for (const std::string& bad : std::vector<std::string>{
           "/bin/sh", "../trainer", "./train.py", "train; rm -rf ~", "$(reboot)", "a b", "`id`",
           "x|y", ".hidden", "-rf", std::string(65, 'a')}) {
    const std::string message = Error(head + "'" + bad + "'\n");
    EXPECT_NE(message.find("s.yaml:4: program: expected a program's name"), std::string::npos)
        << bad << ": " << message;
  }
  EXPECT_EQ(Error("name: t\nalgorithm: program\nepisodes: 5\n"),
            "s.yaml: program: missing (algorithm: program names the program its workers run, as "
            "program: NAME)");
  EXPECT_EQ(Error("name: t\nalgorithm: program\nprogram: p\n"),
            "s.yaml: episodes: missing (a program's jobs need their episode count)");
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nprogram: p\n"),
            "s.yaml:3: program: only with algorithm: program");
  EXPECT_EQ(Error("name: t\nalgorithm: program\nprogram: p\nepisodes: 5\ntimeout: 0\n"),
            "s.yaml:5: timeout: expected seconds in (0, 604800]");
  EXPECT_EQ(Error("name: t\nalgorithm: program\nprogram: p\nepisodes: 5\nmax_steps: 9\n"),
            "s.yaml:5: max_steps: a program keeps its own step limit; give it as a parameter");
  EXPECT_EQ(Error("name: t\nalgorithm: program\nprogram: p\nepisodes: 5\nparameters:\n"
                  "  x: [1, two]\n"),
            "s.yaml:6: parameters.x: its values mix numbers, flags, words and lists; a "
            "parameter has one type");
  EXPECT_EQ(Error("name: t\nalgorithm: program\nprogram: p\nepisodes: 5\nparameters:\n"
                  "  a-b: 1\n"),
            "s.yaml:6: parameters.a-b: expected a parameter name of 1 to 64 letters, digits and "
            "'_', not a digit first");
}

TEST(SweepIdentityTest, AProgramAndItsTimeoutAreTheSweepsMeaning) {
  const std::string base = "name: t\nalgorithm: program\nepisodes: 5\n";
  auto identity = [&](const std::string& rest) {
    auto spec = ParseSweepSpec(base + rest, "s.yaml", Algorithms());
    EXPECT_TRUE(spec.ok()) << spec.status().message();
    return spec.ok() ? CanonicalSpec(*spec) : "";
  };
  EXPECT_EQ(identity("program: a\n"), identity("program: a\ntimeout: 600\n"));
  EXPECT_NE(identity("program: a\n"), identity("program: b\n"));
  EXPECT_NE(identity("program: a\n"), identity("program: a\ntimeout: 60\n"));
  EXPECT_NE(identity("program: a\nparameters: {x: 1}\n"),
            identity("program: a\nparameters: {x: 1.0}\n"));
}

TEST(SweepSpecTest, AProgramsMetricScoresItsSchedulerAndItsSearch) {
  const std::string head =
      "name: t\nalgorithm: program\nprogram: p\nepisodes: 90\nparameters:\n  x: [1, 2, 3]\n";
  auto spec = ParseSweepSpec(
      head + "scheduler:\n  type: successive_halving\n  metric: val.loss\n  mode: min\n", "s.yaml",
      Algorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_EQ(spec->objective, ObjectiveOf(Objective::Kind::kMetric, "val.loss", true));
  auto max = ParseSweepSpec(head + "scheduler:\n  type: successive_halving\n  metric: val.loss\n",
                            "s.yaml", Algorithms());
  ASSERT_TRUE(max.ok());
  EXPECT_FALSE(max->objective.minimize);
  EXPECT_NE(CanonicalSpec(*spec), CanonicalSpec(*max));
  auto tpe = ParseSweepSpec(
      "name: t\nalgorithm: program\nprogram: p\nepisodes: 9\nmethod: tpe\ncount: 8\n"
      "tpe:\n  metric: entropy\n  mode: max\nparameters:\n  x: {uniform: [0, 1]}\n",
      "s.yaml", Algorithms());
  ASSERT_TRUE(tpe.ok()) << tpe.status().message();
  EXPECT_EQ(tpe->objective, ObjectiveOf(Objective::Kind::kMetric, "entropy", false));
  // A built-in trainer has no named metrics; a mode goes only with a metric.
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nscheduler:\n  type: median\n  metric: loss\n"),
            "s.yaml:5: scheduler.metric: expected reward, eval, steps or env_steps");
  EXPECT_EQ(Error(head + "scheduler:\n  type: median\n  mode: min\n"),
            "s.yaml:9: scheduler.mode: only with a metric (scheduler.metric), or in objective:");
  EXPECT_EQ(Error(head + "scheduler:\n  type: median\n  metric: a b\n"),
            "s.yaml:9: scheduler.metric: expected reward, steps, env_steps or the name of a metric "
            "the program reports");
}

// The objective, declared once: `objective:` says it, the sections that say nothing follow
// it, and a section that says otherwise is refused with its file, line and key.
TEST(SweepSpecTest, TheObjectiveIsDeclaredOnceAndEverySectionFollowsIt) {
  const std::string head =
      "name: t\nalgorithm: program\nprogram: p\nepisodes: 90\nmethod: tpe\ncount: 8\n"
      "parameters:\n  x: {uniform: [0, 1]}\n";
  const std::string objective =
      "objective: {metric: distance, mode: min, window: 20, over_seeds: quantile(0.25)}\n";
  auto spec = ParseSweepSpec(head + objective + "scheduler: {type: successive_halving}\n", "s.yaml",
                             Algorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_TRUE(spec->objective_declared);
  EXPECT_EQ(spec->objective.MetricName(), "distance");
  EXPECT_TRUE(spec->objective.minimize);
  EXPECT_EQ(spec->objective.window, 20);
  EXPECT_EQ(spec->objective.OverSeedsName(), "quantile(0.25)");
  // Sections that agree read as before.
  EXPECT_TRUE(ParseSweepSpec(head + objective + "tpe: {metric: distance, mode: min, window: 20}\n" +
                                 "scheduler: {type: median, metric: distance}\n",
                             "s.yaml", Algorithms())
                  .ok());
  EXPECT_EQ(Error(head + objective + "tpe: {metric: x}\n"),
            "s.yaml:10: tpe.metric: x here, but objective.metric is distance (line 9): the "
            "objective is declared once; drop this key or make them agree");
  EXPECT_EQ(Error(head + objective + "scheduler: {type: median, metric: distance, mode: max}\n"),
            "s.yaml:10: scheduler.mode: max here, but objective.mode is min (line 9): the "
            "objective is declared once; drop this key or make them agree");
  EXPECT_EQ(Error(head + objective + "tpe: {window: 50}\n"),
            "s.yaml:10: tpe.window: 50 here, but objective.window is 20 (line 9): the objective "
            "is declared once; drop this key or make them agree");
  // Without objective:, the sections must agree among themselves.
  EXPECT_EQ(
      Error(head + "tpe: {metric: distance, mode: min}\nscheduler: {type: median, metric: x}\n"),
      "s.yaml:10: scheduler.metric: x here, but tpe.metric is distance (line 9): the "
      "objective is declared once; drop this key or make them agree");
  EXPECT_EQ(Error(head + "objective: {metric: distance, over_seeds: max}\n"),
            "s.yaml:9: objective.over_seeds: expected mean, median, min or quantile(q) with q in "
            "[0, 1]");
  EXPECT_EQ(Error(head + "objective: {mode: min}\n"), "s.yaml:9: objective.metric: missing");
  EXPECT_EQ(Error(head + "objective: {metric: eval}\n"),
            "s.yaml:9: objective.metric: a program's jobs run no greedy evaluation");
  EXPECT_EQ(Error(head + "objective: {metric: distance, window: 91}\n"),
            "s.yaml:9: objective.window: expected an integer in [1, 90], got '91'");
  // Declared, it is part of the sweep's identity; what the sections imply is not (their files
  // from before keep theirs).
  auto plain =
      ParseSweepSpec(head + "tpe: {metric: distance, mode: min}\n", "s.yaml", Algorithms());
  auto declared =
      ParseSweepSpec(head + "objective: {metric: distance, mode: min}\n", "s.yaml", Algorithms());
  ASSERT_TRUE(plain.ok() && declared.ok());
  EXPECT_EQ(plain->objective, declared->objective);
  EXPECT_NE(CanonicalSpec(*plain), CanonicalSpec(*declared));
  EXPECT_EQ(CanonicalSpec(*plain).find("objective"), std::string::npos);
}

// Several objectives: each as objective: takes it, in order; the sections say nothing of them,
// and PBT and the schedulers, which rank by one, are refused; nsga2 proposes in generations.
TEST(SweepSpecTest, SeveralObjectivesAreDeclaredTogetherAndNothingElseRanksByOne) {
  const std::string head =
      "name: t\nalgorithm: qlearning\nepisodes: 100\nmethod: nsga2\ncount: 16\n"
      "nsga2: {population: 4}\nparameters:\n  alpha: {uniform: [0.1, 0.9]}\n";
  auto spec = ParseSweepSpec(
      head + "objectives: [{metric: reward}, {metric: env_steps}, {metric: steps, window: 10}]\n",
      "s.yaml", Algorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  ASSERT_EQ(spec->objectives.size(), 3u);
  EXPECT_EQ(spec->objective, Objective());
  EXPECT_EQ(spec->objectives[1], ObjectiveOf(Objective::Kind::kEnvSteps, "", true));
  EXPECT_EQ(spec->objectives[2].window, 10);
  EXPECT_EQ(spec->AllObjectives().size(), 3u);
  EXPECT_EQ(spec->method, SweepSpec::Method::kNsga2);
  EXPECT_EQ(spec->tpe_batch, 4);
  EXPECT_TRUE(spec->searched());
  auto first = ExpandSweep(*spec, "s.yaml", Algorithms(), 100);
  ASSERT_TRUE(first.ok()) << first.status().message();
  EXPECT_EQ(first->size(), 4u);  // the first generation
  auto one = ParseSweepSpec(head + "objectives: [{metric: reward}, {metric: env_steps}]\n",
                            "s.yaml", Algorithms());
  ASSERT_TRUE(one.ok());
  EXPECT_NE(CanonicalSpec(*one), CanonicalSpec(*spec));
  const std::string two = "objectives: [{metric: reward}, {metric: env_steps}]\n";
  EXPECT_EQ(Error(head + "objectives: [{metric: reward}]\n"),
            "s.yaml:9: objectives: expected a list of 2 to 8 objectives (one: objective:)");
  EXPECT_EQ(Error(head + two + "objective: reward\n"),
            "s.yaml:10: objective: one of objective: and objectives:, not both");
  EXPECT_EQ(Error(head + "objectives: [{metric: reward}, {metric: reward, mode: min}]\n"),
            "s.yaml:9: objectives[1]: reward is an objective twice");
  EXPECT_EQ(Error(head + "objectives: [{metric: reward}, {metric: loss}]\n"),
            "s.yaml:9: objectives[1].metric: expected reward, eval, steps or env_steps");
  EXPECT_TRUE(
      ParseSweepSpec(head + two + "scheduler: {type: median}\n", "s.yaml", Algorithms()).ok());
  EXPECT_EQ(Error(head + two + "scheduler: {type: median, metric: reward}\n"),
            "s.yaml:10: scheduler.metric: with several objectives (objectives:) every part ranks "
            "by them all; drop this key");
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nnsga2: {population: 4}\n"),
            "s.yaml:3: nsga2: only with method: nsga2");
  EXPECT_EQ(Error("name: t\nalgorithm: qlearning\nmethod: nsga2\ncount: 4\nnsga2: {size: 4}\n"),
            "s.yaml:5: nsga2.size: unknown key; expected population");
}

// With nothing said: reward where a section scores (its default), else eval where every job
// evaluates within its episodes, else reward; steps is minimised unless told otherwise.
TEST(SweepSpecTest, WithoutAWordTheObjectiveIsWhatTheSweepAlwaysRankedBy) {
  const auto objective = [](const std::string& extra) {
    auto spec = ParseSweepSpec("name: t\nalgorithm: qlearning\nepisodes: 1000\n" + extra, "s.yaml",
                               Algorithms());
    EXPECT_TRUE(spec.ok()) << spec.status().message();
    return spec.ok() ? spec->objective : Objective();
  };
  EXPECT_EQ(objective(""), Objective());
  EXPECT_EQ(objective("parameters: {eval_every: 100}\n").kind, Objective::Kind::kEval);
  EXPECT_EQ(objective("parameters: {eval_every: 2000}\n").kind, Objective::Kind::kReward);
  EXPECT_EQ(objective("parameters: {eval_every: [0, 100]}\n").kind, Objective::Kind::kReward);
  EXPECT_EQ(objective("parameters: {eval_every: 100}\nscheduler: {type: median}\n").kind,
            Objective::Kind::kReward);
  EXPECT_EQ(objective("objective: steps\n"), ObjectiveOf(Objective::Kind::kSteps, "", true));
  EXPECT_EQ(objective("objective: {metric: steps, mode: max}\n").minimize, false);
}

}  // namespace
}  // namespace mcsweep

namespace mcsweep {
namespace {

TEST(WithCountTest, RewritesTheCountAndKeepsEveryOtherByte) {
  const std::string text = "name: s\nmethod: random   # a search\ncount: 12  # twelve\nseed: 3\n";
  auto grown = WithCount(text, 40);
  ASSERT_TRUE(grown.ok()) << grown.status().message();
  EXPECT_EQ(*grown, "name: s\nmethod: random   # a search\ncount: 40  # twelve\nseed: 3\n");
  EXPECT_FALSE(WithCount("name: s\n", 4).ok());        // no count
  EXPECT_FALSE(WithCount("count: \"12\"\n", 4).ok());  // not a plain integer
  EXPECT_FALSE(WithCount("count: [1\n", 4).ok());      // not YAML
  // A count inside another mapping is not the sweep's.
  EXPECT_FALSE(WithCount("nsga2: {count: 3}\n", 4).ok());
}

}  // namespace
}  // namespace mcsweep

namespace mcsweep {
namespace {

// A search of alpha, bins and policy with `extra` lines after its parameters.
std::string Searched(const std::string& method, const std::string& extra) {
  return "name: s\nalgorithm: qlearning\nepisodes: 10\nmethod: " + method +
         "\ncount: 6\nseed: 4\nparameters:\n  alpha: {uniform: [0.1, 0.9]}\n"
         "  bins: {uniform: [10, 40]}\n  policy: [epsilon_greedy, greedy]\n  gamma: 0.9\n" +
         extra;
}

TEST(SearchExtrasTest, EnqueueStartFromBudgetAndMaxConcurrentAreRead) {
  auto spec = ParseSweepSpec(
      Searched("tpe",
               "enqueue:\n  - {alpha: 0.25, policy: greedy}\n  - {bins: 12}\n"
               "start_from: {db: old.db, sweep: 3}\n"
               "budget: {seconds: 60, target: -150, max_failed: 2}\nmax_concurrent: 4\n"),
      "s.yaml", Algorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  ASSERT_EQ(spec->enqueued.size(), 2u);
  EXPECT_EQ(spec->enqueued[0].size(), 2u);
  EXPECT_EQ(std::get<double>(spec->enqueued[0][0].second), 0.25);
  EXPECT_EQ(std::get<int64_t>(spec->enqueued[1][0].second), 12);
  ASSERT_TRUE(spec->start_from);
  EXPECT_EQ(spec->start_from->db, "old.db");
  EXPECT_EQ(spec->start_from->sweep, 3);
  ASSERT_TRUE(spec->budget && spec->budget->target);
  EXPECT_EQ(spec->budget->seconds, 60);
  EXPECT_EQ(*spec->budget->target, -150);
  EXPECT_EQ(spec->budget->max_failed, 2);
  EXPECT_EQ(spec->max_concurrent, 4);
  EXPECT_TRUE(spec->batched());
  // A random search with a budget is queued in batches (its own size), one without is not.
  auto random = ParseSweepSpec(Searched("random", "budget: {target: -100, batch: 2}\n"), "s.yaml",
                               Algorithms());
  ASSERT_TRUE(random.ok()) << random.status().message();
  EXPECT_TRUE(random->batched());
  EXPECT_EQ(random->tpe_batch, 2);
  EXPECT_FALSE((*ParseSweepSpec(Searched("random", ""), "s.yaml", Algorithms())).batched());
}

TEST(SearchExtrasTest, ABadExtraIsRefusedWithItsFileLineAndKey) {
  const auto refused = [](const std::string& yaml, const std::string& expected) {
    auto spec = ParseSweepSpec(yaml, "s.yaml", Algorithms());
    ASSERT_FALSE(spec.ok()) << yaml;
    EXPECT_NE(spec.status().message().find(expected), std::string::npos) << spec.status().message();
  };
  // The parameters end on line 11; the extras start on line 12.
  refused(Searched("tpe", "enqueue:\n  - {alpha: 0.2, lr: 1}\n"),
          "s.yaml:13: enqueue[0].lr: unknown parameter; expected one of the sampled ones: "
          "alpha, bins, policy");
  refused(Searched("tpe", "enqueue:\n  - {gamma: 0.5}\n"),
          "s.yaml:13: enqueue[0].gamma: not sampled in this sweep");
  refused(Searched("tpe", "enqueue:\n  - {alpha: 0.95}\n"),
          "s.yaml:13: enqueue[0].alpha: 0.95 is outside its distribution ([0.1, 0.9])");
  refused(Searched("tpe", "enqueue:\n  - {policy: random}\n"),
          "enqueue[0].policy: random is outside its distribution (one of its choices)");
  refused(Searched("tpe", "enqueue:\n  - {alpha: high}\n"), "s.yaml:13: enqueue[0].alpha:");
  refused(Searched("tpe",
                   "enqueue: [{bins: 11}, {bins: 12}, {bins: 13}, {bins: 14}, {bins: 15}, "
                   "{bins: 16}, {bins: 17}]\n"),
          "s.yaml:12: enqueue: 7 configurations; expected at most its count, 6");
  refused(Searched("tpe", "enqueue: {alpha: 0.2}\n"),
          "s.yaml:12: enqueue: expected a non-empty list");
  refused(
      "name: g\nalgorithm: qlearning\nparameters:\n  alpha: [0.1, 0.2]\nenqueue: [{alpha: 0.1}]\n",
      "s.yaml:5: enqueue: only with method: random, tpe, nsga2 or cmaes");
  refused(Searched("random", "start_from: {db: a.db, sweep: 1}\n"),
          "s.yaml:12: start_from: only with method: tpe");
  refused(Searched("tpe", "start_from: {db: a.db}\n"), "start_from.sweep: missing");
  refused(Searched("tpe", "start_from: {db: a.db, sweep: 0}\n"), "s.yaml:12: start_from.sweep:");
  refused(Searched("tpe", "start_from: {db: a.db, sweep: 1, table: x}\n"),
          "s.yaml:12: start_from.table: unknown key; expected db or sweep");
  refused(Searched("tpe", "budget: {hours: 2}\n"),
          "s.yaml:12: budget.hours: unknown key; expected seconds, target, max_failed or batch");
  refused(Searched("tpe", "budget: {seconds: -1}\n"),
          "s.yaml:12: budget.seconds: expected a number of seconds in (0, 1e9]");
  refused(Searched("tpe", "budget: {target: .nan}\n"), "budget.target: expected a finite number");
  refused(Searched("tpe", "budget: {max_failed: 0}\n"), "s.yaml:12: budget.max_failed:");
  refused(Searched("tpe", "budget: {batch: 2}\n"),
          "s.yaml:12: budget.batch: only for a random search");
  refused("name: g\nalgorithm: qlearning\nparameters:\n  alpha: [0.1, 0.2]\nbudget: {seconds: 5}\n",
          "s.yaml:5: budget: only with method: random, tpe, nsga2 or cmaes");
  refused(
      Searched("tpe", "objectives: [reward, {metric: steps, mode: min}]\nbudget: {target: 1}\n"),
      "budget.target: a target needs one objective; this sweep has 2");
  refused(Searched("tpe", "max_concurrent: -1\n"), "s.yaml:12: max_concurrent:");
}

TEST(SearchExtrasTest, WhatRunsAndWhereItStopsArePartOfTheIdentityButHowManyAtOnceIsNot) {
  const auto identity = [](const std::string& extra) {
    return CanonicalSpec(*ParseSweepSpec(Searched("tpe", extra), "s.yaml", Algorithms()));
  };
  const std::string plain = identity("");
  EXPECT_EQ(identity("max_concurrent: 3\n"), plain);
  EXPECT_NE(identity("enqueue: [{alpha: 0.2}]\n"), plain);
  EXPECT_NE(identity("enqueue: [{alpha: 0.2}]\n"), identity("enqueue: [{alpha: 0.3}]\n"));
  EXPECT_NE(identity("start_from: {db: a.db, sweep: 1}\n"), plain);
  EXPECT_NE(identity("start_from: {db: a.db, sweep: 1}\n"),
            identity("start_from: {db: a.db, sweep: 2}\n"));
  EXPECT_NE(identity("budget: {target: -100}\n"), identity("budget: {target: -90}\n"));
  EXPECT_NE(identity("budget: {max_failed: 2}\n"), plain);
}

TEST(ResourcesSpecTest, CountsAndParametersAreReadAndEachJobsDemandFollows) {
  auto spec = ParseSweepSpec(
      "name: r\nalgorithm: qlearning\nresources: {cpus: {param: bins}, gpus: 2, memory_mib: 512}\n"
      "parameters:\n  bins: [4, 8]\n",
      "s.yaml", Algorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_TRUE(spec->resources.given);
  EXPECT_EQ(spec->resources.cpus.param, "bins");
  EXPECT_EQ(spec->resources.gpus.value, 2);
  auto jobs = ExpandSweep(*spec, "s.yaml", Algorithms(), 1000);
  ASSERT_TRUE(jobs.ok()) << jobs.status().message();
  const std::vector<Resources> asked = {*JobResources(spec->resources, (*jobs)[0].params.ToJson()),
                                        *JobResources(spec->resources, (*jobs)[1].params.ToJson())};
  EXPECT_EQ(asked[0], (Resources{4, 2, 512}));
  EXPECT_EQ(asked[1], (Resources{8, 2, 512}));
  // Without a resources: section every job asks one CPU.
  auto plain = ParseSweepSpec("name: p\nalgorithm: qlearning\n", "s.yaml", Algorithms());
  EXPECT_EQ(*JobResources(plain->resources, "{}"), (Resources{1, 0, 0}));
  // Where a job runs, not what it computes: no part of the identity.
  EXPECT_EQ(
      CanonicalSpec(*spec),
      CanonicalSpec(*ParseSweepSpec("name: r\nalgorithm: qlearning\nparameters:\n  bins: [4, 8]\n",
                                    "s.yaml", Algorithms())));
}

TEST(ResourcesSpecTest, ABadAmountIsRefusedWithItsFileLineAndKey) {
  const auto refused = [](const std::string& resources, const std::string& expected) {
    const std::string yaml =
        "name: r\nalgorithm: qlearning\nparameters:\n  bins: [4, 1000]\n"
        "  alpha: [0.1, 0.2]\nresources: " +
        resources + "\n";
    auto spec = ParseSweepSpec(yaml, "s.yaml", Algorithms());
    Status s = spec.status();
    if (spec.ok()) s = ExpandSweep(*spec, "s.yaml", Algorithms(), 1000).status();
    ASSERT_FALSE(s.ok()) << resources;
    EXPECT_NE(s.message().find(expected), std::string::npos) << s.message();
  };
  refused("{cpus: 0}", "s.yaml:6: resources.cpus:");
  refused("{cpus: -2}", "s.yaml:6: resources.cpus:");
  refused("{gpus: 65}", "s.yaml:6: resources.gpus:");
  refused("{memory_mib: 99999999999}", "s.yaml:6: resources.memory_mib:");
  refused("{disks: 1}",
          "s.yaml:6: resources.disks: unknown key; expected cpus, gpus or memory_mib");
  refused("{cpus: {param: alpha}}", "resources.cpus.param: 'alpha' is no integer parameter");
  refused("{cpus: {param: nope}}", "resources.cpus.param: 'nope' is no integer parameter");
  refused("{cpus: {from: bins}}", "s.yaml:6: resources.cpus: expected a count or {param: NAME}");
  refused("4", "s.yaml:6: resources: expected a mapping of cpus, gpus and memory_mib");
  // A parameter's value out of bounds in some job: refused at expansion, naming it.
  refused("{gpus: {param: bins}}", "s.yaml: resources.gpus: 1000 (its bins) is out of [0, 64]");
}

TEST(WithTopLevelIntTest, WritesTheValueInPlaceOrAddsTheKey) {
  auto set = WithTopLevelInt("name: s\nmax_concurrent: 4  # four\ncount: 3\n", "max_concurrent", 2);
  ASSERT_TRUE(set.ok());
  EXPECT_EQ(*set, "name: s\nmax_concurrent: 2  # four\ncount: 3\n");
  auto added = WithTopLevelInt("name: s\ncount: 3", "max_concurrent", 7);
  ASSERT_TRUE(added.ok());
  EXPECT_EQ(*added, "name: s\ncount: 3\nmax_concurrent: 7\n");
  EXPECT_FALSE(WithTopLevelInt("max_concurrent: [1]\n", "max_concurrent", 2).ok());
  EXPECT_FALSE(WithTopLevelInt("- a\n", "max_concurrent", 2).ok());  // not a mapping
}

// The configurations of `jobs`, each once (seeds left out), as their parameters' JSON.
std::vector<std::string> Configurations(const std::vector<JobSpec>& jobs) {
  std::vector<std::string> out;
  for (const JobSpec& j : jobs) {
    if (out.empty() || out.back() != j.params.ToJson()) out.push_back(j.params.ToJson());
  }
  return out;
}

TEST(SearchExtrasTest, EnqueuedConfigurationsComeFirstAndEveryOtherDrawIsUnchanged) {
  for (const std::string method : {"random", "tpe"}) {
    SCOPED_TRACE(method);
    auto plain = Expand(Searched(method, ""));
    auto given = Expand(Searched(method, "enqueue: [{alpha: 0.5, bins: 33}, {policy: greedy}]\n"));
    ASSERT_TRUE(plain.ok() && given.ok()) << given.status().message();
    const auto a = Configurations(*plain), b = Configurations(*given);
    ASSERT_EQ(a.size(), b.size());
    ASSERT_GE(a.size(), 3u);
    EXPECT_EQ((*given)[0].params.Double("alpha"), 0.5);
    EXPECT_EQ((*given)[0].params.Int("bins"), 33);
    EXPECT_EQ((*given)[0].params.Choice("policy"), (*plain)[0].params.Choice("policy"));
    EXPECT_EQ((*given)[1].params.Choice("policy"), "greedy");
    EXPECT_EQ((*given)[1].params.Double("alpha"), (*plain)[1].params.Double("alpha"));
    for (size_t i = 2; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << i;
  }
}

TEST(SearchExtrasTest, ARandomSearchWithABudgetIsItsDrawsInBatches) {
  const AlgorithmParams algorithms = Algorithms();
  auto whole = Expand(Searched("random", ""));
  auto spec =
      ParseSweepSpec(Searched("random", "budget: {target: -1, batch: 4}\n"), "s.yaml", algorithms);
  ASSERT_TRUE(whole.ok() && spec.ok());
  auto first = ExpandSweep(*spec, "s.yaml", algorithms, 1000);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->size(), 4u);  // its first batch only
  ASSERT_EQ(TpeBatchCount(*spec), 2);
  std::vector<JobSpec> batched;
  for (int64_t b = 0; b < 2; ++b) {
    auto jobs = ExpandTpeBatch(*spec, "s.yaml", algorithms, {}, b);
    ASSERT_TRUE(jobs.ok());
    batched.insert(batched.end(), jobs->begin(), jobs->end());
  }
  EXPECT_EQ(Configurations(batched), Configurations(*whole));
}

}  // namespace
}  // namespace mcsweep

namespace mcsweep {
namespace {

TEST(CmaesSpecTest, ACmaesSearchIsItsGenerationsInBatchesAndRefusesWhatItCannotSearch) {
  const std::string file =
      "name: c\nalgorithm: qlearning\nepisodes: 10\nmethod: cmaes\ncount: 13\nseed: 2\n"
      "parameters:\n  alpha: {log_uniform: [0.01, 0.9]}\n  bins: {uniform: [10, 40]}\n";
  auto spec = ParseSweepSpec(file, "s.yaml", Algorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_TRUE(spec->batched());
  EXPECT_EQ(spec->tpe_batch, 6);  // 4 + floor(3 ln 2)
  auto first = ExpandSweep(*spec, "s.yaml", Algorithms(), 1000);
  ASSERT_TRUE(first.ok()) << first.status().message();
  ASSERT_EQ(first->size(), 6u);
  for (const JobSpec& j : *first) {
    EXPECT_GE(j.params.Double("alpha"), 0.01);
    EXPECT_LE(j.params.Double("alpha"), 0.9);
    EXPECT_GE(j.params.Int("bins"), 10);
    EXPECT_LE(j.params.Int("bins"), 40);
  }
  auto sized =
      ParseSweepSpec(file + "cmaes: {population: 4, restarts: false}\n", "s.yaml", Algorithms());
  ASSERT_TRUE(sized.ok()) << sized.status().message();
  EXPECT_EQ(sized->tpe_batch, 4);
  EXPECT_FALSE(sized->cma_restarts);
  EXPECT_NE(CanonicalSpec(*sized), CanonicalSpec(*spec));
  const auto refused = [](const std::string& yaml, const std::string& expected) {
    auto s = ParseSweepSpec(yaml, "s.yaml", Algorithms());
    ASSERT_FALSE(s.ok()) << yaml;
    EXPECT_NE(s.status().message().find(expected), std::string::npos) << s.status().message();
  };
  refused(file + "  policy: [greedy, random]\n",
          "s.yaml:10: parameters.policy: CMA-ES covers real and integer ranges");
  refused(file + "objectives: [reward, {metric: steps, mode: min}]\n",
          "objectives: CMA-ES ranks by one objective");
  refused(file + "cmaes: {population: 1}\n", "s.yaml:10: cmaes.population:");
  refused(file + "cmaes: {sigma: 0.3}\n",
          "cmaes.sigma: unknown key; expected population or restarts");
  refused(file + "cmaes: {restarts: maybe}\n", "cmaes.restarts: expected true or false");
  refused(Searched("tpe", "cmaes: {population: 4}\n"), "cmaes: only with method: cmaes");
}

}  // namespace
}  // namespace mcsweep
