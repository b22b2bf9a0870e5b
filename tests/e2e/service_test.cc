// End-to-end tests of the sweep service with real processes: a coordinator and worker processes
// on loopback (tcp://127.0.0.1 with a port the coordinator picks), the real client commands, and
// the embedded `mcsweep run`. Every wait is bounded.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "client/episode_csv.h"
#include "common/text.h"
#include "coordinator/store.h"
#include "tests/testutil.h"
#include "worker/trainer.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using testing::Process;
using testing::RunMcsweep;
using testing::TempDir;

constexpr const char* kSmallGrid = R"(name: e2e-grid
algorithm: qlearning
episodes: 150
seeds: [1, 2]
parameters:
  alpha: [0.25, 0.5, 1.0]
  gamma: 0.9
)";

std::string WriteFile(const TempDir& dir, const std::string& name, const std::string& text) {
  const std::string path = (dir.path() / name).string();
  std::ofstream(path) << text;
  return path;
}

// The stored episodes of `job` as `mcsweep train` CSV rows, without the wall-time column.
std::string StoredCsv(Store& store, int64_t job) {
  std::string out;
  const std::vector<EpisodeRow> rows = *store.Episodes(job);
  for (const EpisodeRow& r : rows) {
    EpisodeResult e;
    e.episode = r.episode;
    e.total_reward = r.total_reward;
    e.steps = r.steps;
    e.reached_goal = r.reached_goal;
    e.epsilon = r.epsilon;
    e.eval_reward = r.eval_reward;
    out += EpisodeCsvRow(e);
  }
  return out;
}

// `mcsweep train` CSV without its header and with the seconds column emptied to 0 as above.
std::string TrainCsv(const std::string& csv) {
  std::string out;
  const auto lines = testing::Lines(csv);
  for (size_t i = 1; i < lines.size(); ++i) {
    auto f = Split(lines[i], ',');
    f[5] = "0";
    for (size_t k = 0; k < f.size(); ++k) out += (k ? "," : "") + f[k];
    out += "\n";
  }
  return out;
}

// Every stored job equals `mcsweep train` with its parameters and seed, bit for bit.
void ExpectJobsEqualTrain(const std::string& db, int64_t sweep, size_t expected_jobs,
                          int64_t episodes) {
  auto store = Store::Open(db, /*read_only=*/true);
  ASSERT_TRUE(store.ok()) << store.status().message();
  auto results = (*store)->Results(sweep);
  ASSERT_TRUE(results.ok());
  ASSERT_EQ(results->size(), expected_jobs);
  const TrainerInfo* info = *FindTrainer("qlearning");
  for (const JobResult& job : *results) {
    EXPECT_EQ(job.status, "done") << job.job_id;
    EXPECT_EQ(job.episodes, episodes) << job.job_id;
    const std::vector<EpisodeRow> rows = *(*store)->Episodes(job.job_id);
    ASSERT_EQ(static_cast<int64_t>(rows.size()), episodes);
    for (int64_t i = 0; i < episodes; ++i) ASSERT_EQ(rows[i].episode, i);  // each exactly once

    auto params = ParamSetFromJson("qlearning", info->params, job.params_json);
    ASSERT_TRUE(params.ok());
    std::vector<std::string> args = {"train", "--algo", "qlearning", "--quiet", "--seed",
                                     std::to_string(job.seed)};
    for (const auto& [k, v] : params->values()) {
      args.push_back("--set");
      args.push_back(k + "=" + FormatParamValue(v));
    }
    const auto train = RunMcsweep(args);
    ASSERT_EQ(train.exit_code, 0) << train.err;
    EXPECT_EQ(StoredCsv(**store, job.job_id), TrainCsv(train.out)) << "job " << job.job_id;
  }
}

class ServiceTest : public ::testing::Test {
 protected:
  std::unique_ptr<Process> StartCoordinator(const std::string& db) {
    auto p = std::make_unique<Process>(
        MCSWEEP_BINARY, std::vector<std::string>{"coordinator", "--db", db, "--bind", "tcp://127.0.0.1:*"},
        dir_.path() / "coord.out", dir_.path() / "coord.err");
    endpoint_ = p->WaitForLine("listening on ", 10s);
    return p;
  }
  std::unique_ptr<Process> StartWorker(const std::string& name) {
    return std::make_unique<Process>(
        MCSWEEP_BINARY,
        std::vector<std::string>{"worker", "--connect", endpoint_, "--threads", "1", "--name",
                                 name},
        dir_.path() / (name + ".out"), dir_.path() / (name + ".err"));
  }
  // Polls `mcsweep status` from the database until the sweep has nothing queued or running.
  bool WaitUntilFinished(const std::string& db, int64_t sweep, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto store = Store::Open(db, true);
      if (store.ok()) {
        auto counts = (*store)->Counts(sweep);
        if (counts.ok() && (*counts)[0].queued == 0 && (*counts)[0].running == 0) return true;
      }
      std::this_thread::sleep_for(100ms);
    }
    return false;
  }

  TempDir dir_;
  std::string endpoint_;
};

TEST_F(ServiceTest, CoordinatorAndTwoWorkerProcessesRunAGridExactlyOnceEqualToTrain) {
  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db);
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  EXPECT_EQ(endpoint_.rfind("tcp://127.0.0.1:", 0), 0u);
  auto w1 = StartWorker("w1");
  auto w2 = StartWorker("w2");

  const std::string spec = WriteFile(dir_, "grid.yaml", kSmallGrid);
  const auto submit = RunMcsweep({"submit", spec, "--coordinator", endpoint_});
  ASSERT_EQ(submit.exit_code, 0) << submit.err;
  EXPECT_EQ(submit.out, "1\n");
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s)) << coordinator->err();

  const auto status = RunMcsweep({"status", "1", "--coordinator", endpoint_});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("900/900"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("workers: 2"), std::string::npos) << status.out;

  const auto results = RunMcsweep({"results", "1", "--coordinator", endpoint_, "--format", "csv"});
  ASSERT_EQ(results.exit_code, 0) << results.err;
  EXPECT_EQ(testing::Lines(results.out).size(), 7u);

  // Both workers did some of the work.
  auto store = Store::Open(db, true);
  std::set<std::string> workers;
  const std::vector<JobResult> jobs = *(*store)->Results(1);
  for (const JobResult& j : jobs) workers.insert(j.worker);
  EXPECT_EQ(workers, (std::set<std::string>{"w1", "w2"}));

  // The same file again is the same sweep, unless asked for a new one.
  const auto again = RunMcsweep({"submit", spec, "--coordinator", endpoint_});
  EXPECT_EQ(again.out, "1\n");
  EXPECT_NE(again.err.find("already submitted"), std::string::npos);

  ExpectJobsEqualTrain(db, 1, 6, 150);

  w1->Signal(SIGTERM);
  w2->Signal(SIGTERM);
  coordinator->Signal(SIGTERM);
  EXPECT_EQ(w1->Wait(10s), 0);
  EXPECT_EQ(w2->Wait(10s), 0);
  EXPECT_EQ(coordinator->Wait(10s), 0);
}

TEST_F(ServiceTest, BadSweepIsRefusedWithExitTwoAndNothingStored) {
  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db);
  ASSERT_FALSE(endpoint_.empty());
  const std::string spec = WriteFile(dir_, "bad.yaml",
                                     "name: bad\nalgorithm: qlearning\nparameters:\n"
                                     "  alpha: [0.5, 2.0]\n");
  const auto r = RunMcsweep({"submit", spec, "--coordinator", endpoint_});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.yaml:4: parameters.alpha: expected a real number in (0, 1], got 2"),
            std::string::npos)
      << r.err;
  const auto status = RunMcsweep({"status", "--db", db});
  EXPECT_EQ(status.exit_code, 0);
  EXPECT_EQ(testing::Lines(status.out).size(), 1u) << status.out;  // the header only
}

TEST_F(ServiceTest, CancelStopsQueuedAndRunningJobs) {
  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db);
  ASSERT_FALSE(endpoint_.empty());
  auto worker = StartWorker("w");
  // Long jobs: a greedy policy with alpha 1 never reaches the goal, 25,000 steps an episode.
  const std::string spec = WriteFile(dir_, "long.yaml",
                                     "name: long\nalgorithm: qlearning\nepisodes: 100000\n"
                                     "repeats: 4\nparameters:\n  alpha: 1.0\n");
  const auto submit = RunMcsweep({"submit", spec, "--coordinator", endpoint_});
  ASSERT_EQ(submit.exit_code, 0) << submit.err;
  // Wait until the first job is running.
  for (int i = 0; i < 100; ++i) {
    auto store = Store::Open(db, true);
    if (store.ok() && (*(*store)->Counts(1))[0].running == 1) break;
    std::this_thread::sleep_for(50ms);
  }
  const auto cancel = RunMcsweep({"cancel", "1", "--coordinator", endpoint_});
  ASSERT_EQ(cancel.exit_code, 0) << cancel.err;
  EXPECT_NE(cancel.out.find("3 queued jobs cancelled, 1 running jobs told to stop"),
            std::string::npos)
      << cancel.out;
  ASSERT_TRUE(WaitUntilFinished(db, 1, 20s));
  auto store = Store::Open(db, true);
  EXPECT_EQ((*(*store)->Counts(1))[0].cancelled, 4);
}

TEST(ClientTest, DeadCoordinatorIsReportedWithinTheTimeout) {
  TempDir dir;
  const std::string spec = WriteFile(dir, "grid.yaml", kSmallGrid);
  const auto start = std::chrono::steady_clock::now();
  // Port 9 (discard) on loopback: nothing of ours listens there.
  const auto r = RunMcsweep(
      {"submit", spec, "--coordinator", "tcp://127.0.0.1:9", "--timeout-ms", "500"});
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("did not answer within 0.5 s"), std::string::npos) << r.err;
  EXPECT_LT(secs, 5.0);
  const auto s = RunMcsweep({"status", "--coordinator", "tcp://127.0.0.1:9", "--timeout-ms", "300"});
  EXPECT_EQ(s.exit_code, 1);
}

TEST(EmbeddedRunTest, RunsTheSweepAndResumesInsteadOfRepeating) {
  TempDir dir;
  const std::string spec = WriteFile(dir, "grid.yaml", kSmallGrid);
  const std::string db = (dir.path() / "run.db").string();
  const auto r = RunMcsweep({"run", spec, "--db", db, "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("final_ma100"), std::string::npos) << r.out;  // the summary table
  EXPECT_NE(r.err.find("6 jobs done, 0 failed, 900 episodes stored"), std::string::npos) << r.err;
  ExpectJobsEqualTrain(db, 1, 6, 150);

  const auto watch = RunMcsweep({"watch", "1", "--db", db});
  EXPECT_EQ(watch.exit_code, 0) << watch.err;
  EXPECT_NE(watch.out.find("6/6 jobs done, 0 running, 0 failed, 900/900 episodes"),
            std::string::npos)
      << watch.out;
  const auto json = RunMcsweep({"results", "1", "--db", db, "--format", "json"});
  EXPECT_EQ(json.exit_code, 0);
  EXPECT_EQ(json.out.front(), '[');
  const auto unknown = RunMcsweep({"results", "7", "--db", db});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("no sweep 7"), std::string::npos) << unknown.err;
  const auto both = RunMcsweep({"status", "--db", db, "--coordinator", "tcp://127.0.0.1:9"});
  EXPECT_EQ(both.exit_code, 2);

  const auto again = RunMcsweep({"run", spec, "--db", db});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("(resuming)"), std::string::npos) << again.err;
  auto store = Store::Open(db, true);
  EXPECT_EQ((*store)->Counts(0)->size(), 1u);
  const auto fresh = RunMcsweep({"run", spec, "--db", db, "--new"});
  ASSERT_EQ(fresh.exit_code, 0) << fresh.err;
  EXPECT_EQ((*store)->Counts(0)->size(), 2u);
}

TEST(EmbeddedRunTest, InvalidSpecExitsTwoAndCreatesNoDatabase) {
  TempDir dir;
  const std::string spec = WriteFile(dir, "bad.yaml", "name: x\nalgorithm: qlearning\nbogus: 1\n");
  const std::string db = (dir.path() / "never.db").string();
  const auto r = RunMcsweep({"run", spec, "--db", db});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.yaml:3: bogus: unknown key"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(db));
  const auto missing = RunMcsweep({"run", (dir.path() / "nope.yaml").string(), "--db", db});
  EXPECT_EQ(missing.exit_code, 2);
}

}  // namespace
}  // namespace mcsweep
