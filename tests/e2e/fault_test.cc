// Faults with real processes and real signals: a worker killed with SIGKILL mid-job, a worker
// frozen with SIGSTOP past its liveness and woken after its job was given away, a coordinator
// killed with SIGKILL mid-sweep and restarted on the same database, a second process holding
// the database's write lock while a worker is lost. (The state machine's own cases, one by one,
// are the fast tests of tests/coordinator/job_lifecycle_test.cc.) In every case the database
// must end with every job done, each episode exactly once, equal to a clean run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include "common/transport.h"
#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::ExpectJobsEqualTrain;
using test::WriteFile;

// alpha 1 never reaches the goal, so every episode runs the full 25,000 steps (about 1 ms):
// jobs long enough to be interrupted, short enough for a test.
constexpr const char* kLongJobs = R"(name: faults
algorithm: qlearning
episodes: 1200
repeats: 4
parameters:
  alpha: 1.0
)";

const std::vector<std::string> kFastHeartbeats = {"--heartbeat-ms", "200", "--liveness", "3"};
const std::vector<std::string> kWorkerHeartbeats = {"--heartbeat-ms", "200"};

class FaultTest : public test::E2eTest {
 protected:
  // A coordinator with fast heartbeats, `workers` workers (w1, w2, ...) and the long jobs
  // submitted; the processes land in coordinator_ and workers_.
  void StartLongSweep(int workers) {
    db_ = (dir_.path() / "r.db").string();
    coordinator_ = StartCoordinator(db_, kFastHeartbeats);
    ASSERT_FALSE(endpoint_.empty()) << coordinator_->err();
    for (int i = 1; i <= workers; ++i) {
      workers_.push_back(StartWorker("w" + std::to_string(i), kWorkerHeartbeats));
    }
    const std::string spec = WriteFile(dir_, "s.yaml", kLongJobs);
    ASSERT_EQ(test::RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  }

  std::string db_;
  std::unique_ptr<test::Process> coordinator_;
  std::vector<std::unique_ptr<test::Process>> workers_;
};

// The running job of worker `name` once it has at least `episodes` stored, or 0 on timeout.
int64_t RunningJobOf(const std::string& db, const std::string& name, int64_t episodes,
                     std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto store = ResultsReader::Open(db);
    if (store.ok()) {
      auto results = (*store)->Results(1);
      if (results.ok()) {
        for (const JobResult& j : *results) {
          if (j.status == JobStatus::kRunning && j.worker == name && j.episodes >= episodes) return j.job_id;
        }
      }
    }
    std::this_thread::sleep_for(20ms);
  }
  return 0;
}

JobResult Job(const std::string& db, int64_t id) {
  auto store = ResultsReader::Open(db);
  for (const JobResult& j : *(*store)->Results(1)) {
    if (j.job_id == id) return j;
  }
  return {};
}

TEST_F(FaultTest, KilledWorkersJobsRunAgainElsewhereAndNothingIsLostOrDoubled) {
  ASSERT_NO_FATAL_FAILURE(StartLongSweep(2));
  const std::string& db = db_;
  auto& coordinator = coordinator_;
  auto& w1 = workers_[0];

  const int64_t victim = RunningJobOf(db, "w1", 100, 30s);
  ASSERT_NE(victim, 0) << coordinator->err();
  w1->Signal(SIGKILL);
  ASSERT_EQ(w1->Wait(5s), -1);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 90s)) << coordinator->err();

  const JobResult j = Job(db, victim);
  EXPECT_EQ(j.attempts, 2);
  EXPECT_EQ(j.worker, "w2");
  EXPECT_NE(coordinator->err().find("worker w1 missed 3 heartbeats"), std::string::npos);
  ExpectJobsEqualTrain(db, 1, 4, 1200);
}

TEST_F(FaultTest, FrozenWorkersLateResultsAreDropped) {
  ASSERT_NO_FATAL_FAILURE(StartLongSweep(2));
  const std::string& db = db_;
  auto& coordinator = coordinator_;
  auto& w1 = workers_[0];

  const int64_t victim = RunningJobOf(db, "w1", 100, 30s);
  ASSERT_NE(victim, 0);
  w1->Signal(SIGSTOP);
  // Past its liveness (3 x 200 ms) the job is given to w2; then w1 wakes with a stale attempt.
  for (int i = 0; i < 100 && Job(db, victim).attempts < 2; ++i) std::this_thread::sleep_for(50ms);
  ASSERT_EQ(Job(db, victim).attempts, 2);
  w1->Signal(SIGCONT);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 90s)) << coordinator->err();

  const auto status = test::RunMcsweep({"status", "1", "--coordinator", endpoint_});
  ASSERT_EQ(status.exit_code, 0);
  EXPECT_EQ(status.out.find(" 0 messages dropped"), std::string::npos) << status.out;
  ExpectJobsEqualTrain(db, 1, 4, 1200);
}

TEST_F(FaultTest, KilledCoordinatorRestartsOnTheSameDatabaseAndTheSweepCompletes) {
  ASSERT_NO_FATAL_FAILURE(StartLongSweep(2));
  const std::string& db = db_;
  auto& coordinator = coordinator_;
  const std::string endpoint = endpoint_;
  ASSERT_NE(RunningJobOf(db, "w1", 100, 30s), 0);

  coordinator->Signal(SIGKILL);
  ASSERT_EQ(coordinator->Wait(5s), -1);
  int64_t stored_before = 0;
  {
    auto store = ResultsReader::Open(db);
    stored_before = (*(*store)->Counts(1))[0].episodes_stored;
  }
  EXPECT_GT(stored_before, 0);
  // Same database, same endpoint; the workers find it again by themselves.
  auto restarted = StartCoordinator(db, kFastHeartbeats, endpoint);
  ASSERT_EQ(endpoint_, endpoint) << restarted->err();
  ASSERT_TRUE(WaitUntilFinished(db, 1, 90s)) << restarted->err();
  EXPECT_NE(restarted->err().find("recovered"), std::string::npos) << restarted->err();
  // The jobs running at the crash were taken back by their workers, not run again.
  EXPECT_NE(restarted->err().find("taken back by worker w1"), std::string::npos) << restarted->err();
  {
    auto store = ResultsReader::Open(db);
    const std::vector<JobResult> jobs = *(*store)->Results(1);
    for (const JobResult& j : jobs) EXPECT_EQ(j.attempts, 1) << j.job_id << ": " << j.error;
  }
  ExpectJobsEqualTrain(db, 1, 4, 1200);
}

// Another process holds the database's write lock mid-sweep. While it does, the coordinator
// acknowledges no batch it could not commit (the worker keeps and resends them) and its slow
// rounds mark no live worker dead. Then the worker is killed: its job cannot be queued again in
// the store, so the change waits (status shows it) and nothing starts. Once the lock is gone the
// job is queued, runs on another worker, and the sweep completes exactly.
TEST_F(FaultTest, LockedDatabaseDelaysButLosesNothingEvenAWorkerLostMeanwhile) {
  db_ = (dir_.path() / "r.db").string();
  // Heartbeats of 1 s: a round that waits for the lock (under 1 s) is not taken for a stall.
  coordinator_ = StartCoordinator(db_, {"--heartbeat-ms", "1000", "--liveness", "3"});
  ASSERT_FALSE(endpoint_.empty()) << coordinator_->err();
  auto w1 = StartWorker("w1", {"--heartbeat-ms", "1000"});
  const std::string spec = WriteFile(dir_, "s.yaml", kLongJobs);
  ASSERT_EQ(test::RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  const int64_t victim = RunningJobOf(db_, "w1", 100, 30s);
  ASSERT_NE(victim, 0) << coordinator_->err();

  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(db_.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);
  // w1 runs on; its batches cannot be stored. Two slow rounds that failed to commit (each waits
  // for the lock) and w1 still counted: the coordinator's stall is not the worker's.
  std::string live;
  for (int i = 0; i < 300 && StatusCount(" failed commits", &live) < 2; ++i) {
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_GE(StatusCount(" failed commits", &live), 2) << live << coordinator_->err();
  EXPECT_NE(live.find("workers: 1 "), std::string::npos) << live;

  w1->Signal(SIGKILL);
  ASSERT_EQ(w1->Wait(5s), -1);
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (coordinator_->err().find("wait for the database") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_NE(coordinator_->err().find("worker w1 missed 3 heartbeats"), std::string::npos)
      << coordinator_->err();
  ASSERT_NE(coordinator_->err().find("wait for the database"), std::string::npos)
      << coordinator_->err();
  // A new worker joins while the lock is held: nothing can start, and status says what waits.
  auto w2 = StartWorker("w2", {"--heartbeat-ms", "1000"});
  const auto status = test::RunMcsweep({"status", "1", "--coordinator", endpoint_});
  EXPECT_NE(status.out.find("1 job state change waiting for the database"), std::string::npos)
      << status.out << status.err;
  EXPECT_EQ(status.out.find(" 0 failed commits"), std::string::npos) << status.out;
  sqlite3_exec(other, "COMMIT", nullptr, nullptr, nullptr);
  sqlite3_close(other);

  ASSERT_TRUE(WaitUntilFinished(db_, 1, 120s)) << coordinator_->err();
  EXPECT_NE(coordinator_->err().find("the database took the"), std::string::npos);
  const JobResult j = Job(db_, victim);
  EXPECT_EQ(j.attempts, 2);
  EXPECT_EQ(j.worker, "w2");
  ExpectJobsEqualTrain(db_, 1, 4, 1200);
}

// Jobs that cannot take their worker down. One needs more memory than the workers take (their
// --max-job-memory): it fails with the reason on one worker, the same way on the other, and is
// not tried a third time. One runs out of memory anyway (a worker under an address-space limit):
// it fails with bad_alloc. Every worker lives on and runs the next sweep.
TEST_F(FaultTest, PoisonJobsFailWithTheirReasonAndNoWorkerDies) {
  db_ = (dir_.path() / "r.db").string();
  coordinator_ = StartCoordinator(db_, kFastHeartbeats);
  ASSERT_FALSE(endpoint_.empty()) << coordinator_->err();
  std::vector<std::string> small = kWorkerHeartbeats;
  small.insert(small.end(), {"--max-job-memory", "2"});
  auto w1 = StartWorker("w1", small);
  auto w2 = StartWorker("w2", small);
  ASSERT_TRUE(WaitForWorkers(2, 10s)) << coordinator_->err();
  const std::string spec = WriteFile(dir_, "poison.yaml",
                                     "name: poison\nalgorithm: dqn\nepisodes: 2\nmax_steps: 50\n"
                                     "parameters:\n  replay_size: 1000000\n");
  ASSERT_EQ(test::RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db_, 1, 60s)) << coordinator_->err();
  auto store = ResultsReader::Open(db_);
  const std::vector<JobResult> jobs = *(*store)->Results(1);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].status, JobStatus::kFailed);
  EXPECT_EQ(jobs[0].attempts, 2);
  EXPECT_NE(jobs[0].error.find("failed the same way on w"), std::string::npos) << jobs[0].error;
  EXPECT_NE(jobs[0].error.find("a job would need about 27.1 MiB (replay_size 1000000: 1000000 "
                               "transitions); this worker's --max-job-memory is 2.0 MiB"),
            std::string::npos)
      << jobs[0].error;
  EXPECT_TRUE(w1->running());
  EXPECT_TRUE(w2->running());
  const std::string next = WriteFile(dir_, "next.yaml",
                                     "name: next\nalgorithm: dqn\nepisodes: 2\nmax_steps: 50\n"
                                     "parameters:\n  replay_size: 100\n");
  ASSERT_EQ(test::RunMcsweep({"submit", next, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db_, 2, 60s)) << coordinator_->err();
  EXPECT_EQ((*(*store)->Results(2))[0].status, JobStatus::kDone);

  // Under an address-space limit, a job that fits the estimate's check but not the memory
  // really there: std::bad_alloc fails the job, the worker lives.
  auto limited = std::make_unique<test::Process>(
      "/usr/bin/prlimit",
      std::vector<std::string>{"--as=1500000000", MCSWEEP_BINARY, "worker", "--connect",
                               endpoint_, "--threads", "1", "--name", "limited",
                               "--max-job-memory", "100000", "--heartbeat-ms", "200"},
      dir_.path() / "limited.out", dir_.path() / "limited.err");
  w1->Signal(SIGTERM);
  w2->Signal(SIGTERM);
  EXPECT_EQ(w1->Wait(10s), 0);
  EXPECT_EQ(w2->Wait(10s), 0);
  ASSERT_TRUE(WaitForWorkers(1, 20s)) << "only the limited worker left";
  const std::string big = WriteFile(dir_, "big.yaml",
                                    "name: big\nalgorithm: dqn\nepisodes: 2\nmax_steps: 50\n"
                                    "parameters:\n  replay_size: 100000000\n");
  ASSERT_EQ(test::RunMcsweep({"submit", big, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db_, 3, 60s)) << coordinator_->err() << limited->err();
  const std::vector<JobResult> oom = *(*store)->Results(3);
  ASSERT_EQ(oom.size(), 1u);
  EXPECT_EQ(oom[0].status, JobStatus::kFailed);
  EXPECT_NE(oom[0].error.find("out of memory (std::bad_alloc)"), std::string::npos)
      << oom[0].error;
  EXPECT_TRUE(limited->running()) << limited->err();
}

// The episodes of job `job`'s stored checkpoint, or 0 when it has none yet.
int64_t CheckpointEpisodes(const std::string& db, int64_t job) {
  sqlite3* h = nullptr;
  int64_t episodes = 0;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(h, "SELECT episodes FROM checkpoints WHERE job_id = ?", -1, &s,
                           nullptr) == SQLITE_OK) {
      sqlite3_bind_int64(s, 1, job);
      if (sqlite3_step(s) == SQLITE_ROW) episodes = sqlite3_column_int64(s, 0);
    }
    sqlite3_finalize(s);
  }
  sqlite3_close(h);
  return episodes;
}

// A DQN job whose worker is killed resumes on another worker from its last checkpoint, not from
// episode 0, and still equals a clean `mcsweep train` run bit for bit, each episode stored once.
// The job is long (400 episodes, seconds) beside the cadence (0.3 s) and the poll (50 ms), so
// the kill finds it running on any machine.
TEST_F(FaultTest, KilledWorkersDqnJobResumesFromItsCheckpoint) {
  db_ = (dir_.path() / "r.db").string();
  coordinator_ = StartCoordinator(db_, kFastHeartbeats);
  ASSERT_FALSE(endpoint_.empty()) << coordinator_->err();
  const std::vector<std::string> often = {"--heartbeat-ms", "200", "--checkpoint-seconds", "0.3"};
  auto w1 = StartWorker("w1", often);
  const std::string spec = WriteFile(dir_, "dqn.yaml",
                                     "name: dqn-resume\nalgorithm: dqn\nepisodes: 400\n"
                                     "max_steps: 200\n");
  ASSERT_EQ(test::RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  int64_t saved = 0;
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while ((saved = CheckpointEpisodes(db_, 1)) < 20 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_GE(saved, 20) << coordinator_->err() << w1->err();
  w1->Signal(SIGKILL);
  ASSERT_EQ(w1->Wait(5s), -1);
  auto w2 = StartWorker("w2", often);
  ASSERT_TRUE(WaitUntilFinished(db_, 1, 90s)) << coordinator_->err() << w2->err();
  const std::string said = "job 1: resumed from its checkpoint after episode ";
  const size_t at = w2->err().find(said);
  ASSERT_NE(at, std::string::npos) << w2->err();
  EXPECT_GE(std::stoll(w2->err().substr(at + said.size())), saved);
  const JobResult j = Job(db_, 1);
  EXPECT_EQ(j.attempts, 2);
  EXPECT_EQ(j.worker, "w2");
  EXPECT_EQ(CheckpointEpisodes(db_, 1), 0) << "a finished job's checkpoint is dropped";
  ExpectJobsEqualTrain(db_, 1, 1, 400, "dqn");
}

}  // namespace
}  // namespace mcsweep
