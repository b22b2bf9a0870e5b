// One coordinator at scale, CI-sized: a 100,000-job sweep through a real coordinator process held
// to the memory a million-job sweep may have (1 GB for a million: 1 KB a job), across a SIGKILL
// and restart; and `run`'s closing summary of a sweep too large to print a row a job.
// The million-job figures themselves are measured by tests/bench/scale_bench.cc.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>

#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::RunMcsweep;
using test::WriteFile;

constexpr int64_t kJobs = 100000;

// 100 configurations x 1,000 seeds of one short episode each.
constexpr const char* kHundredThousand = R"(name: hundred-thousand
algorithm: qlearning
episodes: 1
max_steps: 20
repeats: 1000
parameters:
  alpha: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  gamma: [0.5, 0.6, 0.7, 0.8, 0.9, 0.91, 0.93, 0.95, 0.97, 0.99]
)";

// A field of /proc/PID/status in kB ("VmHWM", "VmRSS"); -1 when it cannot be read.
long ProcKb(pid_t pid, const std::string& field) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  }
  return -1;
}

// The jobs of sweep 1 in `db` that are not queued; -1 when it cannot be read.
int64_t Started(const std::string& db) {
  auto store = ResultsReader::Open(db);
  if (!store.ok()) return -1;
  auto counts = (*store)->Counts(1);
  if (!counts.ok() || counts->empty()) return -1;
  return kJobs - counts->front().queued;
}

// The lines of `text` that are not empty.
std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  for (std::string& line : Split(text, '\n')) {
    if (!line.empty()) out.push_back(std::move(line));
  }
  return out;
}

class ScaleTest : public test::E2eTest {};

TEST_F(ScaleTest, AHundredThousandJobSweepCostsTheCoordinatorUnderAKilobyteAJob) {
  const std::string db = (dir_.path() / "scale.db").string();
  const std::vector<std::string> options = {"--max-jobs", "200000", "--heartbeat-ms", "200"};
  auto coordinator = StartCoordinator(db, options);
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  const std::string endpoint = endpoint_;
  const long before = ProcKb(coordinator->pid(), "VmHWM");
  ASSERT_GT(before, 0);
  const std::string file = WriteFile(dir_, "scale.yaml", kHundredThousand);
  const auto submit =
      RunMcsweep({"submit", file, "--coordinator", endpoint, "--timeout-ms", "120000"});
  ASSERT_EQ(submit.exit_code, 0) << submit.err;
  const long grown = ProcKb(coordinator->pid(), "VmHWM") - before;
  EXPECT_LT(grown, kJobs) << "kB of peak memory for " << kJobs << " jobs: over 1 KB a job";
  const auto status = RunMcsweep({"status", "1", "--coordinator", endpoint});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("100000"), std::string::npos) << status.out;

  // A worker runs some; the coordinator is killed mid-way and restarted on the same file.
  // (It goes on running while its results are read below: those reads compare what does not
  // change, the rows' count and the first job's row, done early.)
  auto worker = StartWorker("w1", {"--heartbeat-ms", "200"});
  for (auto deadline = std::chrono::steady_clock::now() + 60s;
       Started(db) < 50 && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_GE(Started(db), 50) << coordinator->err();
  coordinator->Signal(SIGKILL);
  ASSERT_EQ(coordinator->Wait(5s), -1);
  const int64_t before_restart = Started(db);
  auto restarted = StartCoordinator(db, options, endpoint);
  ASSERT_EQ(endpoint_, endpoint) << restarted->err();
  for (auto deadline = std::chrono::steady_clock::now() + 60s;
       Started(db) < before_restart + 50 && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_GE(Started(db), before_restart + 50) << "the sweep goes on after the restart";
  EXPECT_LT(ProcKb(restarted->pid(), "VmHWM"), before + kJobs)
      << "a restart reads back what runs, not what waits";

  // Its results, however many: every job once, in pages under the message limit (20,000
  // positions a reply), as the database has them; the first rows; the best configurations.
  const auto every = RunMcsweep(
      {"results", "1", "--coordinator", endpoint, "--format", "csv", "--timeout-ms", "60000"});
  ASSERT_EQ(every.exit_code, 0) << every.err;
  EXPECT_EQ(Lines(every.out).size(), 1u + kJobs);
  const auto from_file = RunMcsweep({"results", "1", "--db", db, "--format", "csv"});
  ASSERT_EQ(from_file.exit_code, 0) << from_file.err;
  EXPECT_EQ(Lines(from_file.out).size(), 1u + kJobs);
  EXPECT_EQ(Lines(every.out).front(), Lines(from_file.out).front());
  EXPECT_EQ(Lines(every.out)[1], Lines(from_file.out)[1]);
  const auto top = RunMcsweep({"results", "1", "--coordinator", endpoint, "--top", "5"});
  ASSERT_EQ(top.exit_code, 0) << top.err;
  EXPECT_EQ(Lines(top.out).size(), 1u + 5u) << top.out;
  const auto configs =
      RunMcsweep({"results", "1", "--db", db, "--by-config", "--top", "3", "--format", "csv"});
  ASSERT_EQ(configs.exit_code, 0) << configs.err;
  EXPECT_EQ(Lines(configs.out).size(), 1u + 3u) << configs.out;

  // A cancel ends every queued job in the store at once.
  const auto cancel = RunMcsweep({"cancel", "1", "--coordinator", endpoint});
  ASSERT_EQ(cancel.exit_code, 0) << cancel.err;
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s)) << restarted->err();
  auto store = ResultsReader::Open(db);
  ASSERT_TRUE(store.ok());
  const SweepCounts c = (*(*store)->Counts(1))[0];
  EXPECT_EQ(c.queued, 0);
  EXPECT_EQ(c.done + c.cancelled + c.failed, kJobs);
  EXPECT_GT(c.cancelled, kJobs / 2);
}

// `run` of a sweep of more than 200 jobs ends with its best configurations, not a row a job;
// --all prints every job.
TEST_F(ScaleTest, RunEndsALargeSweepWithItsBestConfigurations) {
  const std::string spec = R"(name: summary
algorithm: qlearning
episodes: 1
max_steps: 20
repeats: 100
parameters:
  alpha: [0.1, 0.5, 0.9]
)";
  const std::string file = WriteFile(dir_, "summary.yaml", spec);
  const std::string db = (dir_.path() / "summary.db").string();
  const auto run = RunMcsweep({"run", file, "--db", db, "--threads", "2"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::vector<std::string> lines = Lines(run.out);
  // The rule line and header of --by-config's table, 3 configurations, and where the rest are.
  EXPECT_LT(lines.size(), 12u) << run.out;
  EXPECT_NE(run.out.find("(the best 3 of 3 configurations; every job: mcsweep results 1 or run "
                         "--all"),
            std::string::npos)
      << run.out;
  const auto by_config = RunMcsweep({"results", "1", "--db", db, "--by-config"});
  ASSERT_EQ(by_config.exit_code, 0);
  EXPECT_NE(run.out.find(Lines(by_config.out).back()), std::string::npos)
      << "the same rows as results --by-config:\n"
      << run.out << "\n"
      << by_config.out;
  const auto all = RunMcsweep({"run", file, "--db", db, "--all"});
  ASSERT_EQ(all.exit_code, 0) << all.err;
  EXPECT_EQ(Lines(all.out).size(), 1u + 300u) << "a header and a row a job";
}

}  // namespace
}  // namespace mcsweep
