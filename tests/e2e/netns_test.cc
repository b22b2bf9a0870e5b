// Many hosts on one machine: network namespaces the test makes itself (one for the coordinator,
// one per worker host), joined by veth pairs with addresses the test assigns inside them. Nothing
// outside these namespaces is ever addressed. A coordinator bound to its namespace's addresses
// with CURVE keys, workers in the other namespaces with theirs; a worker host's link cut
// mid-sweep; a worker whose key is unknown. Skipped, saying so, where namespaces cannot be made
// (not root, no `ip`).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::CommandResult;
using test::Process;
using test::RunCommand;
using test::TempDir;
using test::WriteFile;

constexpr const char* kIp = "/usr/sbin/ip";

CommandResult Ip(const std::vector<std::string>& args) {
  return RunCommand(kIp, args, std::chrono::seconds(20));
}

// The namespaces and links of one test, named after its process so parallel runs never meet;
// deleted (with their veths) by the destructor.
class Hosts {
 public:
  Hosts() : tag_(std::to_string(getpid())) {}
  ~Hosts() {
    for (const std::string& ns : made_) Ip({"netns", "del", ns});
  }
  std::string Name(const std::string& role) const { return "mcs-" + role + "-" + tag_; }

  // A namespace with its loopback up; false (and `why`) when it cannot be made.
  bool Add(const std::string& role, std::string* why) {
    const std::string ns = Name(role);
    const CommandResult r = Ip({"netns", "add", ns});
    if (r.exit_code != 0) {
      *why = "ip netns add: " + r.err;
      return false;
    }
    made_.push_back(ns);
    return Ip({"-n", ns, "link", "set", "lo", "up"}).exit_code == 0;
  }
  // A veth pair between namespaces `a` and `b`, `a_address` and `b_address` (CIDR) on its ends,
  // both up. The ends are named `name`a and `name`b (at most 15 characters with the tag).
  bool Link(const std::string& name, const std::string& a, const std::string& a_address,
            const std::string& b, const std::string& b_address) {
    const std::string end_a = name + "a" + tag_, end_b = name + "b" + tag_;
    const std::vector<std::vector<std::string>> steps = {
        {"link", "add", end_a, "type", "veth", "peer", "name", end_b},
        {"link", "set", end_a, "netns", Name(a)},
        {"link", "set", end_b, "netns", Name(b)},
        {"-n", Name(a), "addr", "add", a_address, "dev", end_a},
        {"-n", Name(b), "addr", "add", b_address, "dev", end_b},
        {"-n", Name(a), "link", "set", end_a, "up"},
        {"-n", Name(b), "link", "set", end_b, "up"},
    };
    for (const auto& step : steps) {
      if (Ip(step).exit_code != 0) return false;
    }
    return true;
  }
  // Cuts the link at its end in namespace `b`, as a pulled cable on that host would.
  bool Cut(const std::string& name, const std::string& b) {
    return Ip({"-n", Name(b), "link", "set", name + "b" + tag_, "down"}).exit_code == 0;
  }
  // Plugs it back in.
  bool Heal(const std::string& name, const std::string& b) {
    return Ip({"-n", Name(b), "link", "set", name + "b" + tag_, "up"}).exit_code == 0;
  }

  // `args` of mcsweep, run inside the namespace of `role`.
  std::vector<std::string> In(const std::string& role, std::vector<std::string> args) const {
    std::vector<std::string> full = {"netns", "exec", Name(role), MCSWEEP_BINARY};
    full.insert(full.end(), args.begin(), args.end());
    return full;
  }

 private:
  std::string tag_;
  std::vector<std::string> made_;
};

// A job of `worker` is running with episodes stored.
bool RunningOn(const std::string& db, const std::string& worker) {
  auto store = ResultsReader::Open(db);
  if (!store.ok()) return false;
  auto jobs = (*store)->Results(1);
  if (!jobs.ok()) return false;
  for (const JobResult& j : *jobs) {
    if (j.worker == worker && j.status == JobStatus::kRunning && j.episodes > 0) return true;
  }
  return false;
}

TEST(MultiHostTest, WorkersOnOtherHostsRunASweepExactlyThroughACutLinkAndAStrangerGetsNothing) {
  if (geteuid() != 0 || !std::filesystem::exists(kIp)) {
    GTEST_SKIP() << "network namespaces need root and " << kIp << "; not tested here";
  }
  Hosts hosts;
  std::string why;
  if (!hosts.Add("c", &why)) GTEST_SKIP() << "cannot make network namespaces: " << why;
  ASSERT_TRUE(hosts.Add("w1", &why)) << why;
  ASSERT_TRUE(hosts.Add("w2", &why)) << why;
  ASSERT_TRUE(hosts.Link("mc1", "c", "10.231.1.1/24", "w1", "10.231.1.2/24"));
  ASSERT_TRUE(hosts.Link("mc2", "c", "10.231.2.1/24", "w2", "10.231.2.2/24"));

  TempDir dir;
  const auto path = [&](const std::string& name) { return (dir.path() / name).string(); };
  for (const std::string name : {"coordinator", "w1", "w2", "client", "stranger"}) {
    ASSERT_EQ(test::RunMcsweep({"keygen", path(name)}).exit_code, 0);
  }
  const std::string db = path("results.db");
  // Bound to its two addresses on the worker networks, and to its own loopback for the client.
  Process coordinator(
      kIp,
      hosts.In("c", {"coordinator", "--db", db, "--bind", "tcp://10.231.1.1:5555", "--bind",
                     "tcp://10.231.2.1:5555", "--bind", "tcp://127.0.0.1:5555", "--curve-secret",
                     path("coordinator.key"), "--curve-workers", path("w1.pub"), path("w2.pub"),
                     "--curve-clients", path("client.pub"), "--heartbeat-ms", "200"}),
      path("c.out"), path("c.err"));
  ASSERT_EQ(coordinator.WaitForLine("listening on tcp://127.0.0.1:", 10s), "5555")
      << coordinator.err();
  const auto worker = [&](const std::string& host, const std::string& name,
                          const std::string& address, const std::string& key) {
    return std::make_unique<Process>(
        kIp,
        hosts.In(host, {"worker", "--connect", "tcp://" + address + ":5555", "--threads", "1",
                        "--name", name, "--heartbeat-ms", "200", "--curve-server-key",
                        path("coordinator.pub"), "--curve-key", path(key + ".key")}),
        path(name + ".out"), path(name + ".err"));
  };
  auto w1 = worker("w1", "w1", "10.231.1.1", "w1");
  auto w2 = worker("w2", "w2", "10.231.2.1", "w2");
  auto stranger = worker("w2", "stranger", "10.231.2.1", "stranger");

  // Jobs of a second or so (a random policy walks about 19,000 steps an episode), so the cut
  // finds w1 mid-job.
  const std::string spec =
      WriteFile(dir, "hosts.yaml",
                "name: hosts\nalgorithm: qlearning\nepisodes: 2000\nseeds: [1, 2, 3]\n"
                "parameters:\n  policy: random\n  alpha: [0.1, 0.5]\n");
  const CommandResult submit = RunCommand(
      kIp, hosts.In("c", {"submit", spec, "--coordinator", "tcp://127.0.0.1:5555",
                          "--curve-server-key", path("coordinator.pub"), "--curve-key",
                          path("client.key")}));
  ASSERT_EQ(submit.exit_code, 0) << submit.err << coordinator.err();
  ASSERT_EQ(submit.out, "1\n");

  bool cut = false;
  for (int i = 0; i < 600 && !cut; ++i) {
    if (RunningOn(db, "w1")) cut = hosts.Cut("mc1", "w1");
    if (!cut) std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(cut) << "w1 never ran a job:\n" << w1->err() << coordinator.err();
  const auto cut_at = std::chrono::steady_clock::now();

  // Its jobs go to w2 once its heartbeats stop; the sweep ends equal to mcsweep train, each
  // episode exactly once.
  ASSERT_TRUE(test::WaitUntilFinished(db, 1, 120s)) << coordinator.err() << w2->err();
  test::ExpectJobsEqualTrain(db, 1, 6, 2000);
  auto store = ResultsReader::Open(db);
  const std::vector<JobResult> jobs = *(*store)->Results(1);
  int retried = 0;
  for (const JobResult& j : jobs) {
    EXPECT_NE(j.worker, "stranger");
    if (j.attempts > 1) ++retried;
  }
  EXPECT_GE(retried, 1) << "the job cut off on w1 ran again elsewhere";
  EXPECT_NE(coordinator.err().find("worker w1 missed"), std::string::npos) << coordinator.err();
  EXPECT_NE(coordinator.err().find("refused a peer"), std::string::npos) << coordinator.err();
  EXPECT_EQ(stranger->err().find("registered"), std::string::npos) << stranger->err();
  EXPECT_TRUE(stranger->running()) << "an unknown key is ignored, not a crash";

  // The link down for 32 s in all (TCP retransmits about 25 s and 51 s after the cut), then back:
  // w1 notices the dead connection by ZeroMQ's heartbeats, reconnects, and is registered again
  // within 10 s.
  const auto joins = [&] {
    const std::string err = coordinator.err();
    int n = 0;
    for (size_t at = err.find("worker w1 joined"); at != std::string::npos;
         at = err.find("worker w1 joined", at + 1)) {
      ++n;
    }
    return n;
  };
  ASSERT_EQ(joins(), 1) << coordinator.err();
  std::this_thread::sleep_until(cut_at + 32s);
  ASSERT_TRUE(hosts.Heal("mc1", "w1"));
  const auto healed_at = std::chrono::steady_clock::now();
  for (int i = 0; i < 300 && joins() < 2; ++i) std::this_thread::sleep_for(50ms);
  const double rejoined =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - healed_at).count();
  std::printf("w1 registered again %.1f s after its link came back (down %.0f s)\n", rejoined,
              std::chrono::duration<double>(healed_at - cut_at).count());
  EXPECT_EQ(joins(), 2) << coordinator.err() << w1->err();
  EXPECT_LT(rejoined, 10.0);
}

}  // namespace
}  // namespace mcsweep
