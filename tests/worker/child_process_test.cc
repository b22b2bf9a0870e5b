#include "worker/child_process.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>

#include "tests/testutil.h"

namespace mcsweep {
namespace {

using test::TempDir;

std::unique_ptr<ChildProcess> Start(const std::string& command, const TempDir& dir,
                                    ChildLimits limits = {}) {
  auto child = ChildProcess::Start(command, dir.path().string(), limits);
  EXPECT_TRUE(child.ok()) << child.status().message();
  return child.ok() ? std::move(child).value() : nullptr;
}

std::string Line(ChildProcess& c, double timeout = 10) {
  auto line = c.ReadLine(timeout);
  EXPECT_TRUE(line.ok()) << line.status().message();
  return line.ok() && line->has_value() ? **line : "<none>";
}

TEST(ChildProcessTest, ItsLinesInOrderThenTheEndAndItsExitCode) {
  TempDir dir;
  auto c = Start("printf 'a\\nb\\nlast'; exit 3", dir);
  EXPECT_EQ(Line(*c), "a");
  EXPECT_EQ(Line(*c), "b");
  EXPECT_EQ(Line(*c), "last");  // a last line without its newline is still a line
  auto end = c->ReadLine(10);
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(end->has_value());
  EXPECT_EQ(c->Wait(10), 3);
}

TEST(ChildProcessTest, ReadsWhatItIsSentAndRunsInItsWorkingDirectory) {
  TempDir dir;
  auto c = Start("read x; echo \"got $x\"; pwd", dir);
  ASSERT_TRUE(c->WriteLine("{\"job_id\": 7}").ok());
  EXPECT_EQ(Line(*c), "got {\"job_id\": 7}");
  EXPECT_EQ(Line(*c), dir.path().string());
  EXPECT_EQ(c->Wait(10), 0);
  // It exited: writing to it fails that write, not this process (no SIGPIPE).
  EXPECT_FALSE(c->WriteLine("more").ok());
}

TEST(ChildProcessTest, SilenceIsATimeoutAndKillEndsIt) {
  TempDir dir;
  auto c = Start("sleep 60", dir);
  auto line = c->ReadLine(0.2);
  ASSERT_FALSE(line.ok());
  EXPECT_EQ(line.status().code(), Status::Code::kUnavailable);
  EXPECT_FALSE(c->Wait(0).has_value());  // still running
  c->Kill();
  EXPECT_EQ(c->Wait(0), 128 + SIGKILL);
}

TEST(ChildProcessTest, ALineOverTheLimitFailsWithoutReadingTheRestOfIt) {
  TempDir dir;
  ChildLimits limits;
  limits.max_line_bytes = 1000;
  // 100 MB with no newline: the read stops just past the limit.
  auto c = Start("head -c 100000000 /dev/zero | tr '\\0' x", dir, limits);
  auto line = c->ReadLine(10);
  ASSERT_FALSE(line.ok());
  EXPECT_EQ(line.status().code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(line.status().message(), "a line of its output is over 1000 bytes");
}

// Whether `pid` is gone (or a zombie no one reaped: it runs nothing).
bool Gone(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  std::getline(stat, text);
  if (text.empty()) return true;
  const size_t close = text.rfind(')');
  return close != std::string::npos && close + 2 < text.size() && text[close + 2] == 'Z';
}

TEST(ChildProcessTest, KillEndsWhatItStartedToo) {
  TempDir dir;
  auto c = Start("sleep 300 & echo $!; wait", dir);
  const pid_t grandchild = static_cast<pid_t>(std::stol(Line(*c)));
  EXPECT_FALSE(Gone(grandchild));
  c->Kill();
  bool gone = false;
  for (int i = 0; i < 200 && !gone; ++i) {
    gone = Gone(grandchild);
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(gone);
}

TEST(ChildProcessTest, KeepsTheTailOfStderr) {
  TempDir dir;
  ChildLimits limits;
  limits.stderr_tail_bytes = 100;
  auto c = Start("i=0; while [ $i -lt 2000 ]; do echo \"err $i\" >&2; i=$((i+1)); done; echo out",
                 dir, limits);
  EXPECT_EQ(Line(*c), "out");
  EXPECT_EQ(c->Wait(10), 0);
  EXPECT_LE(c->stderr_tail().size(), 100u);
  EXPECT_NE(c->stderr_tail().find("err 1999\n"), std::string::npos) << c->stderr_tail();
}

// A fork bomb stops at the bound, and killing the program ends every process it made. Where
// no pids cgroup can be made (not root, no delegation) nothing bounds it: skipped, not run.
TEST(ChildProcessTest, AForkBombStopsAtItsProcessBoundAndIsEndedWhole) {
  if (!CanBoundProcesses()) GTEST_SKIP() << "no pids cgroup can be made here";
  TempDir dir;
  ChildLimits limits;
  limits.max_processes = 16;
  auto c = Start("echo started; b() { b | b & }; b", dir, limits);
  EXPECT_EQ(Line(*c), "started");
  int64_t most = 0;
  for (int i = 0; i < 50; ++i) {  // half a second of the bomb
    most = std::max(most, c->processes());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GT(most, 1);
  EXPECT_LE(most, 16);
  c->Kill();
  EXPECT_EQ(c->processes(), -1);  // its cgroup is gone, and so is everything in it
  // A bound that holds is also no bound on what a program may do within it.
  auto ok = Start("sh -c 'echo inner'", dir, limits);
  EXPECT_EQ(Line(*ok), "inner");
  EXPECT_EQ(ok->Wait(10), 0);
}

}  // namespace
}  // namespace mcsweep
