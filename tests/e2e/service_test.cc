// End-to-end tests of the sweep service with real processes: a coordinator and worker processes
// on loopback (tcp://127.0.0.1 with a port the coordinator picks), the real client commands, and
// the embedded `mcsweep run`. Every wait is bounded.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

#include "common/rng.h"
#include "common/score.h"
#include "common/text.h"
#include "common/transport.h"
#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::RunMcsweep;
using test::TempDir;
using ServiceTest = test::E2eTest;
using test::ExpectJobsEqualTrain;
using test::FreeLoopbackPort;
using test::kSmallGrid;
using test::WriteFile;

TEST_F(ServiceTest, CoordinatorAndTwoWorkerProcessesRunAGridExactlyOnceEqualToTrain) {
  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db);
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  EXPECT_EQ(endpoint_.rfind("tcp://127.0.0.1:", 0), 0u);
  auto w1 = StartWorker("w1");
  auto w2 = StartWorker("w2");
  // Both registered before the sweep arrives: its first round then gives each a job.
  ASSERT_TRUE(WaitForWorkers(2, 10s)) << coordinator->err();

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
  EXPECT_EQ(test::Lines(results.out).size(), 7u);

  // Both workers did some of the work.
  auto store = ResultsReader::Open(db);
  std::set<std::string> workers;
  const std::vector<JobResult> jobs = *(*store)->Results(1);
  for (const JobResult& j : jobs) workers.insert(j.worker);
  EXPECT_EQ(workers, (std::set<std::string>{"w1", "w2"}));

  // The same file again is the same sweep, unless asked for a new one.
  const auto again = RunMcsweep({"submit", spec, "--coordinator", endpoint_});
  EXPECT_EQ(again.out, "1\n");
  EXPECT_NE(again.err.find("already submitted"), std::string::npos);
  // And so is the same meaning in other words: a comment, a flow list as a block, 0.50 for 0.5.
  std::string reworded = std::string("# the small grid, reworded\n") + kSmallGrid;
  reworded.replace(reworded.find("[0.25, 0.5, 1.0]"), 16, "\n    - 0.25\n    - 0.50\n    - 1.0");
  const auto same = RunMcsweep(
      {"submit", WriteFile(dir_, "reworded.yaml", reworded), "--coordinator", endpoint_});
  EXPECT_EQ(same.out, "1\n") << same.err;
  // A different value is a different sweep.
  std::string other = kSmallGrid;
  other.replace(other.find("gamma: 0.9"), 10, "gamma: 0.8");
  const auto different =
      RunMcsweep({"submit", WriteFile(dir_, "other.yaml", other), "--coordinator", endpoint_});
  EXPECT_EQ(different.out, "2\n") << different.err;
  ASSERT_TRUE(WaitUntilFinished(db, 2, 60s)) << coordinator->err();

  ExpectJobsEqualTrain(db, 1, 6, 150);

  w1->Signal(SIGTERM);
  w2->Signal(SIGTERM);
  coordinator->Signal(SIGTERM);
  EXPECT_EQ(w1->Wait(10s), 0);
  EXPECT_EQ(w2->Wait(10s), 0);
  EXPECT_EQ(coordinator->Wait(10s), 0);
}

// The coordinator serves the dashboard on its own database while it runs a sweep: the page's API
// sees the sweep and its episodes as they are stored; off loopback it wants a token.
TEST_F(ServiceTest, TheCoordinatorServesTheDashboardWhileASweepRuns) {
  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db, {"--http", "127.0.0.1:0"});
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  const std::string url = coordinator->WaitForLine("dashboard on http://", 10s);
  ASSERT_FALSE(url.empty()) << coordinator->out();
  const std::string host_port = url.substr(0, url.find('/'));
  const int port = std::stoi(host_port.substr(host_port.rfind(':') + 1));
  httplib::Client http("127.0.0.1", port);
  http.set_read_timeout(5);
  auto empty = http.Get("/api/sweeps");
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->status, 200);
  EXPECT_EQ(empty->body, "{\"sweeps\":[]}");

  auto worker = StartWorker("w1");
  const std::string spec = WriteFile(dir_, "grid.yaml", kSmallGrid);
  ASSERT_EQ(RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s)) << coordinator->err();
  auto sweeps = http.Get("/api/sweeps");
  ASSERT_TRUE(sweeps);
  EXPECT_NE(sweeps->body.find("\"episodes_stored\":900"), std::string::npos) << sweeps->body;
  auto page = http.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  coordinator->Signal(SIGTERM);
  EXPECT_EQ(coordinator->Wait(10s), 0) << coordinator->err();

  // Off loopback without a token: refused at start, naming the option.
  const auto refused =
      RunMcsweep({"coordinator", "--db", db, "--bind", "tcp://127.0.0.1:*", "--http", "0.0.0.0:0"});
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("--http 0.0.0.0:0 is reachable from other machines: give "
                             "--http-token-file"),
            std::string::npos)
      << refused.err;
}

// Thousands of random and mutated frames at a live coordinator, from several peers, then a real
// sweep: nothing crashes, nothing hostile is stored, every drop is counted, the sweep is exact.
TEST_F(ServiceTest, SurvivesAFloodOfRandomFramesThenRunsASweepExactly) {
  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db);
  ASSERT_FALSE(endpoint_.empty());
  {
    TransportContext ctx;
    std::vector<std::unique_ptr<DealerSocket>> peers;
    for (int i = 0; i < 5; ++i) {
      peers.push_back(std::make_unique<DealerSocket>(ctx, "hostile-" + std::to_string(i)));
      ASSERT_TRUE(peers.back()->Connect(endpoint_).ok());
    }
    wire::Envelope batch;
    batch.mutable_batch()->set_job_id(1);  // no such job yet, and never this peer's
    for (int i = 0; i < 50; ++i) batch.mutable_batch()->add_episodes()->set_episode(i);
    const std::string valid = EncodeEnvelope(batch);
    wire::Envelope old;
    old.mutable_status_query();
    std::string wrong_version = EncodeEnvelope(old);
    old.set_version(99);
    wrong_version = old.SerializeAsString();
    Rng rng(77);
    for (int i = 0; i < 5000; ++i) {
      std::string frame;
      switch (i % 4) {
        case 0:
          frame.resize(rng.UniformInt(200));
          for (char& c : frame) c = static_cast<char>(rng.UniformInt(256));
          break;
        case 1:
          frame = valid.substr(0, rng.UniformInt(valid.size()));
          break;
        case 2:
          frame = valid;
          frame[rng.UniformInt(frame.size())] ^= static_cast<char>(1 + rng.UniformInt(255));
          break;
        default:
          frame = i % 8 == 3 ? wrong_version : valid;
      }
      peers[i % peers.size()]->Send(frame);
    }
    // Larger than ZMQ_MAXMSGSIZE: the coordinator's socket drops it (and that peer) unread.
    peers[0]->Send(std::string(kMaxMessageBytes + 1024, 'x'));
    // The peers stay connected until the coordinator has counted what they sent (closing them
    // would discard frames still queued), however slow the machine.
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (DroppedMessages() < 2000 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(100ms);
    }
  }
  auto w = StartWorker("w");
  const std::string spec = WriteFile(dir_, "grid.yaml", kSmallGrid);
  const auto submit = RunMcsweep({"submit", spec, "--coordinator", endpoint_});
  ASSERT_EQ(submit.exit_code, 0) << submit.err << coordinator->err();
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s));
  EXPECT_GE(DroppedMessages(), 2000);
  ExpectJobsEqualTrain(db, 1, 6, 150);
  EXPECT_TRUE(coordinator->running());
}

// CPU seconds (user and system) of a process so far, and its resident memory in bytes.
std::pair<double, int64_t> CpuAndRss(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::vector<std::string> f((std::istream_iterator<std::string>(fields)),
                             std::istream_iterator<std::string>());
  const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  const double cpu = f.size() > 13 ? (std::stod(f[11]) + std::stod(f[12])) / tick : 0;
  const int64_t rss = f.size() > 21 ? std::stoll(f[21]) * sysconf(_SC_PAGESIZE) : 0;
  return {cpu, rss};
}

// 200 jobs of 40 episodes: about a second on two workers.
constexpr const char* kTwoHundredJobs = R"(name: fleet
algorithm: qlearning
episodes: 40
max_steps: 2000
repeats: 40
parameters:
  alpha: [0.1, 0.3, 0.5, 0.7, 0.9]
)";

// A fleet of 1,000 registered peers that take no job (each says its one slot is busy, and lists
// nothing) beside two real workers; then 20 more that take jobs and never run them (they list
// nothing): each sweep finishes, each episode once, equal to train, on the real workers alone.
TEST_F(ServiceTest, AFleetOfPeersThatRunNothingDoesNotStallASweep) {
  const std::string spec = WriteFile(dir_, "fleet.yaml", kTwoHundredJobs);
  std::string renamed = kTwoHundredJobs;
  renamed.replace(renamed.find("name: fleet"), 11, "name: fleet2");
  const std::string spec2 = WriteFile(dir_, "fleet2.yaml", renamed);
  // Times from a submit to the end of its sweep.
  const auto timed = [&](const std::string& db, const std::string& file, int64_t sweep) {
    const auto start = std::chrono::steady_clock::now();
    const auto submit = RunMcsweep({"submit", file, "--coordinator", endpoint_});
    EXPECT_EQ(submit.exit_code, 0) << submit.err;
    const bool finished = submit.exit_code == 0 && WaitUntilFinished(db, sweep, 300s);
    EXPECT_TRUE(finished);
    return finished
               ? std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
               : -1.0;
  };
  // The same sweep without the fleet, for the ratio.
  double alone = 0;
  {
    const std::string db = (dir_.path() / "alone.db").string();
    auto coordinator = StartCoordinator(db);
    auto w1 = StartWorker("alone1"), w2 = StartWorker("alone2");
    ASSERT_TRUE(WaitForWorkers(2, 10s)) << coordinator->err();
    alone = timed(db, spec, 1);
  }

  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db);
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  TransportContext ctx;
  std::vector<std::unique_ptr<DealerSocket>> full, takers;
  for (int i = 0; i < 1000; ++i) {
    full.push_back(std::make_unique<DealerSocket>(ctx, "full-" + std::to_string(i)));
    ASSERT_TRUE(full.back()->Connect(endpoint_).ok());
  }
  for (int i = 0; i < 20; ++i) {
    takers.push_back(std::make_unique<DealerSocket>(ctx, "taker-" + std::to_string(i)));
    ASSERT_TRUE(takers.back()->Connect(endpoint_).ok());
  }
  std::atomic<bool> stop{false}, with_takers{false};
  std::thread beat([&] {
    wire::Envelope busy;
    busy.mutable_heartbeat()->set_slots(1);
    busy.mutable_heartbeat()->set_busy(1);
    busy.mutable_heartbeat()->set_worker("full");
    const std::string busy_frame = EncodeEnvelope(busy);
    wire::Envelope idle;
    idle.mutable_heartbeat()->set_slots(1);
    idle.mutable_heartbeat()->set_worker("taker");
    const std::string idle_frame = EncodeEnvelope(idle);
    for (int round = 0; round < 600 && !stop.load(); ++round) {  // at most 10 minutes
      for (auto& s : full) s->Send(busy_frame);
      for (auto& s : takers) {
        if (with_takers.load()) s->Send(idle_frame);
        while (s->Receive(0)) {
        }
      }
      for (int i = 0; i < 10 && !stop.load(); ++i) std::this_thread::sleep_for(100ms);
    }
  });
  const bool registered = WaitForWorkers(1000, 30s);
  auto w1 = StartWorker("w1"), w2 = StartWorker("w2");
  const bool all = registered && WaitForWorkers(1002, 30s);
  const auto [cpu_before, rss_before] = CpuAndRss(coordinator->pid());
  const double beside_full = all ? timed(db, spec, 1) : -1;
  const auto [cpu_after, rss_after] = CpuAndRss(coordinator->pid());
  with_takers = true;
  const bool takers_in = WaitForWorkers(1022, 30s);
  const double beside_takers = takers_in ? timed(db, spec2, 2) : -1;
  const auto status = RunMcsweep({"status", "--coordinator", endpoint_});
  stop = true;
  beat.join();
  ASSERT_TRUE(all) << coordinator->err().substr(0, 2000);
  ASSERT_TRUE(takers_in);
  ASSERT_GT(beside_full, 0);
  ASSERT_GT(beside_takers, 0) << status.out;
  std::printf(
      "fleet: 200 jobs on two workers in %.2f s alone; %.2f s (%.2fx) beside 1,000 peers whose "
      "slots are busy (coordinator %.0f%% of a core, %.1f MB resident, %.1f MB more than "
      "before the sweep); %.2f s (%.2fx) with 20 peers that take jobs and run none\n",
      alone, beside_full, beside_full / alone, 100.0 * (cpu_after - cpu_before) / beside_full,
      static_cast<double>(rss_after) / 1e6, static_cast<double>(rss_after - rss_before) / 1e6,
      beside_takers, beside_takers / alone);
  // The takers lost what they were given: counted, and shown.
  EXPECT_NE(status.out.find("taken back from workers that never listed them"), std::string::npos)
      << status.out;
  auto store = ResultsReader::Open(db);
  for (const int64_t sweep : {1, 2}) {
    for (const JobResult& j : *(*store)->Results(sweep)) {
      EXPECT_TRUE(j.worker == "w1" || j.worker == "w2") << j.worker;
    }
  }
  ExpectJobsEqualTrain(db, 1, 200, 40);
  ExpectJobsEqualTrain(db, 2, 200, 40);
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
  EXPECT_EQ(test::Lines(status.out).size(), 1u) << status.out;  // the header only
}

bool WaitForErr(test::Process& p, const std::string& text, std::chrono::milliseconds timeout);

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
  // Wait until the first job is running (bounded; the cancel's counts depend on it).
  bool running = false;
  for (int i = 0; i < 600 && !running; ++i) {
    auto store = ResultsReader::Open(db);
    running = store.ok() && (*(*store)->Counts(1))[0].running == 1;
    if (!running) std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(running) << coordinator->err();
  // Some episodes of it stored first, so that cancelling loses work unless it keeps a checkpoint.
  int64_t before_cancel = 0;
  for (int i = 0; i < 600 && before_cancel < 5; ++i) {
    auto store = ResultsReader::Open(db);
    before_cancel = store.ok() ? (*(*store)->Counts(1))[0].episodes_stored : 0;
    if (before_cancel < 5) std::this_thread::sleep_for(50ms);
  }
  ASSERT_GE(before_cancel, 5) << coordinator->err();
  const auto cancel = RunMcsweep({"cancel", "1", "--coordinator", endpoint_});
  ASSERT_EQ(cancel.exit_code, 0) << cancel.err;
  EXPECT_NE(cancel.out.find("3 queued jobs cancelled, 1 running job told to stop"),
            std::string::npos)
      << cancel.out;
  ASSERT_TRUE(WaitUntilFinished(db, 1, 20s));
  int64_t ran = 0;
  {
    auto store = ResultsReader::Open(db);
    const SweepCounts c = (*(*store)->Counts(1))[0];
    EXPECT_EQ(c.cancelled, 4);
    ran = c.episodes_stored;
    // Progress is the share of the plan that ran, not 100%.
    EXPECT_EQ(c.episodes_total, 4 * 100000);
  }
  const auto cancelled_status = RunMcsweep({"status", "--db", db});
  EXPECT_NE(cancelled_status.out.find("sweep 1: 4 jobs cancelled, with 0."), std::string::npos)
      << cancelled_status.out;
  EXPECT_NE(cancelled_status.out.find("% of the planned episodes run; submitting the sweep again "
                                      "resumes them from where they stopped"),
            std::string::npos)
      << cancelled_status.out;
  // The same file again, with a comment and its keys in another order: the same sweep, resumed.
  const std::string again = WriteFile(dir_, "again.yaml",
                                      "# resumed after a cancel\nalgorithm: qlearning\n"
                                      "name: long\nparameters:\n  alpha: 1.0\n"
                                      "repeats: 4\nepisodes: 100000\n");
  const auto resubmit = RunMcsweep({"submit", again, "--coordinator", endpoint_});
  ASSERT_EQ(resubmit.exit_code, 0) << resubmit.err;
  EXPECT_EQ(resubmit.out, "1\n");
  EXPECT_NE(resubmit.err.find("it had been cancelled: 4 cancelled jobs queued again"),
            std::string::npos)
      << resubmit.err;
  {
    auto store = ResultsReader::Open(db);
    const SweepCounts c = (*(*store)->Counts(1))[0];
    EXPECT_EQ(c.cancelled, 0);
    EXPECT_EQ(c.queued + c.running, 4);
  }
  // The job that was running resumes from the checkpoint its cancel kept, after every episode
  // it had stored, not from episode 0.
  EXPECT_TRUE(WaitForErr(
      *worker, "job 1: resumed from its checkpoint after episode " + std::to_string(ran), 20s))
      << worker->err();
  ASSERT_EQ(RunMcsweep({"cancel", "1", "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 20s));
  auto store = ResultsReader::Open(db);
  EXPECT_EQ((*(*store)->Counts(1))[0].cancelled, 4);
  // A sweep that does not exist is bad input, not a cancel of nothing.
  const auto unknown = RunMcsweep({"cancel", "777", "--coordinator", endpoint_});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("no sweep 777"), std::string::npos) << unknown.err;
}

// Waits until the process's stderr holds `text`.
bool WaitForErr(test::Process& p, const std::string& text, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (p.err().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

// A worker stopped with SIGTERM says goodbye: the coordinator logs that it left and queues the
// job it was running again at once (not after missed heartbeats, with no attempt spent), the
// status says the job was interrupted, and the next worker resumes it where it stopped.
TEST_F(ServiceTest, AWorkerThatLeavesSaysSoAndItsJobResumesWhereItStopped) {
  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db);
  ASSERT_FALSE(endpoint_.empty());
  auto first = StartWorker("first");
  const std::string spec = WriteFile(dir_, "long.yaml",
                                     "name: long\nalgorithm: qlearning\nepisodes: 100000\n"
                                     "parameters:\n  alpha: 1.0\n");
  ASSERT_EQ(RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  int64_t stored = 0;
  for (int i = 0; i < 600 && stored < 5; ++i) {
    auto store = ResultsReader::Open(db);
    stored = store.ok() ? (*(*store)->Counts(1))[0].episodes_stored : 0;
    if (stored < 5) std::this_thread::sleep_for(50ms);
  }
  ASSERT_GE(stored, 5) << coordinator->err();
  first->Signal(SIGTERM);
  EXPECT_EQ(first->Wait(20s), 0) << first->err();
  EXPECT_TRUE(WaitForErr(*coordinator,
                         "worker first left; the 1 job it was running queued again at once", 5s))
      << coordinator->err();
  EXPECT_EQ(coordinator->err().find("missed"), std::string::npos) << coordinator->err();
  int64_t left_at = 0;
  {
    auto store = ResultsReader::Open(db);
    const SweepCounts c = (*(*store)->Counts(1))[0];
    EXPECT_EQ(c.running, 0);
    EXPECT_EQ(c.queued, 1);
    EXPECT_EQ(c.interrupted, 1);
    left_at = c.episodes_stored;
    EXPECT_EQ((*(*store)->Results(1))[0].attempts, 1);
  }
  const auto status = RunMcsweep({"status", "--coordinator", endpoint_});
  EXPECT_NE(status.out.find("sweep 1: 1 queued job was interrupted part-way"), std::string::npos)
      << status.out;
  auto second = StartWorker("second");
  EXPECT_TRUE(WaitForErr(
      *second, "job 1: resumed from its checkpoint after episode " + std::to_string(left_at), 20s))
      << second->err();
  ASSERT_EQ(RunMcsweep({"cancel", "1", "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 20s));
}

// A worker says what it connects to, that it waits for a coordinator not there yet, when it is
// registered, what it runs, that it is idle, and that the coordinator has gone quiet.
TEST_F(ServiceTest, TheWorkerSaysWhatItConnectsToAndWhenItIsRegistered) {
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(port);
  endpoint_ = endpoint;
  auto worker = StartWorker("w", {"--heartbeat-ms", "200"});
  EXPECT_TRUE(WaitForErr(
      *worker,
      "worker w: 1 trainer thread, connecting to " + endpoint + "; waiting for the coordinator",
      10s))
      << worker->err();
  EXPECT_TRUE(WaitForErr(*worker, "no answer yet from the coordinator at " + endpoint, 10s))
      << worker->err();
  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db, {"--heartbeat-ms", "200"}, endpoint);
  ASSERT_EQ(endpoint_, endpoint) << coordinator->err();
  EXPECT_TRUE(WaitForErr(*worker, "registered with the coordinator at " + endpoint, 10s))
      << worker->err();
  EXPECT_TRUE(WaitForErr(*worker, "waiting for jobs", 10s)) << worker->err();
  const std::string spec = WriteFile(dir_, "grid.yaml", kSmallGrid);
  ASSERT_EQ(RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s)) << coordinator->err();
  EXPECT_TRUE(WaitForErr(*worker, "job 6: done after 150 episodes", 10s)) << worker->err();
  coordinator->Signal(SIGKILL);
  EXPECT_TRUE(WaitForErr(*worker, "no heartbeat from the coordinator at " + endpoint, 20s))
      << worker->err();
  EXPECT_TRUE(worker->running()) << "the worker waits for the coordinator to come back";
}

// A batch job of workers (Slurm's) ends when the work does: --exit-when-idle.
TEST_F(ServiceTest, AWorkerToldToExitWhenIdleLeavesOnceTheSweepIsDone) {
  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db, {"--heartbeat-ms", "200"});
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  const std::string spec = WriteFile(dir_, "grid.yaml", kSmallGrid);
  ASSERT_EQ(RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  auto worker = StartWorker("w", {"--heartbeat-ms", "200", "--exit-when-idle", "1"});
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s)) << coordinator->err();
  EXPECT_EQ(worker->Wait(20s), 0) << worker->err();
  EXPECT_NE(worker->err().find("(--exit-when-idle): leaving"), std::string::npos) << worker->err();
  ExpectJobsEqualTrain(db, 1, 6, 150);
  // With no coordinator at all it leaves too, rather than hold a node until its time limit.
  const auto alone =
      RunMcsweep({"worker", "--connect", "tcp://127.0.0.1:9", "--exit-when-idle", "0.5"});
  EXPECT_EQ(alone.exit_code, 0) << alone.err;
}

// The database deleted under a running coordinator: everything written after would vanish with
// it, so the coordinator says so and stops with exit 1.
TEST_F(ServiceTest, CoordinatorStopsWhenItsDatabaseIsDeleted) {
  const std::string db = (dir_.path() / "results.db").string();
  auto coordinator = StartCoordinator(db);
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  std::filesystem::remove(db);
  EXPECT_EQ(coordinator->Wait(10s), 1);
  EXPECT_NE(coordinator->err().find("the database file '" + db + "' was deleted or moved"),
            std::string::npos)
      << coordinator->err();
}

// A coordinator started with no options listens on a socket in a directory only its user may
// enter: that user's worker and submit need no flags, and a worker of another Unix user (run as
// nobody through setpriv) gets nothing, whether it names the socket or not.
TEST(SharedHostTest, AnotherUserGetsNothingFromACoordinatorStartedWithNoOptions) {
  if (geteuid() != 0 || !std::filesystem::exists("/usr/bin/setpriv")) {
    GTEST_SKIP() << "another user needs root and setpriv; not tested here";
  }
  TempDir dir;
  // Everyone may pass through the test's directory: only the socket's own directory stops them.
  std::filesystem::permissions(dir.path(), std::filesystem::perms::owner_all |
                                               std::filesystem::perms::group_exec |
                                               std::filesystem::perms::others_exec);
  const std::vector<std::string> as_nobody = {"--reuid=65534", "--regid=65534", "--clear-groups",
                                              MCSWEEP_BINARY};
  std::vector<std::string> probe = as_nobody;
  probe.push_back("--version");
  if (test::RunCommand("/usr/bin/setpriv", probe).exit_code != 0) {
    GTEST_SKIP() << "nobody cannot run " << MCSWEEP_BINARY << " here";
  }
  const std::string runtime = (dir.path() / "run").string();
  setenv("MCSWEEP_RUNTIME_DIR", runtime.c_str(), 1);
  const std::string db = (dir.path() / "r.db").string();
  test::Process coordinator(MCSWEEP_BINARY, {"coordinator", "--db", db, "--heartbeat-ms", "200"},
                            dir.path() / "c.out", dir.path() / "c.err");
  const std::string endpoint = coordinator.WaitForLine("listening on ", 10s);
  ASSERT_EQ(endpoint, "ipc://" + runtime + "/coordinator.ipc") << coordinator.err();
  EXPECT_EQ(std::filesystem::status(runtime).permissions() & std::filesystem::perms::all,
            std::filesystem::perms::owner_all);

  // Another user: naming the socket, and with no options (the directory the environment names
  // is not theirs: refused, exit 1).
  std::vector<std::string> named = as_nobody;
  for (const char* a : {"worker", "--threads", "1", "--name", "stranger", "--connect"}) {
    named.push_back(a);
  }
  named.push_back(endpoint);
  test::Process stranger("/usr/bin/setpriv", named, dir.path() / "s.out", dir.path() / "s.err");
  std::vector<std::string> bare = as_nobody;
  bare.push_back("worker");
  const auto refused = test::RunCommand("/usr/bin/setpriv", bare, 10s);
  EXPECT_EQ(refused.exit_code, 1) << refused.err;
  EXPECT_NE(refused.err.find("owned by another user"), std::string::npos) << refused.err;

  // This user: no flags at all.
  test::Process mine(MCSWEEP_BINARY, {"worker", "--threads", "1", "--name", "mine"},
                     dir.path() / "m.out", dir.path() / "m.err");
  const std::string spec = WriteFile(dir, "s.yaml", kSmallGrid);
  const auto submit = RunMcsweep({"submit", spec});
  ASSERT_EQ(submit.exit_code, 0) << submit.err;
  EXPECT_EQ(submit.out, "1\n");
  const bool finished = test::WaitUntilFinished(db, 1, 60s);
  const auto status = RunMcsweep({"status", "--coordinator", endpoint});
  unsetenv("MCSWEEP_RUNTIME_DIR");
  ASSERT_TRUE(finished) << coordinator.err() << mine.err();
  EXPECT_NE(status.out.find("workers: 1 "), std::string::npos) << status.out;
  ExpectJobsEqualTrain(db, 1, 6, 150);
  auto store = ResultsReader::Open(db);
  for (const JobResult& j : *(*store)->Results(1)) EXPECT_EQ(j.worker, "mine");
  EXPECT_TRUE(stranger.running()) << stranger.err();
  EXPECT_EQ(stranger.err().find("registered"), std::string::npos) << stranger.err();
}

TEST(CoordinatorCommandTest, RefusesToListenOffLoopbackWithoutInsecure) {
  TempDir dir;
  const auto r = RunMcsweep(
      {"coordinator", "--db", (dir.path() / "x.db").string(), "--bind", "tcp://0.0.0.0:0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--bind tcp://0.0.0.0:0: refusing to listen off loopback"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("--insecure"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "x.db"));
}

TEST(ClientTest, DeadCoordinatorIsReportedWithinTheTimeout) {
  TempDir dir;
  const std::string spec = WriteFile(dir, "grid.yaml", kSmallGrid);
  const auto start = std::chrono::steady_clock::now();
  // Port 9 (discard) on loopback: nothing of ours listens there.
  const auto r =
      RunMcsweep({"submit", spec, "--coordinator", "tcp://127.0.0.1:9", "--timeout-ms", "500"});
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("did not answer within 0.5 s"), std::string::npos) << r.err;
  EXPECT_LT(secs, 5.0);
  const auto s =
      RunMcsweep({"status", "--coordinator", "tcp://127.0.0.1:9", "--timeout-ms", "300"});
  EXPECT_EQ(s.exit_code, 1);
  // With the default timeout, a refused connection is reported after a second of retries.
  const auto at_once = std::chrono::steady_clock::now();
  const auto refused = RunMcsweep({"submit", spec, "--coordinator", "tcp://127.0.0.1:9"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - at_once).count(), 4.0);
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("nothing listens at tcp://127.0.0.1:9 (connection refused)"),
            std::string::npos)
      << refused.err;
}

// An endpoint that is not one is bad input naming the form it should have (exit 2).
TEST(ClientTest, AMalformedEndpointSaysWhatAnEndpointLooksLike) {
  for (const std::string endpoint :
       {"localhost:5555", "tcp://127.0.0.1", "tcp://h:0", "udp://h:1", "tcp://h:5555x"}) {
    const auto r = RunMcsweep({"status", "--coordinator", endpoint});
    EXPECT_EQ(r.exit_code, 2) << endpoint;
    EXPECT_NE(r.err.find("an endpoint looks like tcp://HOST:PORT"), std::string::npos) << r.err;
  }
  const auto worker = RunMcsweep({"worker", "--connect", "localhost:5555"});
  EXPECT_EQ(worker.exit_code, 2);
  EXPECT_NE(worker.err.find("--connect: 'localhost:5555': no transport"), std::string::npos)
      << worker.err;
  const auto coordinator = RunMcsweep({"coordinator", "--bind", "127.0.0.1:5555"});
  EXPECT_EQ(coordinator.exit_code, 2);
  EXPECT_NE(coordinator.err.find("--bind: '127.0.0.1:5555'"), std::string::npos) << coordinator.err;
}

// `mcsweep run` writes ./mcsweep.db; the query commands then read it without being told.
TEST(EmbeddedRunTest, QueryCommandsReadTheDatabaseRunWroteByDefault) {
  TempDir dir;
  const std::string spec = WriteFile(dir, "grid.yaml", kSmallGrid);
  const auto run = test::RunMcsweepIn(dir.path(), {"run", "grid.yaml", "--threads", "2"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "mcsweep.db"));
  const auto results = test::RunMcsweepIn(dir.path(), {"results", "1", "--format", "csv"});
  ASSERT_EQ(results.exit_code, 0) << results.err;
  EXPECT_EQ(test::Lines(results.out).size(), 7u) << results.out;
  const auto status = test::RunMcsweepIn(dir.path(), {"status"});
  EXPECT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("900/900"), std::string::npos) << status.out;
  // The rows printed all share alpha and gamma: they still show them, and the sort's key.
  const auto sorted =
      test::RunMcsweepIn(dir.path(), {"results", "1", "--sort", "alpha:asc", "--top", "2"});
  ASSERT_EQ(sorted.exit_code, 0) << sorted.err;
  EXPECT_EQ(test::Lines(sorted.out)[0].rfind("job  alpha  seed  status", 0), 0u) << sorted.out;
  const auto where = test::RunMcsweepIn(dir.path(), {"results", "1", "--where", "gamma=0.9"});
  EXPECT_EQ(test::Lines(where.out)[0].rfind("job  alpha  gamma  seed", 0), 0u) << where.out;
  // A filter that matches nothing says so, and what it could have matched.
  const auto nothing = test::RunMcsweepIn(dir.path(), {"results", "1", "--where", "gamma=0.95"});
  EXPECT_EQ(nothing.exit_code, 0);
  EXPECT_NE(nothing.err.find("no job of sweep 1 has gamma=0.95 (gamma is one of 0.9)"),
            std::string::npos)
      << nothing.err;
  const auto typo = test::RunMcsweepIn(dir.path(), {"results", "1", "--where", "alhpa=0.5"});
  EXPECT_EQ(typo.exit_code, 2);
  EXPECT_NE(typo.err.find("--where alhpa=0.5: sweep 1 has no parameter 'alhpa' (did you mean "
                          "alpha?); its parameters are alpha, bins,"),
            std::string::npos)
      << typo.err;
  // The seed is a column to filter by like a parameter; no sweep id: the latest, said.
  const auto seed =
      test::RunMcsweepIn(dir.path(), {"results", "--where", "seed=2", "--format", "csv"});
  ASSERT_EQ(seed.exit_code, 0) << seed.err;
  EXPECT_EQ(seed.err, "sweep 1 (the latest; give a sweep id for another)\n");
  const std::vector<std::string> seed_rows = test::Lines(seed.out);
  ASSERT_EQ(seed_rows.size(), 4u) << seed.out;  // the header and the 3 alphas' seed-2 jobs
  for (size_t i = 1; i < seed_rows.size(); ++i) {
    EXPECT_NE(seed_rows[i].find(",2,done,"), std::string::npos) << seed_rows[i];
  }
  const auto bad_seed = test::RunMcsweepIn(dir.path(), {"results", "1", "--where", "seed=-1"});
  EXPECT_EQ(bad_seed.exit_code, 2);
  EXPECT_NE(bad_seed.err.find("--where seed=-1: "), std::string::npos) << bad_seed.err;
  const auto by_config = test::RunMcsweepIn(dir.path(), {"results", "1", "--by-config"});
  ASSERT_EQ(by_config.exit_code, 0) << by_config.err;
  // The rule that ranks them, the bounds of their intervals, the header and 3 alphas x 2 seeds.
  EXPECT_EQ(test::Lines(by_config.out).size(), 6u) << by_config.out;
  EXPECT_EQ(test::Lines(by_config.out)[0], RankingRule(Objective())) << by_config.out;
  EXPECT_NE(by_config.out.find("  done    150       2      -"), std::string::npos) << by_config.out;
  // Elsewhere there is nothing to read (and no coordinator of this user's: its socket's
  // directory is the test's own): say where to look.
  TempDir empty;
  setenv("MCSWEEP_RUNTIME_DIR", (empty.path() / "run").c_str(), 1);
  const auto none = test::RunMcsweepIn(empty.path(), {"results", "1"});
  unsetenv("MCSWEEP_RUNTIME_DIR");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("no ./mcsweep.db here (where mcsweep run writes) and no coordinator of "
                          "yours running on this machine: give --db FILE, or --coordinator "
                          "ENDPOINT"),
            std::string::npos)
      << none.err;
  const auto both = test::RunMcsweepIn(
      dir.path(), {"results", "1", "--db", "mcsweep.db", "--coordinator", "tcp://127.0.0.1:9"});
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("not both"), std::string::npos) << both.err;
}

// With neither --db nor ./mcsweep.db, the query commands read this user's coordinator when one
// listens on its socket, and say so; ./mcsweep.db, where there is one, comes first; a socket
// file its killed coordinator left is not taken for one.
TEST(ClientTest, QueryCommandsWithNoSourceReadYourCoordinatorAndSayWhichTheyRead) {
  TempDir dir;
  const std::string runtime = (dir.path() / "run").string();
  setenv("MCSWEEP_RUNTIME_DIR", runtime.c_str(), 1);
  const std::filesystem::path elsewhere = dir.path() / "elsewhere";
  std::filesystem::create_directory(elsewhere);
  const std::string db = (dir.path() / "c.db").string();
  auto coordinator = std::make_unique<test::Process>(
      MCSWEEP_BINARY, std::vector<std::string>{"coordinator", "--db", db}, dir.path() / "c.out",
      dir.path() / "c.err");
  const std::string endpoint = coordinator->WaitForLine("listening on ", 10s);
  const std::string spec = WriteFile(dir, "s.yaml", kSmallGrid);
  ASSERT_EQ(test::RunMcsweepIn(elsewhere, {"submit", spec}).exit_code, 0);
  const std::string said = "reading your coordinator at " + endpoint + " (no ./mcsweep.db here)\n";
  const auto status = test::RunMcsweepIn(elsewhere, {"status"});
  EXPECT_EQ(status.exit_code, 0) << status.err;
  EXPECT_EQ(status.err, said);
  EXPECT_NE(status.out.find("e2e-grid"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("workers: 0 "), std::string::npos) << status.out;  // live figures
  const auto results = test::RunMcsweepIn(elsewhere, {"results", "1", "--format", "csv"});
  EXPECT_EQ(results.exit_code, 0) << results.err;
  EXPECT_EQ(results.err, said);
  EXPECT_EQ(test::Lines(results.out).size(), 7u) << results.out;  // the header and 6 jobs
  // A database here comes first, and nothing is said of it.
  ASSERT_EQ(test::RunMcsweepIn(dir.path(), {"run", "s.yaml", "--threads", "2"}).exit_code, 0);
  const auto here = test::RunMcsweepIn(dir.path(), {"status"});
  EXPECT_EQ(here.exit_code, 0) << here.err;
  EXPECT_EQ(here.err, "");
  EXPECT_NE(here.out.find("900/900"), std::string::npos) << here.out;
  // Killed, its socket file stays; nothing listens on it, and that is said.
  coordinator->Signal(SIGKILL);
  coordinator.reset();
  EXPECT_TRUE(std::filesystem::exists(runtime + "/coordinator.ipc"));
  const auto gone = test::RunMcsweepIn(elsewhere, {"status"});
  unsetenv("MCSWEEP_RUNTIME_DIR");
  EXPECT_EQ(gone.exit_code, 2);
  EXPECT_NE(gone.err.find("no coordinator of yours running on this machine"), std::string::npos)
      << gone.err;
}

// The step after "which is best": `best` writes a sweep file that trains the best
// configuration again; run, it stores the same episodes, so the same score, bit for bit; and
// `--format train` gives the train command of its best seed, whose episodes are that job's.
TEST(EmbeddedRunTest, BestWritesASweepFileThatTrainsTheBestConfigurationAgainBitForBit) {
  TempDir dir;
  const std::string spec = WriteFile(dir, "tpe.yaml", R"(name: search
algorithm: qlearning
method: tpe
count: 8
seed: 5
episodes: 600
max_steps: 3000
seeds: [1, 2]
parameters:
  alpha: {log_uniform: [0.05, 0.9]}
  gamma: {uniform: [0.9, 1.0]}
tpe: {batch: 4, startup: 4}
scheduler: {type: successive_halving, min_episodes: 60}
)");
  ASSERT_EQ(test::RunMcsweepIn(dir.path(), {"run", spec}).exit_code, 0);
  const auto best = test::RunMcsweepIn(dir.path(), {"best", "--out", "best.yaml"});
  ASSERT_EQ(best.exit_code, 0) << best.err;
  const std::string file = test::ReadFile(dir.path() / "best.yaml");
  EXPECT_NE(file.find("\nseeds: [1, 2]\nparameters:\n  alpha: "), std::string::npos) << file;
  EXPECT_EQ(file.find("scheduler"), std::string::npos) << file;  // the whole run, not stopped
  // A string stays a string however it reads ("yes", "1e-3"): quoted.
  EXPECT_NE(file.find("\n  policy: \"epsilon_greedy\"\n"), std::string::npos) << file;
  ASSERT_EQ(test::RunMcsweepIn(dir.path(), {"run", "best.yaml", "--db", "again.db"}).exit_code, 0);
  // The best row of the search and the one row of the rerun: the same score, to the last bit.
  const auto first = test::RunMcsweepIn(
      dir.path(), {"results", "1", "--by-config", "--top", "1", "--format", "json"});
  const auto again = test::RunMcsweepIn(
      dir.path(), {"results", "1", "--by-config", "--format", "json", "--db", "again.db"});
  const auto mean = [](const std::string& json) {
    const size_t at = json.find("\"mean\":");
    return json.substr(at, json.find(',', at) - at);
  };
  EXPECT_EQ(mean(first.out), mean(again.out)) << first.out << again.out;
  EXPECT_NE(first.out.find("\"complete\":true"), std::string::npos) << first.out;
  const auto search_results =
      test::RunMcsweepIn(dir.path(), {"results", "1", "--format", "csv"}).out;
  const auto rerun_results =
      test::RunMcsweepIn(dir.path(), {"results", "1", "--format", "csv", "--db", "again.db"}).out;
  for (const std::string& line : test::Lines(rerun_results)) {
    if (line.rfind("job_id", 0) == 0) continue;
    // job_id,params...,seed,status,episodes,final,best,eval,seconds,...: the same from the
    // parameters to the last evaluation, in some row of the search.
    const std::string body = line.substr(line.find(','));
    const std::string scores = body.substr(0, body.find(",done,") + 6);
    EXPECT_NE(search_results.find(scores), std::string::npos) << scores;
  }
  // The train command of the best seed, run: its episodes are that seed's, reward and steps.
  const auto train = test::RunMcsweepIn(dir.path(), {"best", "--format", "train"});
  ASSERT_EQ(train.exit_code, 0) << train.err;
  EXPECT_EQ(train.out.rfind("mcsweep train --algo qlearning --set alpha=", 0), 0u) << train.out;
  std::vector<std::string> args = Split(std::string(Trim(train.out)), ' ');
  args.erase(args.begin());  // "mcsweep"
  args.insert(args.end(), {"--out", "train.csv", "--quiet"});
  ASSERT_EQ(test::RunMcsweepIn(dir.path(), args).exit_code, 0);
  const size_t seed_at = again.out.find("\"best_seed\":") + 12;
  const std::string best_seed = again.out.substr(seed_at, again.out.find(',', seed_at) - seed_at);
  const std::vector<std::string> exported =
      test::Lines(test::RunMcsweepIn(dir.path(), {"export", "1", "--db", "again.db"}).out);
  const std::vector<std::string> header = Split(exported[0], ',');
  const auto column = [&](const std::string& name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  std::vector<std::string> stored;
  for (size_t i = 1; i < exported.size(); ++i) {
    const std::vector<std::string> f = Split(exported[i], ',');
    if (f[column("seed")] != best_seed) continue;
    stored.push_back(f[column("episode")] + "," + f[column("total_reward")] + "," +
                     f[column("steps")]);
  }
  std::vector<std::string> trained;
  for (const std::string& line : test::Lines(test::ReadFile(dir.path() / "train.csv"))) {
    const std::vector<std::string> f = Split(line, ',');
    if (f[0] != "episode") trained.push_back(f[0] + "," + f[1] + "," + f[2]);
  }
  EXPECT_EQ(stored.size(), 600u);
  EXPECT_EQ(trained, stored);
}

// The README's tutorial, run as written: its sweep file, then each `$ mcsweep results ...` it
// shows prints the lines it shows (to its "..."), but for the wall times of the last column.
TEST(EmbeddedRunTest, TheReadmeTutorialPrintsWhatTheReadmeShows) {
  const std::string readme = test::ReadFile(std::string(MCSWEEP_SOURCE_DIR) + "/README.md");
  const size_t yaml = readme.find("```yaml\n", readme.find("Save this as `my-sweep.yaml`"));
  ASSERT_NE(yaml, std::string::npos);
  const size_t from = yaml + 8;
  TempDir dir;
  WriteFile(dir, "my-sweep.yaml", readme.substr(from, readme.find("```", from) - from));
  ASSERT_EQ(test::RunMcsweepIn(dir.path(), {"run", "my-sweep.yaml"}).exit_code, 0);
  const std::vector<std::string> lines = test::Lines(readme);
  int checked = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].rfind("$ mcsweep results ", 0) != 0) continue;
    std::vector<std::string> args = Split(lines[i].substr(10), ' ');
    const auto got = test::RunMcsweepIn(dir.path(), args);
    ASSERT_EQ(got.exit_code, 0) << lines[i] << "\n" << got.err;
    const std::vector<std::string> printed = test::Lines(got.out);
    for (size_t k = 0; i + 1 + k < lines.size(); ++k) {
      const std::string& shown = lines[i + 1 + k];
      if (shown == "..." || shown.rfind("$ ", 0) == 0 || shown.rfind("```", 0) == 0) break;
      ASSERT_LT(k, printed.size()) << lines[i];
      // A job row's last column is its wall time: it varies from run to run.
      const bool timed = shown.find("seconds") == std::string::npos &&
                         lines[i].find("--by-config") == std::string::npos;
      const auto cut = [&](const std::string& t) { return timed ? t.substr(0, t.rfind("  ")) : t; };
      EXPECT_EQ(cut(printed[k]), cut(shown)) << lines[i];
      ++checked;
    }
  }
  EXPECT_GE(checked, 10);  // the two commands' lines: the tutorial still shows them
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
  // Filters are bound parameters: an injection attempt matches nothing and breaks nothing.
  const auto filtered = RunMcsweep({"results", "1", "--db", db, "--where", "alpha=0.5", "--format",
                                    "csv", "--sort", "seed:desc"});
  ASSERT_EQ(filtered.exit_code, 0) << filtered.err;
  const auto rows = test::Lines(filtered.out);
  ASSERT_EQ(rows.size(), 3u) << filtered.out;
  EXPECT_EQ(Split(rows[1], ',')[1], "0.5");
  EXPECT_NE(rows[1].find(",2,done,"), std::string::npos) << rows[1];  // seed 2 first
  const auto injected = RunMcsweep(
      {"results", "1", "--db", db, "--where", "alpha=0.5' OR '1'='1", "--format", "csv"});
  EXPECT_EQ(injected.exit_code, 0);
  EXPECT_EQ(test::Lines(injected.out).size(), 1u) << injected.out;
  const auto top = RunMcsweep({"results", "1", "--db", db, "--sort", "final_moving_average",
                               "--top", "2", "--format", "csv"});
  EXPECT_EQ(test::Lines(top.out).size(), 3u);
  const auto exported = RunMcsweep({"export", "1", "--episodes", "--db", db});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  EXPECT_EQ(test::Lines(exported.out).size(), 901u);  // header + every episode
  // Episodes are the default: the same export without saying so.
  const auto by_default = RunMcsweep({"export", "1", "--db", db});
  EXPECT_EQ(by_default.exit_code, 0) << by_default.err;
  EXPECT_EQ(by_default.out, exported.out);

  const auto unknown = RunMcsweep({"results", "7", "--db", db});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("no sweep 7"), std::string::npos) << unknown.err;
  const auto both = RunMcsweep({"status", "--db", db, "--coordinator", "tcp://127.0.0.1:9"});
  EXPECT_EQ(both.exit_code, 2);

  // Run again when done: said so, not "resuming".
  const auto again = RunMcsweep({"run", spec, "--db", db});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("(already done: nothing to run)"), std::string::npos) << again.err;
  auto store = ResultsReader::Open(db);
  EXPECT_EQ((*store)->Counts(0)->size(), 1u);
  const auto fresh = RunMcsweep({"run", spec, "--db", db, "--new"});
  ASSERT_EQ(fresh.exit_code, 0) << fresh.err;
  EXPECT_EQ((*store)->Counts(0)->size(), 2u);
}

TEST(EmbeddedRunTest, InterruptedRunResumesWhenRunAgain) {
  TempDir dir;
  // alpha 1: 25,000 steps every episode, so the run is still going when interrupted.
  const std::string spec = WriteFile(dir, "long.yaml",
                                     "name: long\nalgorithm: qlearning\nepisodes: 1200\n"
                                     "repeats: 4\nparameters:\n  alpha: 1.0\n");
  const std::string db = (dir.path() / "run.db").string();
  test::Process run(test::McsweepBinary(), {"run", spec, "--db", db, "--threads", "2"},
                    dir.path() / "run.out", dir.path() / "run.err");
  bool some_stored = false;
  for (int i = 0; i < 400 && !some_stored; ++i) {
    std::this_thread::sleep_for(25ms);
    auto store = ResultsReader::Open(db);
    if (!store.ok()) continue;
    auto counts = (*store)->Counts(1);
    some_stored = counts.ok() && (*counts)[0].episodes_stored >= 200;
  }
  ASSERT_TRUE(some_stored) << run.err();
  run.Signal(SIGINT);
  EXPECT_EQ(run.Wait(20s), 1);
  EXPECT_NE(run.err().find("interrupted: run the same command again to resume"), std::string::npos)
      << run.err();
  {
    auto store = ResultsReader::Open(db);
    const SweepCounts c = (*(*store)->Counts(1))[0];
    EXPECT_LT(c.episodes_stored, 4800);
    // Nothing runs any more, and the status says so: the two jobs it was running were given
    // back (its worker said goodbye), queued to resume from where they stopped.
    EXPECT_EQ(c.running, 0);
    EXPECT_EQ(c.interrupted, 2);
  }
  const auto status = RunMcsweep({"status", "--db", db});
  EXPECT_NE(status.out.find("sweep 1: 2 queued jobs were interrupted part-way"), std::string::npos)
      << status.out;
  const auto again = RunMcsweep({"run", spec, "--db", db, "--threads", "2"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("(resuming)"), std::string::npos);
  ExpectJobsEqualTrain(db, 1, 4, 1200);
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
  // Jobs that ask what `run`'s one worker does not have (a GPU, more CPUs than its threads)
  // would wait for ever: refused at once, nothing stored.
  const std::string gpu =
      WriteFile(dir, "gpu.yaml", "name: g\nalgorithm: qlearning\nresources: {gpus: 1}\n");
  const auto refused = RunMcsweep({"run", gpu, "--db", db, "--threads", "2"});
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find(gpu + ": resources: its jobs ask up to 1 CPU, 1 GPU; mcsweep run "
                                   "offers 2 CPUs here and no GPU"),
            std::string::npos)
      << refused.err;
  const std::string cpus =
      WriteFile(dir, "cpus.yaml", "name: c\nalgorithm: qlearning\nresources: {cpus: 3}\n");
  EXPECT_EQ(RunMcsweep({"run", cpus, "--db", db, "--threads", "2"}).exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(db));
}

}  // namespace
}  // namespace mcsweep
