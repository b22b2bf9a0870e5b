// A search's extras end to end: a TPE search that starts from an earlier sweep, runs given
// configurations first and stops at its budget's target stores the same database on 1 or 2
// threads and through a real coordinator killed mid-way (the earlier database gone by its
// restart); `mcsweep update` bounds a sweep's running jobs through a coordinator, and the bound
// holds after the coordinator is killed and restarted.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "tests/e2e/db_contents.h"
#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::Contents;
using test::FirstDifference;
using test::SettledContents;

// The earlier search: TPE over alpha and gamma.
std::string Earlier() {
  return R"(name: earlier
algorithm: qlearning
episodes: 300
method: tpe
count: 6
seed: 1
parameters:
  alpha: {log_uniform: [0.01, 0.5]}
  gamma: {uniform: [0.9, 1.0]}
tpe: {batch: 3, startup: 3}
)";
}

// The later search of `episodes` per job, on a narrower alpha: it starts from `db`'s sweep 1,
// runs two given configurations first, and has `extra` lines.
std::string Later(const std::string& db, int episodes, const std::string& extra) {
  return fmt::format(R"(name: later
algorithm: qlearning
episodes: {}
method: tpe
count: 12
seed: 2
parameters:
  alpha: {{log_uniform: [0.01, 0.2]}}
  gamma: {{uniform: [0.9, 1.0]}}
tpe: {{batch: 4, startup: 4}}
start_from: {{db: {}, sweep: 1}}
enqueue:
  - {{alpha: 0.1, gamma: 0.99}}
  - {{alpha: 0.05}}
{})",
                     episodes, db, extra);
}

// The best score of sweep 1's first `n` jobs in `db` (one seed each: a job is a configuration).
double BestOfFirst(const std::string& db, size_t n) {
  auto store = ResultsReader::Open(db);
  EXPECT_TRUE(store.ok());
  auto jobs = (*store)->Results(1);
  EXPECT_TRUE(jobs.ok() && jobs->size() >= n);
  double best = -1e300;
  for (size_t i = 0; i < n; ++i) best = std::max(best, (*jobs)[i].scores.at(0));
  return best;
}

class SearchExtrasTest : public test::E2eTest {};

TEST_F(SearchExtrasTest, AWarmStartedSearchStopsAtItsTargetAlikeOnOneOrTwoThreads) {
  const std::string earlier = RunEmbedded(Earlier(), 2);
  // The target: what its first batch reaches, so the budget ends it after that batch.
  const double target = BestOfFirst(RunEmbedded(Later(earlier, 300, ""), 2), 4);
  const std::string budget = fmt::format("budget: {{target: {:.17g}}}\n", target);
  const std::string one = RunEmbedded(Later(earlier, 300, budget), 1);
  const std::string contents = Contents(one);
  EXPECT_EQ(FirstDifference(Contents(RunEmbedded(Later(earlier, 300, budget), 2)), contents), "");
  auto store = ResultsReader::Open(one);
  ASSERT_TRUE(store.ok());
  const SweepCounts c = (*(*store)->Counts(1))[0];
  EXPECT_EQ(c.done, 4);
  EXPECT_EQ(c.to_propose, 0);
  EXPECT_NE(c.search_end.find("reaching the target"), std::string::npos) << c.search_end;
  // What it started from is kept with it: the earlier sweep's 6 configurations, less those
  // outside the narrower alpha.
  EXPECT_NE(contents.find("## warm_trials\n1|0|"), std::string::npos);
  const auto results = *(*store)->Results(1);
  EXPECT_NE(results[0].params_json.find("\"alpha\":0.1,"), std::string::npos);
  EXPECT_NE(results[0].params_json.find("\"gamma\":0.99,"), std::string::npos);
  EXPECT_NE(results[1].params_json.find("\"alpha\":0.05,"), std::string::npos);
  // `status` says why it ended.
  const auto status = test::RunMcsweep({"status", "1", "--db", one});
  EXPECT_NE(status.out.find("sweep 1: its budget ended the search: a configuration scored"),
            std::string::npos)
      << status.out;
}

TEST_F(SearchExtrasTest, ThroughACoordinatorKilledMidWayTheWarmStartedSearchIsTheSame) {
  const std::string earlier = RunEmbedded(Earlier(), 2);
  const std::string copy = (dir_.path() / "earlier-copy.db").string();
  std::filesystem::copy_file(earlier, copy);
  // Jobs long enough to be killed among; at most one runs at once; its budget's target what
  // its first two batches reach, so it ends after the first or the second.
  const double target = BestOfFirst(RunEmbedded(Later(copy, 3000, ""), 2), 8);
  const std::string spec =
      Later(copy, 3000, fmt::format("max_concurrent: 1\nbudget: {{target: {:.17g}}}\n", target));
  const std::string whole = Contents(RunEmbedded(spec, 2));
  const std::string db = (dir_.path() / "coordinated.db").string();
  // Killed while its first batch runs: the budget is decided after the restart.
  KillTheCoordinatorMidWay(spec, db, [&copy](ResultsReader& store) {
    auto jobs = store.Results(1);
    const bool reached = jobs.ok() && !jobs->empty() && jobs->front().episodes > 0;
    // Gone before the restart: what the search started from is read from its own database.
    if (reached) std::filesystem::remove(copy);
    return reached;
  });
  EXPECT_FALSE(std::filesystem::exists(copy));
  EXPECT_EQ(FirstDifference(SettledContents(db, whole), whole), "");
  auto store = ResultsReader::Open(db);
  ASSERT_TRUE(store.ok());
  const SweepCounts c = (*(*store)->Counts(1))[0];
  EXPECT_NE(c.search_end.find("reaching the target"), std::string::npos) << c.search_end;
  EXPECT_LE(c.done, 8);
}

// A random search of 6 jobs long enough to watch, at most `limit` at once.
std::string Limited(int limit) {
  return fmt::format(R"(name: limited
algorithm: qlearning
episodes: 4000
method: random
count: 6
seed: 3
parameters:
  alpha: {{uniform: [0.05, 0.5]}}
max_concurrent: {}  # at once
)",
                     limit);
}

TEST_F(SearchExtrasTest, UpdateBoundsTheRunningJobsThroughACoordinatorAndARestart) {
  const std::vector<std::string> fast = {"--heartbeat-ms", "200", "--liveness", "3"};
  const std::string db = (dir_.path() / "limited.db").string();
  auto coordinator = StartCoordinator(db, fast);
  const std::string endpoint = endpoint_;
  // Three workers, any of which would take a job.
  auto w1 = StartWorker("w1", {"--heartbeat-ms", "200"});
  auto w2 = StartWorker("w2", {"--heartbeat-ms", "200"});
  auto w3 = StartWorker("w3", {"--heartbeat-ms", "200"});
  ASSERT_TRUE(WaitForWorkers(3, 30s)) << coordinator->err();
  const std::string file = test::WriteFile(dir_, "limited.yaml", Limited(1));
  ASSERT_EQ(test::RunMcsweep({"submit", file, "--coordinator", endpoint}).exit_code, 0);
  // The most running at once, by `mcsweep status` through the coordinator, until `until` holds
  // of the counts (at most 120 s).
  const auto most_running = [&](const std::function<bool(const SweepCounts&)>& until) {
    int64_t most = 0;
    for (const auto deadline = std::chrono::steady_clock::now() + 120s;
         std::chrono::steady_clock::now() < deadline; std::this_thread::sleep_for(20ms)) {
      auto store = ResultsReader::Open(db);
      if (!store.ok()) continue;
      auto counts = (*store)->Counts(1);
      if (!counts.ok() || counts->empty()) continue;
      most = std::max(most, (*counts)[0].running);
      if (until((*counts)[0])) break;
    }
    return most;
  };
  // Never more than its bound (a first job quicker than a poll may never be seen running).
  EXPECT_LE(most_running([](const SweepCounts& c) { return c.done >= 1; }), 1);

  // Nothing to change, an unknown sweep: refused, saying so.
  const auto nothing = test::RunMcsweep({"update", "1", "--coordinator", endpoint});
  EXPECT_EQ(nothing.exit_code, 2);
  EXPECT_NE(nothing.err.find("nothing to change"), std::string::npos) << nothing.err;
  const auto unknown =
      test::RunMcsweep({"update", "9", "--max-concurrent", "2", "--coordinator", endpoint});
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.err.find("no sweep 9"), std::string::npos) << unknown.err;

  const auto raised =
      test::RunMcsweep({"update", "1", "--max-concurrent", "2", "--coordinator", endpoint});
  ASSERT_EQ(raised.exit_code, 0) << raised.err;
  EXPECT_NE(raised.err.find("sweep 1: max_concurrent: 1 -> 2 (6 jobs in all)"), std::string::npos)
      << raised.err;
  // Killed and restarted: the limit is in its stored file.
  coordinator->Signal(SIGKILL);
  ASSERT_EQ(coordinator->Wait(5s), -1);
  auto restarted = StartCoordinator(db, fast, endpoint);
  ASSERT_EQ(endpoint_, endpoint) << restarted->err();
  EXPECT_LE(most_running([](const SweepCounts& c) { return c.done == 6; }), 2);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 120s)) << restarted->err();
  // What it stored is what the file with the new limit stores, run anywhere.
  std::string updated = Limited(1);
  updated.replace(updated.find("max_concurrent: 1"), 17, "max_concurrent: 2");
  const std::string expected = Contents(RunEmbedded(updated, 2));
  EXPECT_EQ(FirstDifference(SettledContents(db, expected), expected), "");
}

// A TPE search where epsilon exists only under the epsilon-greedy policy (Q-learning's own
// condition, besides the file's), with `episodes` per job.
std::string Conditional(int episodes) {
  return fmt::format(R"(name: conditional
algorithm: qlearning
episodes: {}
method: tpe
count: 12
seed: 4
parameters:
  policy: [epsilon_greedy, greedy]
  alpha: {{log_uniform: [0.05, 0.5]}}
  epsilon: {{uniform: [0.1, 1.0], when: {{policy: epsilon_greedy}}}}
  bins: {{uniform: [10, 40], when: {{policy: greedy}}}}
tpe: {{batch: 4, startup: 4}}
)",
                     episodes);
}

TEST_F(SearchExtrasTest, AConditionalSearchListsEachParameterOnlyWhereItExists) {
  const std::string db = RunEmbedded(Conditional(300), 1);
  EXPECT_EQ(FirstDifference(Contents(RunEmbedded(Conditional(300), 2)), Contents(db)), "");
  auto store = ResultsReader::Open(db);
  ASSERT_TRUE(store.ok());
  const auto jobs = *(*store)->Results(1);
  ASSERT_EQ(jobs.size(), 12u);
  int greedy = 0;
  for (const JobResult& j : jobs) {
    const bool is_greedy = j.params_json.find("\"policy\":\"greedy\"") != std::string::npos;
    greedy += is_greedy;
    // epsilon (and its decay and floor, the trainer's own condition) only where it is read.
    EXPECT_EQ(j.params_json.find("\"epsilon\":") == std::string::npos, is_greedy) << j.params_json;
    EXPECT_EQ(j.params_json.find("\"epsilon_decay\":") == std::string::npos, is_greedy);
    EXPECT_EQ(j.params_json.find("\"bins\":") != std::string::npos, is_greedy);
  }
  EXPECT_GT(greedy, 0);
  EXPECT_LT(greedy, 12);
  // The table shows "-" where a job has no value.
  const auto table = test::RunMcsweep({"results", "1", "--db", db});
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find(" -  "), std::string::npos) << table.out;
  // best writes the best configuration's file with only what it has.
  const std::string best_file = (dir_.path() / "best.yaml").string();
  const auto best = test::RunMcsweep({"best", "1", "--db", db, "--out", best_file});
  ASSERT_EQ(best.exit_code, 0) << best.err;
  const auto again = test::RunMcsweep({"run", best_file, "--db", (dir_.path() / "b.db").string()});
  EXPECT_EQ(again.exit_code, 0) << again.err;
}

TEST_F(SearchExtrasTest, AConditionalSearchThroughACoordinatorKilledMidWayIsTheSame) {
  const std::string whole = Contents(RunEmbedded(Conditional(3000), 2));
  const std::string db = (dir_.path() / "conditional.db").string();
  // Killed while its first batch runs (its greedy jobs are quick).
  KillTheCoordinatorMidWay(Conditional(3000), db, [](ResultsReader& store) {
    auto jobs = store.Results(1);
    return jobs.ok() && !jobs->empty() && jobs->front().episodes > 0;
  });
  EXPECT_EQ(FirstDifference(SettledContents(db, whole), whole), "");
}

// A CMA-ES search of Q-learning's alpha and gamma: `count` configurations (generations of 6),
// `episodes` each. Every model kept: which ones the default rule drops after a coordinator
// restart is the models rule's question, not the search's.
std::string Cma(int count, int episodes = 300) {
  return fmt::format(R"(name: cma
algorithm: qlearning
episodes: {}
method: cmaes
count: {}  # configurations
seed: 6
models: all
parameters:
  alpha: {{log_uniform: [0.01, 0.5]}}
  gamma: {{uniform: [0.9, 1.0]}}
)",
                     episodes, count);
}

TEST_F(SearchExtrasTest, ACmaesSearchExtendedIsTheLargerCountFromTheStart) {
  const std::string whole = Contents(RunEmbedded(Cma(14), 2));
  EXPECT_EQ(FirstDifference(Contents(RunEmbedded(Cma(14), 1)), whole), "");
  // 8: its second generation cut after two members; extended, it goes on as the whole one.
  const std::string db = RunEmbedded(Cma(8), 1);
  const auto extended =
      test::RunMcsweep({"extend", "1", "--count", "14", "--db", db, "--threads", "2"});
  ASSERT_EQ(extended.exit_code, 0) << extended.err;
  EXPECT_EQ(FirstDifference(SettledContents(db, whole), whole), "");
}

TEST_F(SearchExtrasTest, ACmaesSearchThroughACoordinatorKilledMidWayIsTheSame) {
  const std::string whole = Contents(RunEmbedded(Cma(12, 3000), 2));
  const std::string db = (dir_.path() / "cma.db").string();
  // Killed once the second generation's first member has episodes: five are still to run.
  KillTheCoordinatorMidWay(Cma(12, 3000), db, [](ResultsReader& store) {
    auto jobs = store.Results(1);
    return jobs.ok() && jobs->size() > 6 && (*jobs)[6].episodes > 0;
  });
  EXPECT_EQ(FirstDifference(SettledContents(db, whole), whole), "");
}

}  // namespace
}  // namespace mcsweep
