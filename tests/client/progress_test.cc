// The progress bar: laid out for the terminal's width, and, through a real pseudo-terminal 80
// columns wide, `mcsweep run` redrawing it in place.
#include "client/progress.h"

#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <string>
#include <vector>

#include "common/text.h"
#include "tests/testutil.h"

namespace mcsweep {
namespace {

std::vector<ProgressField> ManyFields() {
  return {{"12/15 jobs done", 1}, {"2 running", 3},      {"0 failed", 4},
          {"2.3k episodes/s", 2}, {"ETA 10 s", 0}};
}

TEST(ProgressLayoutTest, AWideTerminalGetsTheFullBarAndEveryField) {
  const std::string line = LayoutProgress(200, 450, 1000, "episodes", ManyFields());
  EXPECT_EQ(line,
            "[#############.................] 45% 450/1000 episodes | 12/15 jobs done, 2 running, "
            "0 failed, 2.3k episodes/s, ETA 10 s");
}

TEST(ProgressLayoutTest, NeverReachesTheLastColumnAndKeepsTheMostImportantFields) {
  for (int width = 1; width <= 160; ++width) {
    const std::string line = LayoutProgress(width, 51234, 75000, "episodes", ManyFields());
    ASSERT_LE(static_cast<int>(line.size()), std::max(width - 1, 1)) << width << ": " << line;
    if (width >= 60) {
      EXPECT_NE(line.find("ETA 10 s"), std::string::npos) << width << ": " << line;
    }
  }
  // 80 columns: a bar of 20 and the count stay, the least important fields go first, in order.
  const std::string eighty = LayoutProgress(80, 51234, 75000, "episodes", ManyFields());
  EXPECT_EQ(eighty.rfind("[#############.......] ", 0), 0u) << eighty;
  EXPECT_NE(eighty.find("68% 51234/75000 episodes | 12/15 jobs done, "), std::string::npos)
      << eighty;
  EXPECT_EQ(eighty.find("0 failed"), std::string::npos) << eighty;
  EXPECT_NE(eighty.find("ETA 10 s"), std::string::npos) << eighty;
  // Too narrow for any bar: the count alone.
  EXPECT_EQ(LayoutProgress(21, 51234, 75000, "episodes", ManyFields()), "51234/75000 episodes");
  EXPECT_EQ(LayoutProgress(20, 51234, 75000, "episodes", ManyFields()), "51234/75000");
  EXPECT_EQ(LayoutProgress(6, 51234, 75000, "episodes", ManyFields()), "51234");
}

TEST(ProgressLayoutTest, TheEtaGoesWhenNothingIsLeftToRun) {
  SweepCounts c;
  c.done = 2;
  c.cancelled = 3;
  c.episodes_stored = 400;
  c.episodes_total = 400;
  const std::string line = ProgressLine(c, 250);
  EXPECT_EQ(line, "2/5 jobs done, 0 running, 3 cancelled, 0 failed, 400/400 episodes, "
                  "250 episodes/s");
  // Cancelled while a job still runs: it is stopping, not due in so many seconds.
  c.running = 1;
  c.episodes_total = 450;
  EXPECT_EQ(ProgressLine(c, 250), "2/6 jobs done, 1 running, 3 cancelled, 0 failed, 400/450 "
                                  "episodes, 250 episodes/s, stopping");
  c.running = 0;
  c.queued = 1;
  c.cancelled = 0;
  c.episodes_total = 600;
  // The ETA is the coordinator's, from environment steps (common/eta.h), not episodes left over
  // episodes per second (which would say 2 s here); unknown until it can be estimated.
  EXPECT_NE(ProgressLine(c, 100).find("ETA unknown"), std::string::npos);
  c.eta_seconds = 7.4;
  EXPECT_NE(ProgressLine(c, 100).find("ETA 7 s"), std::string::npos);
  c.eta_seconds = 600;
  EXPECT_NE(ProgressLine(c, 100).find("ETA 10 min"), std::string::npos);
}

// Everything `args` writes to a pseudo-terminal `columns` wide, until it exits (bounded).
std::string RunOnTerminal(const std::vector<std::string>& args, int columns, int* exit_code) {
  std::vector<std::string> storage{MCSWEEP_BINARY};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  winsize size{};
  size.ws_col = static_cast<unsigned short>(columns);
  size.ws_row = 24;
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, &size);
  if (pid == 0) {
    unsetenv("COLUMNS");  // the terminal's own size, not the test runner's
    execv(MCSWEEP_BINARY, argv.data());
    _exit(127);
  }
  std::string out;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{master, POLLIN, 0};
    if (poll(&p, 1, 100) <= 0) continue;
    char buf[4096];
    const ssize_t n = read(master, buf, sizeof buf);
    if (n <= 0) break;  // EIO: the child closed the terminal
    out.append(buf, static_cast<size_t>(n));
  }
  if (std::chrono::steady_clock::now() >= deadline) kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  close(master);
  return out;
}

TEST(ProgressTerminalTest, RunRedrawsOneLineInPlaceOnAnEightyColumnTerminal) {
  test::TempDir dir;
  const auto spec = dir.path() / "s.yaml";
  // Long enough on one thread for several redraws (a tenth of a second apart).
  std::ofstream(spec) << "name: pty\nalgorithm: qlearning\nepisodes: 20000\n"
                         "seeds: [1]\nparameters:\n  alpha: [0.1, 0.2, 0.3]\n"
                         "  gamma: [0.99123456789, 0.95]\n";
  int code = -1;
  const std::string out = RunOnTerminal(
      {"run", spec.string(), "--db", (dir.path() / "s.db").string(), "--threads", "1"}, 80, &code);
  ASSERT_EQ(code, 0) << out;
  // The terminal turns each '\n' into "\r\n"; a redraw is a '\r' not followed by '\n'.
  std::vector<std::string> lines;
  for (const std::string& line : test::Lines(out)) {
    lines.push_back(line.empty() || line.back() != '\r' ? line : line.substr(0, line.size() - 1));
  }
  int bar_lines = 0;
  size_t redraws = 0;
  bool eta = false;
  for (const std::string& line : lines) {
    const size_t draws = test::Count(line, "episodes |");
    if (draws == 0) continue;
    ++bar_lines;
    redraws += draws;
    for (std::string part : Split(line, '\r')) {
      for (size_t at; (at = part.find("\x1b[K")) != std::string::npos;) part.erase(at, 3);
      EXPECT_LE(part.size(), 79u) << "wider than the terminal: " << part;
      // An ETA from environment steps, a number once the coordinator has seen enough.
      if (const size_t at = part.find("ETA "); at != std::string::npos && at + 4 < part.size()) {
        eta = eta || (part[at + 4] >= '0' && part[at + 4] <= '9');
      }
    }
  }
  EXPECT_EQ(bar_lines, 1) << "every redraw on the same line:\n" << out;
  EXPECT_GE(redraws, 3u) << out;
  EXPECT_TRUE(eta) << out;
  EXPECT_NE(out.find("6 jobs on 1 thread, database"), std::string::npos) << out;
  // The summary after the bar, on lines of its own; the table's long reals short, in as few
  // digits as keep them apart.
  EXPECT_NE(out.find("sweep 1: 6 jobs done"), std::string::npos) << out;
  EXPECT_NE(out.find("  0.9912  "), std::string::npos) << out;
  EXPECT_EQ(out.find("0.99123456789"), std::string::npos) << out;
}

}  // namespace
}  // namespace mcsweep
