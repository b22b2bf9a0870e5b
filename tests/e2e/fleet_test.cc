// A large fleet, CI-sized: 2,000 simulated workers in a process of their own
// (tests/e2e/fleet_sim.cc: the real protocol's heartbeat) beside two real workers, all on one
// real coordinator process over loopback TCP. At --max-heartbeats 200 the coordinator asks them
// to beat every 10 s, the period 10,000 workers get at the default 1,000 a second: it must say
// so, judge them by it (none is lost), keep its memory per worker small, and a sweep of short
// jobs must still run on the two real workers, split between them, none sent to a busy one.
// The 10,000-worker figures themselves are measured by tests/bench/scale_bench.cc.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/resource.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::RunMcsweep;
using test::WriteFile;

constexpr int kSimulated = 2000;

// A field of /proc/PID/status in kB ("VmRSS"); -1 when it cannot be read.
long StatusKb(pid_t pid, const std::string& field) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  }
  return -1;
}

// The process's CPU time so far (user and system), in seconds.
double CpuSeconds(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));  // after "(comm) "
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {
    if (i == 14 || i == 15) ticks += std::stod(field);  // utime, stime
  }
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// (worker, jobs) of sweep 1's jobs done, by worker.
std::map<std::string, int> JobsByWorker(const std::string& db) {
  std::map<std::string, int> by;
  sqlite3* conn = nullptr;
  if (sqlite3_open_v2(db.c_str(), &conn, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* q = nullptr;
    sqlite3_prepare_v2(conn,
                       "SELECT worker, count(*) FROM jobs WHERE sweep_id = 1 AND status = 'done' "
                       "GROUP BY worker",
                       -1, &q, nullptr);
    while (q != nullptr && sqlite3_step(q) == SQLITE_ROW) {
      const auto* name = reinterpret_cast<const char*>(sqlite3_column_text(q, 0));
      by[name != nullptr ? name : ""] = sqlite3_column_int(q, 1);
    }
    sqlite3_finalize(q);
  }
  sqlite3_close(conn);
  return by;
}

class FleetTest : public test::E2eTest {};

TEST_F(FleetTest, TwoThousandSimulatedWorkersArePacedNoneIsLostAndShortJobsRunBesideThem) {
  // Each simulated worker holds two descriptors in its process and one in the coordinator's.
  rlimit files{};
  ASSERT_EQ(getrlimit(RLIMIT_NOFILE, &files), 0);
  if (files.rlim_max < 3 * kSimulated) GTEST_SKIP() << "needs " << 3 * kSimulated << " files";
  files.rlim_cur = files.rlim_max;
  ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &files), 0);

  const std::string db = (dir_.path() / "fleet.db").string();
  auto coordinator = StartCoordinator(db, {"--max-heartbeats", "200"});
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  const long rss_before = StatusKb(coordinator->pid(), "VmRSS");
  test::Process fleet(MCSWEEP_FLEET_SIM, {endpoint_, std::to_string(kSimulated), "120", "busy"},
                      dir_.path() / "fleet.out", dir_.path() / "fleet.err");
  ASSERT_TRUE(WaitForWorkers(kSimulated, 60s)) << coordinator->err() << fleet.err();

  // Idle, once every worker heard its period: what the fleet costs the coordinator (logged for
  // the record; docs/performance.md has the bench's figure) and its memory per worker.
  std::this_thread::sleep_for(12s);
  const double cpu_before = CpuSeconds(coordinator->pid());
  const auto wall_before = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(10s);
  const double share =
      (CpuSeconds(coordinator->pid()) - cpu_before) /
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_before).count();
  RecordProperty("coordinator_core_share_idle", std::to_string(share));
  const long per_worker_kb = (StatusKb(coordinator->pid(), "VmRSS") - rss_before) / kSimulated;
  EXPECT_LT(per_worker_kb, 64) << "kB of coordinator memory a simulated worker";

  // Two real workers and 1,000 one-episode jobs beside the busy fleet.
  auto w1 = StartWorker("real-1");
  auto w2 = StartWorker("real-2");
  ASSERT_TRUE(WaitForWorkers(kSimulated + 2, 60s)) << coordinator->err();
  const std::string file =
      WriteFile(dir_, "short.yaml",
                "name: beside\nalgorithm: qlearning\nepisodes: 1\nmax_steps: 20\nrepeats: 1000\n");
  ASSERT_EQ(RunMcsweep({"submit", file, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 180s)) << coordinator->err();

  // Every job done once, on the real workers, and shared between them.
  const auto by = JobsByWorker(db);
  int done = 0;
  for (const auto& [worker, jobs] : by) {
    done += jobs;
    EXPECT_EQ(worker.rfind("real-", 0), 0u) << worker << " ran " << jobs;
    EXPECT_GE(jobs, 250) << worker << ": a fair share of 1,000 between two alike";
  }
  EXPECT_EQ(done, 1000);
  std::string status;
  EXPECT_EQ(StatusCount(" messages dropped", &status), 0);
  EXPECT_EQ(status.find("never listed them"), std::string::npos) << status;
  // None of the fleet was lost on the way: each was judged by the period it was asked.
  EXPECT_TRUE(WaitForWorkers(kSimulated + 2, 5s));
  EXPECT_EQ(coordinator->err().find("missed 3 heartbeats"), std::string::npos);

  fleet.Signal(SIGTERM);
  ASSERT_EQ(fleet.Wait(30s), 0) << fleet.err();
  double longest = 0;
  long long sent = 0;
  ASSERT_EQ(std::sscanf(fleet.out().c_str(), "sent %lld longest_period %lf", &sent, &longest), 2)
      << fleet.out();
  EXPECT_DOUBLE_EQ(longest, 10.0) << "2,000 workers at 200 heartbeats a second";
}

}  // namespace
}  // namespace mcsweep
