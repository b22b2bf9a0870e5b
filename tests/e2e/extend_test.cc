// `mcsweep extend`: a search given more configurations stores exactly what a sweep of the
// larger count from the start stores, in this process on 1 or 2 threads and through a real
// coordinator with a worker, and the same after a coordinator killed mid-way; what cannot be
// extended exactly is refused, saying why, with nothing stored.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <string>

#include "tests/e2e/db_contents.h"
#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using test::Contents;
using test::FirstDifference;
using test::SettledContents;

// A TPE search with successive halving, `count` configurations in batches of 2, of `episodes`
// each (its first rung at a third).
std::string Tpe(int count, int episodes = 300) {
  return fmt::format(R"(name: extended
algorithm: qlearning
episodes: {}
seeds: [1, 2]
method: tpe
count: {}  # configurations
seed: 5
parameters:
  alpha: {{log_uniform: [0.01, 0.5]}}
  gamma: {{uniform: [0.95, 1.0]}}
tpe: {{batch: 2, startup: 2}}
scheduler: {{type: successive_halving, min_episodes: {}}}
)",
                     episodes, count, episodes / 3);
}

// A random search without a scheduler.
std::string Random(int count, const std::string& extra = "") {
  return fmt::format(R"(name: random
algorithm: qlearning
episodes: 200
seeds: [1, 2]
method: random
count: {}
seed: 9
parameters:
  alpha: {{uniform: [0.05, 0.9]}}
  bins: {{choice: [10, 20]}}
{})",
                     count, extra);
}

class ExtendTest : public test::E2eTest {
 protected:
  // `spec(from)` run to its end in this process, then extended to `to` on `threads` threads.
  std::string RunThenExtend(const std::string& spec, int to, int threads) {
    const std::string db = RunEmbedded(spec, 1);
    const auto extended = test::RunMcsweep({"extend", "1", "--count", std::to_string(to), "--db",
                                            db, "--threads", std::to_string(threads)});
    EXPECT_EQ(extended.exit_code, 0) << extended.err;
    EXPECT_NE(extended.err.find("added"), std::string::npos) << extended.err;
    return db;
  }
};

TEST_F(ExtendTest, AnExtendedSearchIsTheDatabaseOfTheLargerCountFromTheStart) {
  const std::string whole = Contents(RunEmbedded(Tpe(8), 2));
  EXPECT_NE(whole.find("count: 8  # configurations"), std::string::npos);  // its file, as given
  EXPECT_EQ(FirstDifference(Contents(RunThenExtend(Tpe(4), 8, 1)), whole), "");
  EXPECT_EQ(FirstDifference(Contents(RunThenExtend(Tpe(4), 8, 2)), whole), "");
  // A random search's new configurations are the ones it would have drawn next.
  EXPECT_EQ(FirstDifference(Contents(RunThenExtend(Random(3), 6, 2)),
                            Contents(RunEmbedded(Random(6), 1))),
            "");
}

TEST_F(ExtendTest, ThroughACoordinatorKilledMidWayTheDatabaseIsTheSame) {
  using namespace std::chrono_literals;
  // Jobs long enough to be killed among.
  const std::string whole = Contents(RunEmbedded(Tpe(8, 3000), 1));
  const std::string db = (dir_.path() / "coordinated.db").string();
  const std::vector<std::string> fast = {"--heartbeat-ms", "200", "--liveness", "3"};
  auto coordinator = StartCoordinator(db, fast);
  const std::string endpoint = endpoint_;
  auto worker = StartWorker("w1", {"--heartbeat-ms", "200"});
  const std::string file = test::WriteFile(dir_, "four.yaml", Tpe(4, 3000));
  ASSERT_EQ(test::RunMcsweep({"submit", file, "--coordinator", endpoint}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 120s)) << coordinator->err();
  const auto extended =
      test::RunMcsweep({"extend", "1", "--count", "8", "--coordinator", endpoint});
  ASSERT_EQ(extended.exit_code, 0) << extended.err;
  EXPECT_NE(extended.err.find("4 configurations added"), std::string::npos) << extended.err;
  // Killed once its next batch has episodes, restarted on the same database and endpoint.
  bool reached = false;
  for (const auto deadline = std::chrono::steady_clock::now() + 60s;
       !reached && std::chrono::steady_clock::now() < deadline; std::this_thread::sleep_for(5ms)) {
    auto store = ResultsReader::Open(db);
    auto jobs = store.ok() ? (*store)->Results(1) : StatusOr<std::vector<JobResult>>(Status::Ok());
    reached = jobs.ok() && jobs->size() > 8 && jobs->back().episodes > 0;
  }
  ASSERT_TRUE(reached) << coordinator->err();
  coordinator->Signal(SIGKILL);
  ASSERT_EQ(coordinator->Wait(5s), -1);
  {
    auto store = ResultsReader::Open(db);
    const SweepCounts c = (*(*store)->Counts(1))[0];
    ASSERT_GT(c.queued + c.running + c.paused + c.to_propose, 0) << "it ended before the kill";
  }
  auto restarted = StartCoordinator(db, fast, endpoint);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 120s)) << restarted->err();
  EXPECT_EQ(FirstDifference(SettledContents(db, whole), whole), "");
}

TEST_F(ExtendTest, WhatCannotBeExtendedExactlyIsRefusedAndNothingIsStored) {
  const auto refuse = [&](const std::string& spec, int to, const std::string& why) {
    const std::string db = RunEmbedded(spec, 1);
    const std::string before = Contents(db);
    const auto r = test::RunMcsweep({"extend", "1", "--count", std::to_string(to), "--db", db});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(why), std::string::npos) << r.err;
    EXPECT_EQ(FirstDifference(Contents(db), before), "");
  };
  refuse("name: g\nalgorithm: qlearning\nepisodes: 20\nparameters:\n  alpha: [0.1, 0.2]\n", 4,
         "a grid's configurations are its lists' combinations");
  refuse(Random(3, "scheduler: {type: successive_halving, min_episodes: 50}\n"), 6,
         "its scheduler ranks every configuration at each rung");
  refuse(Tpe(3), 8, "its last batch was cut short at 1 of 2 configurations");
  refuse(R"(name: cut
algorithm: qlearning
episodes: 30
method: tpe
count: 3
parameters:
  alpha: {uniform: [0.05, 0.9]}
tpe: {batch: 2}
)",
         6, "would learn from its results");
  refuse(Tpe(4), 2, "count 2: expected at least its 4 configurations");
  const auto none =
      test::RunMcsweep({"extend", "7", "--count", "9", "--db", RunEmbedded(Random(2), 1)});
  EXPECT_EQ(none.exit_code, 2) << none.err;
  EXPECT_NE(none.err.find("no sweep 7"), std::string::npos) << none.err;
  // A database that is not there is not made.
  const std::string missing = (dir_.path() / "missing.db").string();
  const auto nofile = test::RunMcsweep({"extend", "1", "--count", "9", "--db", missing});
  EXPECT_EQ(nofile.exit_code, 2) << nofile.err;
  EXPECT_NE(nofile.err.find("no such database file"), std::string::npos) << nofile.err;
  EXPECT_FALSE(std::filesystem::exists(missing));
}

}  // namespace
}  // namespace mcsweep
