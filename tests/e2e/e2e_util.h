// Helpers for the end-to-end tests: sweep files, a fixture that starts coordinator and worker
// processes on loopback, and the check that every stored job equals `mcsweep train` with the same
// parameters and seed, bit for bit, each episode exactly once.
#ifndef MCSWEEP_TESTS_E2E_E2E_UTIL_H_
#define MCSWEEP_TESTS_E2E_E2E_UTIL_H_

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "client/tools/episode_csv.h"
#include "common/text.h"
#include "coordinator/store.h"
#include "tests/testutil.h"
#include "worker/trainer.h"

namespace mcsweep::test {

inline constexpr const char* kSmallGrid = R"(name: e2e-grid
algorithm: qlearning
episodes: 150
seeds: [1, 2]
parameters:
  alpha: [0.25, 0.5, 1.0]
  gamma: 0.9
)";

inline std::string WriteFile(const TempDir& dir, const std::string& name, const std::string& text) {
  const std::string path = (dir.path() / name).string();
  std::ofstream(path) << text;
  return path;
}

// The stored episodes of `job` as `mcsweep train` CSV rows, without the wall-time column.
inline std::string StoredCsv(ResultsReader& store, int64_t job) {
  std::string out;
  const std::vector<EpisodeResult> rows = *store.Episodes(job);
  for (const EpisodeResult& r : rows) {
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
inline std::string TrainCsv(const std::string& csv) {
  std::string out;
  const auto lines = Lines(csv);
  for (size_t i = 1; i < lines.size(); ++i) {
    auto f = Split(lines[i], ',');
    f[5] = "0";
    for (size_t k = 0; k < f.size(); ++k) out += (k ? "," : "") + f[k];
    out += "\n";
  }
  return out;
}

// Every stored job equals `mcsweep train` with its parameters and seed, bit for bit.
inline void ExpectJobsEqualTrain(const std::string& db, int64_t sweep, size_t expected_jobs,
                                 int64_t episodes, const std::string& algorithm = "qlearning") {
  auto store = ResultsReader::Open(db);
  ASSERT_TRUE(store.ok()) << store.status().message();
  auto results = (*store)->Results(sweep);
  ASSERT_TRUE(results.ok());
  ASSERT_EQ(results->size(), expected_jobs);
  const TrainerInfo* info = *FindTrainer(algorithm);
  for (const JobResult& job : *results) {
    EXPECT_EQ(job.status, JobStatus::kDone) << job.job_id;
    EXPECT_EQ(job.episodes, episodes) << job.job_id;
    const std::vector<EpisodeResult> rows = *(*store)->Episodes(job.job_id);
    ASSERT_EQ(static_cast<int64_t>(rows.size()), episodes);
    for (int64_t i = 0; i < episodes; ++i) ASSERT_EQ(rows[i].episode, i);  // each exactly once

    auto params = ParamSetFromJson(algorithm, info->params, job.params_json);
    ASSERT_TRUE(params.ok());
    std::vector<std::string> args = {"train", "--algo", algorithm, "--quiet", "--seed",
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

// A loopback port free when asked (nothing else listens there in the test).
inline int FreeLoopbackPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof addr;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    close(fd);
    return 0;
  }
  close(fd);
  return ntohs(addr.sin_port);
}

// Polls the database until the sweep has nothing queued, running or paused.
inline bool WaitUntilFinished(const std::string& db, int64_t sweep, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto store = ResultsReader::Open(db);
    if (store.ok()) {
      auto counts = (*store)->Counts(sweep);
      if (counts.ok() && !counts->empty() && (*counts)[0].queued == 0 &&
          (*counts)[0].running == 0 && (*counts)[0].paused == 0 && (*counts)[0].to_propose == 0) {
        return true;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

class E2eTest : public ::testing::Test {
 protected:
  // Starts a coordinator on `bind` (a free loopback port by default) and waits for its endpoint.
  std::unique_ptr<Process> StartCoordinator(const std::string& db,
                                            std::vector<std::string> extra = {},
                                            const std::string& bind = "tcp://127.0.0.1:*") {
    std::vector<std::string> args = {"coordinator", "--db", db, "--bind", bind};
    args.insert(args.end(), extra.begin(), extra.end());
    const std::string tag = "coord" + std::to_string(++coordinators_);
    auto p = std::make_unique<Process>(MCSWEEP_BINARY, args, dir_.path() / (tag + ".out"),
                                       dir_.path() / (tag + ".err"));
    endpoint_ = p->WaitForLine("listening on ", std::chrono::seconds(10));
    return p;
  }
  std::unique_ptr<Process> StartWorker(const std::string& name,
                                       std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"worker", "--connect", endpoint_, "--threads", "1",
                                     "--name", name};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(MCSWEEP_BINARY, args, dir_.path() / (name + ".out"),
                                     dir_.path() / (name + ".err"));
  }
  // Polls `mcsweep status` from the database until the sweep has nothing queued, running or
  // paused.
  bool WaitUntilFinished(const std::string& db, int64_t sweep, std::chrono::seconds timeout) {
    return test::WaitUntilFinished(db, sweep, timeout);
  }

  // The count before `what` (" messages dropped", " failed commits") in `mcsweep status` of the
  // coordinator at endpoint_; -1 without an answer. `out` gets the whole status when given.
  int64_t StatusCount(const std::string& what, std::string* out = nullptr) {
    const auto status = RunMcsweep({"status", "--coordinator", endpoint_});
    if (out != nullptr) *out = status.out;
    const size_t at = status.out.find(what);
    if (status.exit_code != 0 || at == std::string::npos || at == 0) return -1;
    const size_t start = status.out.rfind(' ', at - 1) + 1;
    return std::stoll(status.out.substr(start, at - start));
  }
  int64_t DroppedMessages() { return StatusCount(" messages dropped"); }
  // Polls `mcsweep status` until the coordinator at endpoint_ counts `n` workers.
  bool WaitForWorkers(int n, std::chrono::seconds timeout) {
    const std::string want = "workers: " + std::to_string(n) + " ";
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (RunMcsweep({"status", "--coordinator", endpoint_}).out.find(want) != std::string::npos) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }

  // `mcsweep run` of `spec` into a new database with `threads` trainers; returns its path.
  std::string RunEmbedded(const std::string& spec, int threads) {
    const std::string db = (dir_.path() / ("run" + std::to_string(++runs_) + ".db")).string();
    const std::string file = WriteFile(dir_, "s" + std::to_string(runs_) + ".yaml", spec);
    const auto run =
        test::RunMcsweep({"run", file, "--db", db, "--threads", std::to_string(threads)});
    EXPECT_EQ(run.exit_code, 0) << run.err;
    return db;
  }

  // `spec` through a coordinator process and one worker into `db`; the coordinator is killed with
  // SIGKILL once `mid_way` holds of the database (polled, for at most 60 s) and restarted on the
  // same database and endpoint, and the sweep is run to its end. The restarted coordinator runs on
  // until the test ends: what it does after the sweep's last job (the models rule's last
  // pruning, a round later) lands while the caller waits for the database to settle.
  void KillTheCoordinatorMidWay(const std::string& spec, const std::string& db,
                                const std::function<bool(ResultsReader&)>& mid_way) {
    using namespace std::chrono_literals;
    const std::vector<std::string> fast = {"--heartbeat-ms", "200", "--liveness", "3"};
    auto coordinator = StartCoordinator(db, fast);
    ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
    const std::string endpoint = endpoint_;
    auto worker = StartWorker("w1", {"--heartbeat-ms", "200"});
    const std::string file = WriteFile(dir_, "killed.yaml", spec);
    ASSERT_EQ(test::RunMcsweep({"submit", file, "--coordinator", endpoint}).exit_code, 0);
    bool reached = false;
    for (const auto deadline = std::chrono::steady_clock::now() + 60s;
         !reached && std::chrono::steady_clock::now() < deadline;
         std::this_thread::sleep_for(5ms)) {
      auto store = ResultsReader::Open(db);
      reached = store.ok() && mid_way(**store);
    }
    ASSERT_TRUE(reached) << coordinator->err();
    coordinator->Signal(SIGKILL);
    ASSERT_EQ(coordinator->Wait(5s), -1);
    {
      auto store = ResultsReader::Open(db);
      const SweepCounts c = (*(*store)->Counts(1))[0];
      ASSERT_GT(c.queued + c.running + c.paused + c.to_propose, 0)
          << "the sweep ended before the kill";
    }
    auto restarted = StartCoordinator(db, fast, endpoint);
    ASSERT_EQ(endpoint_, endpoint) << restarted->err();
    ASSERT_TRUE(WaitUntilFinished(db, 1, 120s)) << restarted->err();
    still_running_ = std::move(restarted);
  }

  // `spec` through a coordinator process and two worker processes (one trainer each) into a
  // new database; returns its path.
  std::string RunWithTwoWorkers(const std::string& spec) {
    const std::string db = (dir_.path() / ("service" + std::to_string(++runs_) + ".db")).string();
    auto coordinator = StartCoordinator(db, {"--heartbeat-ms", "200", "--liveness", "3"});
    EXPECT_FALSE(endpoint_.empty()) << coordinator->err();
    auto w1 = StartWorker("w1-" + std::to_string(runs_), {"--heartbeat-ms", "200"});
    auto w2 = StartWorker("w2-" + std::to_string(runs_), {"--heartbeat-ms", "200"});
    EXPECT_TRUE(WaitForWorkers(2, std::chrono::seconds(30))) << coordinator->err();
    const std::string file = WriteFile(dir_, "two" + std::to_string(runs_) + ".yaml", spec);
    EXPECT_EQ(RunMcsweep({"submit", file, "--coordinator", endpoint_}).exit_code, 0);
    EXPECT_TRUE(WaitUntilFinished(db, 1, std::chrono::seconds(120))) << coordinator->err();
    return db;
  }

  TempDir dir_;
  std::string endpoint_;
  int coordinators_ = 0;
  int runs_ = 0;
  std::unique_ptr<Process> still_running_;  // stopped before dir_ is removed
};

}  // namespace mcsweep::test

#endif  // MCSWEEP_TESTS_E2E_E2E_UTIL_H_
