#include "worker/program_run.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/testutil.h"

namespace mcsweep {
namespace {

using test::TempDir;

// A shell program that reads its job line, then prints episodes FROM to TO - 1 (reward -i,
// 10 steps), then runs `after`.
std::string Episodes(int from, int to, const std::string& after = "") {
  return "read job; i=" + std::to_string(from) + "; while [ $i -lt " + std::to_string(to) +
         " ]; do echo \"{\\\"episode\\\": $i, \\\"reward\\\": -$i, \\\"steps\\\": 10, "
         "\\\"metrics\\\": {\\\"loss\\\": 0.5}}\"; i=$((i+1)); done; " +
         after;
}

struct Outcome {
  ProgramRunResult result;
  std::vector<ProgramEpisode> episodes;
  std::vector<ProgramCheckpoint> checkpoints;
};

// The run's clock moves at each reading (test::SteppingClock), and the run reads it at least
// every 0.1 s of real time: a silence of 10 such seconds with a step of 1 is 10 readings. The
// default step, a millisecond, keeps a whole program's output inside one second of the rate limit.
using test::SteppingClock;

Outcome RunIt(const std::string& program, const TempDir& dir, int64_t episodes = 5,
              std::function<void(ProgramRunOptions&)> tune = nullptr) {
  ProgramRunOptions o;
  o.command = program;
  o.working_dir = dir.path().string();
  o.job.job_id = 1;
  o.job.episodes = episodes;
  o.job.params_json = "{}";
  o.job.checkpoint_dir = dir.path().string();
  o.timeout_seconds = 10;
  o.exit_grace_seconds = 0.5;
  o.clock = SteppingClock(0.001);
  if (tune) tune(o);
  Outcome out;
  out.result = RunProgram(
      o,
      [&](const ProgramEpisode& e) {
        out.episodes.push_back(e);
        return true;
      },
      [&](const ProgramCheckpoint& c) {
        out.checkpoints.push_back(c);
        return Status::Ok();
      });
  return out;
}

TEST(ProgramRunTest, AProgramThatKeepsToTheContractRunsToItsEnd) {
  TempDir dir;
  const Outcome o = RunIt(Episodes(0, 5,
                                   "printf x > ck.bin; echo '{\"checkpoint\": \"ck.bin\", "
                                   "\"episode\": 4}'; echo done >&2"),
                          dir);
  ASSERT_TRUE(o.result.status.ok()) << o.result.status.message();
  EXPECT_EQ(o.result.episodes, 5);
  ASSERT_EQ(o.episodes.size(), 5u);
  EXPECT_EQ(o.episodes[3].reward, -3);
  EXPECT_EQ(o.episodes[3].metrics.at(0).first, "loss");
  ASSERT_EQ(o.checkpoints.size(), 1u);
  EXPECT_EQ(o.checkpoints[0].path, (dir.path() / "ck.bin").string());
  EXPECT_EQ(o.result.stderr_tail, "done\n");
}

// A program that lingers after its last episode has its exit grace, even when the sweep's
// timeout is shorter: it is ended there with its episodes, not failed as silent.
TEST(ProgramRunTest, OneThatLingersAfterItsLastEpisodeHasItsGraceWhateverTheTimeout) {
  TempDir dir;
  const Outcome o = RunIt(Episodes(0, 5, "sleep 60"), dir, 5, [](ProgramRunOptions& r) {
    r.timeout_seconds = 2;
    r.exit_grace_seconds = 10;
    r.clock = SteppingClock(0.5);
  });
  EXPECT_TRUE(o.result.status.ok()) << o.result.status.message();
  EXPECT_EQ(o.result.episodes, 5);
}

TEST(ProgramRunTest, ItIsToldItsJobAndItsRung) {
  TempDir dir;
  // It writes what it was told where the test can read it, and stops at the rung it was given.
  const Outcome o =
      RunIt("read job; read control; echo \"$job\" > job.txt; echo \"$control\" > control.txt; " +
                Episodes(0, 3, "").substr(std::string("read job; ").size()),
            dir, 10, [](ProgramRunOptions& r) {
              r.stop_after = 3;
              r.job.seed = 42;
            });
  ASSERT_TRUE(o.result.status.ok()) << o.result.status.message();
  EXPECT_EQ(o.result.episodes, 3);
  std::string job, control;
  std::getline(std::ifstream(dir.path() / "job.txt"), job);
  std::getline(std::ifstream(dir.path() / "control.txt"), control);
  EXPECT_NE(job.find("\"seed\":42"), std::string::npos) << job;
  EXPECT_NE(job.find("\"episodes\":10"), std::string::npos) << job;
  EXPECT_EQ(control, "{\"stop_after\": 3}");
}

// One that ignores its rung is ended once the rung's episodes are in: not failed, and nothing
// past the rung is taken.
TEST(ProgramRunTest, OneThatIgnoresItsRungIsEndedThere) {
  TempDir dir;
  const Outcome o = RunIt(Episodes(0, 50, "sleep 60"), dir, 50, [](ProgramRunOptions& r) {
    r.stop_after = 3;
    r.clock = SteppingClock(0.1);  // its half-second grace: five readings
  });
  ASSERT_TRUE(o.result.status.ok()) << o.result.status.message();
  EXPECT_EQ(o.result.episodes, 3);
  EXPECT_EQ(o.episodes.size(), 3u);
}

TEST(ProgramRunTest, EveryBreachFailsTheRunWithItsReasonAndWhoseItIs) {
  struct Case {
    std::string program;
    std::string reason;
    RunFault fault;
    std::function<void(ProgramRunOptions&)> tune = nullptr;
  };
  const RunFault kProgram = RunFault::kProgram, kContract = RunFault::kContract;
  const std::vector<Case> cases = {
      {"echo 'it broke' >&2; exit 1", "it exited with code 1 after 0 episodes", kProgram},
      {"/nonexistent/program", "it exited with code 127 after 0 episodes", RunFault::kCannotStart},
      {"read job; echo hello", "line 1: not a JSON object: 'hello'", kContract},
      {Episodes(0, 1, "echo '{\"episode\": 2, \"reward\": 0, \"steps\": 1}'"),
       "line 2: episode 2 out of order (expected 1)", kContract},
      {Episodes(0, 2, "exit 0"), "it exited after 2 of its 5 episodes", kContract},
      {"read job; sleep 60", "no output for 10 s (the sweep's timeout)", kProgram,
       [](ProgramRunOptions& r) { r.clock = SteppingClock(1); }},
      {Episodes(0, 2, "echo '{\"checkpoint\": \"none.bin\", \"episode\": 1}'"),
       "its checkpoint 'none.bin' is not there (or a link, which is not followed)", kContract},
      {Episodes(0, 2, "echo '{\"checkpoint\": \"/etc/passwd\", \"episode\": 1}'"),
       "its checkpoint '/etc/passwd' is not inside the job's directory", kContract},
      {Episodes(0, 2, "mkfifo f; echo '{\"checkpoint\": \"f\", \"episode\": 1}'; sleep 5"),
       "its checkpoint 'f' is not a regular file", kContract},
      {Episodes(0, 2, "ln -s /etc/passwd l; echo '{\"checkpoint\": \"l\", \"episode\": 1}'"),
       "its checkpoint 'l' is not there (or a link, which is not followed)", kContract},
      {Episodes(0, 2, "printf x > c; echo '{\"checkpoint\": \"c\", \"episode\": 0}'"),
       "line 3: a checkpoint after episode 0, but 2 episodes came", kContract},
      {"read job; head -c 5000 /dev/zero | tr '\\0' x",
       "line 1: a line of its output is over 1000 bytes", kContract,
       [](ProgramRunOptions& r) { r.max_line_bytes = 1000; }},
      {Episodes(0, 5, ""), "it wrote more than 200 bytes in a second", kContract,
       [](ProgramRunOptions& r) { r.max_bytes_per_second = 200; }},
  };
  for (const Case& c : cases) {
    TempDir dir;
    const Outcome o = RunIt(c.program, dir, 5, c.tune);
    ASSERT_FALSE(o.result.status.ok()) << c.program;
    EXPECT_EQ(o.result.status.message(), c.reason) << c.program;
    EXPECT_EQ(o.result.fault, c.fault) << c.program;
  }
  TempDir dir;
  const Outcome broke = RunIt("echo 'it broke' >&2; exit 1", dir);
  EXPECT_EQ(broke.result.stderr_tail, "it broke\n");
}

// A child of the program swaps its checkpoint between a regular file, a FIFO and a link to a
// file outside the job's directory while the program announces it after every episode: the run
// never waits on the FIFO, and every checkpoint it took is one of the program's own files.
TEST(ProgramRunTest, ACheckpointSwappedUnderfootIsReadAsItWasCheckedOrRefused) {
  TempDir dir;
  std::filesystem::create_directories(dir.path() / "job");  // the outside file goes beside it
  const Outcome o =
      RunIt(std::string("/usr/bin/python3 ") + MCSWEEP_SOURCE_DIR + "/tests/e2e/hostile_program.py",
            dir, 200, [&](ProgramRunOptions& r) {
              r.working_dir = (dir.path() / "job").string();
              r.job.params_json = R"({"mode": "swap_checkpoint"})";
            });
  ASSERT_FALSE(o.result.status.ok());
  EXPECT_NE(o.result.status.message().find("its checkpoint 'ck' is not"), std::string::npos)
      << o.result.status.message();
  for (const ProgramCheckpoint& c : o.checkpoints) {
    EXPECT_EQ(c.bytes.rfind("state ", 0), 0u) << c.bytes;
  }
}

// A trainer written in Python with the helper (client/python/mcsweep/trainer.py): stopped at a
// rung with a checkpoint there, then resumed from it on a run of its own, it gives the episodes
// one whole run gives, number for number.
TEST(ProgramRunTest, APythonTrainerWithTheHelperStopsAtItsRungAndResumesExactly) {
  if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  const std::string source = MCSWEEP_SOURCE_DIR;
  const std::string program = "MCSWEEP_PYTHON=" + source + "/client/python /usr/bin/python3 " +
                              source + "/tests/worker/toy_program.py";
  const auto job = [](ProgramRunOptions& r) {
    r.job.seed = 3;
    r.job.params_json = R"({"scale": 0.5})";
  };
  TempDir whole_dir, first_dir, second_dir;
  const Outcome whole = RunIt(program, whole_dir, 10, job);
  ASSERT_TRUE(whole.result.status.ok()) << whole.result.status.message() << "\n"
                                        << whole.result.stderr_tail;
  ASSERT_EQ(whole.episodes.size(), 10u);
  const Outcome first = RunIt(program, first_dir, 10, [&](ProgramRunOptions& r) {
    job(r);
    r.stop_after = 4;
  });
  ASSERT_TRUE(first.result.status.ok()) << first.result.stderr_tail;
  EXPECT_EQ(first.result.episodes, 4);
  ASSERT_TRUE(first.result.checkpoint.has_value());
  EXPECT_EQ(first.result.checkpoint->episode, 3);
  // The checkpoint goes where a resumed job finds it: another directory, as on another worker.
  const std::string moved = (second_dir.path() / "resume.json").string();
  std::filesystem::copy_file(first.result.checkpoint->path, moved);
  const Outcome second = RunIt(program, second_dir, 10, [&](ProgramRunOptions& r) {
    job(r);
    r.first_episode = 4;
    r.job.resume = moved;
  });
  ASSERT_TRUE(second.result.status.ok()) << second.result.stderr_tail;
  EXPECT_EQ(second.result.episodes, 10);
  ASSERT_EQ(second.episodes.size(), 6u);
  for (size_t i = 0; i < 10; ++i) {
    const ProgramEpisode& e = i < 4 ? first.episodes[i] : second.episodes[i - 4];
    EXPECT_EQ(e.episode, whole.episodes[i].episode);
    EXPECT_EQ(e.reward, whole.episodes[i].reward) << i;
    EXPECT_EQ(e.steps, whole.episodes[i].steps);
    ASSERT_EQ(e.metrics.size(), 1u);
    EXPECT_EQ(e.metrics[0].second, whole.episodes[i].metrics[0].second) << i;  // its running total
  }
}

}  // namespace
}  // namespace mcsweep
