// deploy/slurm/workers.sbatch on a real Slurm cluster: one node, made by the test from Debian's
// slurm-wlm and munge, its configuration and state in a temporary directory named by SLURM_CONF
// (munged, slurmctld and slurmd started here in the foreground, stopped by PID at the end). The
// job's workers run a sweep against a coordinator on loopback and leave when it is done, so the
// job ends by itself; every job equals `mcsweep train`. Skipped, saying so, without the daemons
// or root.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::CommandResult;
using test::Process;
using test::RunCommand;
using test::TempDir;

bool Installed(const char* path) { return std::filesystem::exists(path); }

// Stops a daemon: SIGTERM, then SIGKILL if it lingers.
void Stop(Process& p) {
  if (!p.running()) return;
  p.Signal(SIGTERM);
  if (p.Wait(10s) == -1 && p.running()) p.Signal(SIGKILL);
  p.Wait(10s);
}

TEST(SlurmTest, WorkersSbatchRunsASweepAndTheJobEndsWhenTheSweepDoes) {
  for (const char* daemon : {"/usr/sbin/munged", "/usr/sbin/slurmctld", "/usr/sbin/slurmd",
                             "/usr/bin/sbatch", "/usr/bin/squeue", "/usr/bin/sinfo"}) {
    if (!Installed(daemon)) GTEST_SKIP() << daemon << " is not installed; Slurm not tested here";
  }
  if (geteuid() != 0) GTEST_SKIP() << "the test cluster's daemons run as root; not tested here";
  TempDir dir;
  const auto path = [&](const std::string& name) { return (dir.path() / name).string(); };
  std::filesystem::create_directories(path("state"));
  std::filesystem::create_directories(path("spool"));

  // munge: a key of our own and a socket in the directory.
  {
    std::ofstream key(path("munge.key"), std::ios::binary);
    for (int i = 0; i < 1024; ++i) key.put(static_cast<char>((i * 2654435761u) >> 24));
  }
  std::filesystem::permissions(path("munge.key"), std::filesystem::perms::owner_read);
  Process munged("/usr/sbin/munged",
                 {"--foreground", "--force", "--socket=" + path("munge.sock"),
                  "--key-file=" + path("munge.key"), "--log-file=" + path("munged.log"),
                  "--pid-file=" + path("munged.pid"), "--seed-file=" + path("munged.seed")},
                 path("munged.out"), path("munged.err"));
  for (int i = 0; i < 100 && !std::filesystem::exists(path("munge.sock")); ++i) {
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(std::filesystem::exists(path("munge.sock"))) << test::ReadFile(path("munged.err"));

  // The node as slurmd sees it, so its registration matches.
  const CommandResult node = RunCommand("/usr/sbin/slurmd", {"-C"}, 20s);
  ASSERT_EQ(node.exit_code, 0) << node.err;
  const std::string node_line = node.out.substr(0, node.out.find('\n'));
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  const std::string short_host = std::string(host).substr(0, std::string(host).find('.'));
  const int ctld_port = test::FreeLoopbackPort(), slurmd_port = test::FreeLoopbackPort();
  ASSERT_GT(ctld_port, 0);
  std::ofstream(path("slurm.conf"))
      << "ClusterName=mcsweeptest\nSlurmctldHost=" << short_host << "\nSlurmUser=root\n"
      << "SlurmdUser=root\nSlurmctldPort=" << ctld_port << "\nSlurmdPort=" << slurmd_port
      << "\nAuthType=auth/munge\nAuthInfo=socket=" << path("munge.sock")
      << "\nCredType=cred/munge\nStateSaveLocation=" << path("state")
      << "\nSlurmdSpoolDir=" << path("spool") << "\nSlurmctldPidFile=" << path("slurmctld.pid")
      << "\nSlurmdPidFile=" << path("slurmd.pid") << "\nSlurmctldLogFile=" << path("slurmctld.log")
      << "\nSlurmdLogFile=" << path("slurmd.log")
      << "\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSchedulerType=sched/builtin\n"
         "SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nReturnToService=2\n"
         "MpiDefault=none\nJobAcctGatherType=jobacct_gather/none\n"
         "AccountingStorageType=accounting_storage/none\n"
      << node_line << "\nPartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n";
  setenv("SLURM_CONF", path("slurm.conf").c_str(), 1);  // for the daemons and the commands
  Process slurmctld("/usr/sbin/slurmctld", {"-D", "-i"}, path("ctld.out"), path("ctld.err"));
  Process slurmd("/usr/sbin/slurmd", {"-D"}, path("slurmd.out"), path("slurmd.err"));
  const auto started = std::chrono::steady_clock::now();
  bool idle = false;
  for (int i = 0; i < 120 && !idle; ++i) {
    idle = RunCommand("/usr/bin/sinfo", {"-h", "-o", "%T"}, 10s).out.find("idle") !=
           std::string::npos;
    if (!idle) std::this_thread::sleep_for(250ms);
  }
  ASSERT_TRUE(idle) << test::ReadFile(path("slurmctld.log")) << test::ReadFile(path("slurmd.log"));
  RecordProperty("cluster_up_seconds",
                 std::to_string(std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                                              started)
                                    .count()));

  // A coordinator on loopback and a sweep for the job's workers.
  const std::string db = path("results.db");
  Process coordinator(MCSWEEP_BINARY,
                      {"coordinator", "--db", db, "--bind", "tcp://127.0.0.1:*", "--heartbeat-ms",
                       "200"},
                      path("c.out"), path("c.err"));
  const std::string endpoint = coordinator.WaitForLine("listening on ", 10s);
  ASSERT_FALSE(endpoint.empty()) << coordinator.err();
  const std::string spec = test::WriteFile(dir, "grid.yaml", test::kSmallGrid);
  ASSERT_EQ(test::RunMcsweep({"submit", spec, "--coordinator", endpoint}).exit_code, 0);
  // A program's job that asks 2 CPUs: the worker offers the node's (SLURM_CPUS_ON_NODE), and
  // pins it to two cores of its own.
  const std::string pinned = test::WriteFile(dir, "pinned.yaml",
                                             "name: pinned\nalgorithm: program\nprogram: rec\n"
                                             "episodes: 3\nresources: {cpus: 2}\n"
                                             "parameters:\n  x: 1\n");
  ASSERT_EQ(test::RunMcsweep({"submit", pinned, "--coordinator", endpoint}).exit_code, 0);
  std::filesystem::create_directories(path("logs"));
  const std::string recorder = std::string("rec=sh ") + MCSWEEP_SOURCE_DIR +
                               "/tests/e2e/record_resources.sh " + path("logs");

  const CommandResult sbatch = RunCommand(
      "/usr/bin/sbatch",
      {"--parsable", "--nodes=1", "--output=" + path("job.out"),
       std::string("--export=ALL,MCSWEEP=") + MCSWEEP_BINARY + ",MCSWEEP_EXIT_WHEN_IDLE=2",
       std::string(MCSWEEP_SOURCE_DIR) + "/deploy/slurm/workers.sbatch", endpoint,
       "--heartbeat-ms", "200", "--program", recorder},
      20s);
  ASSERT_EQ(sbatch.exit_code, 0) << sbatch.err;
  const std::string job = sbatch.out.substr(0, sbatch.out.find_first_of(";\n"));
  ASSERT_FALSE(job.empty());
  // The job leaves the queue by itself once its workers have had nothing to do for 2 s.
  bool ended = false;
  for (int i = 0; i < 240 && !ended; ++i) {
    ended = RunCommand("/usr/bin/squeue", {"-h", "-j", job}, 10s).out.find(job) ==
            std::string::npos;
    if (!ended) std::this_thread::sleep_for(250ms);
  }
  EXPECT_TRUE(ended) << "job " << job << " still queued or running:\n"
                     << test::ReadFile(path("job.out"));
  EXPECT_NE(test::ReadFile(path("job.out")).find("(--exit-when-idle): leaving"),
            std::string::npos)
      << test::ReadFile(path("job.out"));
  ASSERT_TRUE(test::WaitUntilFinished(db, 1, 10s)) << coordinator.err();
  test::ExpectJobsEqualTrain(db, 1, 6, 150);
  ASSERT_TRUE(test::WaitUntilFinished(db, 2, 10s)) << coordinator.err();
  const std::string record = test::ReadFile(path("logs") + "/job-7.txt");
  EXPECT_NE(record.find("mcsweep_cpus 2\n"), std::string::npos) << record;
  EXPECT_NE(record.find("\"cpus\":2"), std::string::npos) << record;
  // Its affinity: exactly two cores, those its job line names.
  const size_t at = record.find("cores ");
  ASSERT_NE(at, std::string::npos) << record;
  const std::string cores = record.substr(at + 6, record.find('\n', at) - at - 6);
  EXPECT_TRUE(cores == "0-1" || cores == "0,1") << cores;
  EXPECT_NE(test::ReadFile(path("job.out")).find("trainer threads on cores"), std::string::npos)
      << test::ReadFile(path("job.out"));

  Stop(coordinator);
  Stop(slurmd);
  Stop(slurmctld);
  Stop(munged);
}

}  // namespace
}  // namespace mcsweep
