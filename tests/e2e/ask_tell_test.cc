// Ask and tell through a real coordinator: a loop of the test's own asks for the jobs of a
// program's TPE search, runs the program itself and tells its episodes; the database is the one
// a worker running that program stores, and the same after the coordinator is killed between an
// ask and its tell. A tell that does not hold its job's ticket, attempt or claims is refused and
// stores nothing; no worker takes an asked job; one never told is queued again at its timeout.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "tests/e2e/db_contents.h"
#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::Contents;
using test::FirstDifference;
using test::SettledContents;

const std::string kProgram =
    std::string(MCSWEEP_SOURCE_DIR) + "/deploy/examples/shell/noisy_quadratic.sh";

// A TPE search of the shell example's x: 6 configurations x 2 seeds in batches of 2.
std::string Search(int timeout = 30) {
  return fmt::format(R"(name: asked
algorithm: program
program: quadratic
episodes: 20
seeds: [1, 2]
timeout: {}
method: tpe
count: 6
seed: 3
parameters:
  x: {{uniform: [0, 5]}}
tpe: {{batch: 2, startup: 2}}
)",
                     timeout);
}

class AskTellTest : public test::E2eTest {
 protected:
  // `mcsweep ask 1` into `job`; its exit code (1: nothing to ask for; `ended` set when that is
  // because the sweep has ended).
  int AskInto(const std::string& job, bool* ended = nullptr) {
    const auto r = test::RunMcsweep({"ask", "1", "--coordinator", endpoint_});
    std::ofstream(job) << r.out;
    if (ended != nullptr) *ended = r.err.find("has ended") != std::string::npos;
    return r.exit_code;
  }
  // The program run on the job line in `job`, its episodes into `episodes`.
  void RunProgram(const std::string& job, const std::string& episodes) {
    ASSERT_EQ(std::system(("sh " + kProgram + " < " + job + " > " + episodes).c_str()), 0);
  }
  test::CommandResult Tell(const std::string& job, const std::string& episodes) {
    return test::RunMcsweep({"tell", job, "--episodes", episodes, "--coordinator", endpoint_});
  }
  // Asks, runs and tells until ask has nothing (at most `rounds` times); `between`, if given,
  // runs after each ask. Returns the tells refused.
  int Loop(int rounds, const std::function<void()>& between = nullptr) {
    int refused = 0;
    const std::string job = (dir_.path() / "job.json").string();
    const std::string episodes = (dir_.path() / "episodes.jsonl").string();
    for (int i = 0; i < rounds; ++i) {
      bool ended = false;
      const int asked = AskInto(job, &ended);
      if (asked == 1) {  // nothing queued now: a batch still to come, or the end
        if (ended) break;
        std::this_thread::sleep_for(100ms);
        continue;
      }
      EXPECT_EQ(asked, 0);
      if (between) between();
      RunProgram(job, episodes);
      const auto told = Tell(job, episodes);
      if (told.exit_code != 0) ++refused;
    }
    return refused;
  }
  // What a worker running the program stores of the same file.
  std::string ByAWorker() {
    const std::string db = (dir_.path() / "worker.db").string();
    const std::string file = test::WriteFile(dir_, "worker.yaml", Search());
    const auto run = test::RunMcsweep(
        {"run", file, "--db", db, "--threads", "2", "--program", "quadratic=sh " + kProgram});
    EXPECT_EQ(run.exit_code, 0) << run.err;
    return Contents(db);
  }

  std::string db_;
};

TEST_F(AskTellTest, AnAskersLoopStoresWhatAWorkerRunningTheProgramStores) {
  db_ = (dir_.path() / "asked.db").string();
  auto coordinator = StartCoordinator(db_, {"--heartbeat-ms", "200", "--liveness", "3"});
  const std::string file = test::WriteFile(dir_, "asked.yaml", Search());
  ASSERT_EQ(test::RunMcsweep({"submit", file, "--coordinator", endpoint_}).exit_code, 0);
  EXPECT_EQ(Loop(100), 0);
  ASSERT_TRUE(WaitUntilFinished(db_, 1, 10s)) << coordinator->err();
  const std::string worker_contents = ByAWorker();
  EXPECT_EQ(FirstDifference(SettledContents(db_, worker_contents), worker_contents), "");
  // The end of the loop: nothing to ask for, exit 1, saying why.
  const auto after = test::RunMcsweep({"ask", "1", "--coordinator", endpoint_});
  EXPECT_EQ(after.exit_code, 1);
  EXPECT_NE(after.err.find("sweep 1 has ended (done)"), std::string::npos) << after.err;
}

TEST_F(AskTellTest, AWrongTicketAFalseClaimOrAnotherSweepIsRefusedAndNothingIsStored) {
  db_ = (dir_.path() / "refused.db").string();
  auto coordinator = StartCoordinator(db_, {"--heartbeat-ms", "200", "--liveness", "3"});
  ASSERT_EQ(test::RunMcsweep(
                {"submit", test::WriteFile(dir_, "a.yaml", Search()), "--coordinator", endpoint_})
                .exit_code,
            0);
  const std::string job = (dir_.path() / "job.json").string();
  const std::string episodes = (dir_.path() / "episodes.jsonl").string();
  ASSERT_EQ(AskInto(job), 0);
  RunProgram(job, episodes);
  const auto stored = [&] {
    auto store = ResultsReader::Open(db_);
    return (*(*store)->Counts(1))[0].episodes_stored;
  };
  // Another ticket.
  std::string line;
  std::getline(std::ifstream(job), line);
  std::string forged = line;
  const size_t at = forged.find("\"ticket\":\"") + 10;
  forged[at] = forged[at] == '0' ? '1' : '0';
  const std::string forged_file = test::WriteFile(dir_, "forged.json", forged + "\n");
  auto r = Tell(forged_file, episodes);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is not asked for with that ticket"), std::string::npos) << r.err;
  // An episode past the job's, steps out of range, a checkpoint line, no episode.
  for (const auto& [text, why] : std::vector<std::pair<std::string, std::string>>{
           {R"({"episode": 20, "reward": -1, "steps": 1})", "episode 20"},
           {R"({"episode": 0, "reward": -1, "steps": -4})", "steps"},
           {R"({"checkpoint": "x", "episode": 0})", "a checkpoint line; tell takes episodes"},
           {"", "no episode"}}) {
    r = Tell(job, test::WriteFile(dir_, "bad.jsonl", text + "\n"));
    EXPECT_EQ(r.exit_code, 2) << text;
    EXPECT_NE(r.err.find(why), std::string::npos) << r.err;
  }
  EXPECT_EQ(stored(), 0);
  // A line that is not ask's.
  r = Tell(test::WriteFile(dir_, "notjob.json", "{\"job_id\": 1}\n"), episodes);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("expected the line ask printed"), std::string::npos) << r.err;
  // The real one is taken, once.
  r = Tell(job, episodes);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("job 1: 20 episodes stored; done"), std::string::npos) << r.out;
  EXPECT_EQ(stored(), 20);
  r = Tell(job, episodes);
  EXPECT_EQ(r.exit_code, 2);  // done: its ticket is spent
  // A sweep of a built-in trainer runs on workers.
  ASSERT_EQ(test::RunMcsweep({"submit", test::WriteFile(dir_, "g.yaml", test::kSmallGrid),
                              "--coordinator", endpoint_})
                .exit_code,
            0);
  r = test::RunMcsweep({"ask", "2", "--coordinator", endpoint_});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("ask and tell take the jobs of a program's sweep"), std::string::npos)
      << r.err;
}

TEST_F(AskTellTest, NoWorkerTakesAnAskedJobAndOneNeverToldIsQueuedAgainAtItsTimeout) {
  db_ = (dir_.path() / "shared.db").string();
  auto coordinator = StartCoordinator(db_, {"--heartbeat-ms", "200", "--liveness", "3"});
  ASSERT_EQ(test::RunMcsweep(
                {"submit", test::WriteFile(dir_, "s.yaml", Search(2)), "--coordinator", endpoint_})
                .exit_code,
            0);
  const std::string job = (dir_.path() / "job.json").string();
  ASSERT_EQ(AskInto(job), 0);  // job 1, attempt 1
  // A worker with the program takes the rest of the batch, never the asked job.
  auto worker =
      StartWorker("w1", {"--heartbeat-ms", "200", "--program", "quadratic=sh " + kProgram});
  const auto job_row = [&](int64_t id) {
    auto store = ResultsReader::Open(db_);
    for (const JobResult& j : *(*store)->Results(1)) {
      if (j.job_id == id) return j;
    }
    return JobResult{};
  };
  for (const auto deadline = std::chrono::steady_clock::now() + 30s;
       job_row(2).status != JobStatus::kDone && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(job_row(2).status, JobStatus::kDone);
  EXPECT_EQ(job_row(1).episodes, 0);
  // Told nothing for its 2 s timeout, it is queued again; a worker then runs it (attempt 2).
  for (const auto deadline = std::chrono::steady_clock::now() + 30s;
       job_row(1).status != JobStatus::kDone && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(job_row(1).status, JobStatus::kDone);
  EXPECT_EQ(job_row(1).attempts, 2);
  EXPECT_EQ(job_row(1).worker, "w1");
  // The old ticket is spent.
  const std::string episodes = (dir_.path() / "e.jsonl").string();
  RunProgram(job, episodes);
  EXPECT_EQ(Tell(job, episodes).exit_code, 2);
}

TEST_F(AskTellTest, ACoordinatorKilledBetweenAnAskAndItsTellGivesTheSameDatabase) {
  db_ = (dir_.path() / "killed.db").string();
  const std::vector<std::string> fast = {"--heartbeat-ms", "200", "--liveness", "3"};
  auto coordinator = StartCoordinator(db_, fast);
  const std::string endpoint = endpoint_;
  ASSERT_EQ(test::RunMcsweep(
                {"submit", test::WriteFile(dir_, "k.yaml", Search()), "--coordinator", endpoint_})
                .exit_code,
            0);
  int asks = 0;
  std::unique_ptr<test::Process> restarted;
  const int refused = Loop(200, [&] {
    if (++asks != 4) return;
    // Between the fourth ask and its tell: killed, and restarted on the same database.
    coordinator->Signal(SIGKILL);
    ASSERT_EQ(coordinator->Wait(5s), -1);
    restarted = StartCoordinator(db_, fast, endpoint);
  });
  EXPECT_EQ(refused, 1);  // that tell: its ticket died with the coordinator; asked again
  ASSERT_TRUE(WaitUntilFinished(db_, 1, 10s));
  const std::string worker_contents = ByAWorker();
  EXPECT_EQ(FirstDifference(SettledContents(db_, worker_contents), worker_contents), "");
}

}  // namespace
}  // namespace mcsweep
