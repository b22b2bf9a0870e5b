// What a user's program may do and the service's promises still hold, with real processes: a
// coordinator, a worker and the hostile program (tests/e2e/hostile_program.py) on loopback. Its
// texts reach the database as UTF-8 cut between characters; its checkpoint is opened once, never
// through a link, never waiting on a FIFO; its failures are its job's, never its worker's; and
// SIGTERM ends the worker and its programs whatever they do.
#include <gtest/gtest.h>
#include <signal.h>

#include <map>

#include "common/params.h"
#include "common/text.h"
#include "tests/e2e/e2e_util.h"
#include "tests/e2e/program_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::WriteFile;
using namespace test::programs;

class ProgramBreachTest : public test::E2eTest {
 protected:
  // The sweep `name` of the hostile program over `modes`, submitted to the coordinator at
  // endpoint_.
  void Submit(const std::string& name, const std::string& modes, const std::string& extra = "") {
    const std::string spec =
        WriteFile(dir_, name + ".yaml",
                  "name: " + name + "\nalgorithm: program\nprogram: hostile\nepisodes: 20\n" +
                      "timeout: 20\n" + extra + "parameters:\n  mode: [" + modes + "]\n");
    ASSERT_EQ(test::RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  }
  // Each job of `sweep` by its mode.
  std::map<std::string, Stored> ByMode(const std::string& db, int64_t sweep) {
    std::map<std::string, Stored> out;
    for (auto& [id, s] : ReadSweep(db, sweep)) out[ParamText(s.job.params_json, "mode")] = s;
    return out;
  }
};

TEST_F(ProgramBreachTest, ItsTextsReachTheDatabaseAsUtf8CutBetweenCharacters) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db);
  auto worker = StartWorker("w", {"--program", HostileCommand()});
  Submit("texts", "utf8_stderr, raw_stderr, utf8_metric, utf8_key, utf8_line, ok");
  // Each fails at once with its reason: none waits out a stall, none is resent for ever.
  ASSERT_TRUE(WaitUntilFinished(db, 1, 90s)) << coordinator->err();
  const std::string block = "\xe2\x96\x88";  // U+2588, three bytes
  const std::map<std::string, std::string> expected = {
      {"utf8_stderr", "it exited with code 1 after 0 episodes; its stderr ends: ..." + block},
      {"raw_stderr", "its stderr ends: bad ?? bytes"},
      {"utf8_metric", "line 1: metrics: the name '" + std::string(63, 'a') + "' is not 1 to 64"},
      {"utf8_key", "line 1: unknown key '" + std::string(63, 'b') + "'"},
      {"utf8_line", "line 1: not a JSON object: '" + std::string(60, '?') + "...'"},
  };
  const auto jobs = ByMode(db, 1);
  ASSERT_EQ(jobs.size(), expected.size() + 1);
  EXPECT_EQ(jobs.at("ok").job.status, JobStatus::kDone) << jobs.at("ok").job.error;
  for (const auto& [mode, want] : expected) {
    const JobResult& job = jobs.at(mode).job;
    EXPECT_EQ(job.status, JobStatus::kFailed) << mode;
    EXPECT_EQ(FirstNonUtf8(job.error), std::nullopt) << mode << ": " << job.error;
    EXPECT_NE(job.error.find(want), std::string::npos) << mode << ": " << job.error;
  }
  // The tail keeps the end of stderr.
  EXPECT_NE(jobs.at("utf8_stderr").job.error.find(block + "xy"), std::string::npos);
  EXPECT_EQ(DroppedMessages(), 0);
}

TEST_F(ProgramBreachTest, EmbeddedRunOfAProgramWithACutCharacterEnds) {
  const std::string db = (dir_.path() / "run.db").string();
  const std::string spec = WriteFile(dir_, "run.yaml",
                                     "name: run\nalgorithm: program\nprogram: hostile\n"
                                     "episodes: 5\nparameters:\n  mode: [utf8_stderr, ok]\n");
  const auto run = test::RunMcsweep({"run", spec, "--db", db, "--program", HostileCommand()});
  EXPECT_NE(run.exit_code, -1) << "it ended before its timeout";
  const auto jobs = ByMode(db, 1);
  ASSERT_EQ(jobs.size(), 2u) << run.err;
  EXPECT_EQ(jobs.at("ok").job.status, JobStatus::kDone);
  EXPECT_EQ(jobs.at("utf8_stderr").job.status, JobStatus::kFailed);
  EXPECT_NE(jobs.at("utf8_stderr").job.error.find("xy"), std::string::npos);
  EXPECT_EQ(run.err.find("malformed"), std::string::npos) << run.err;
}

TEST_F(ProgramBreachTest, ACheckpointIsOpenedOnceNeverThroughALinkNorWaitingOnAFifo) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db);
  auto worker = StartWorker("w", {"--program", HostileCommand()});
  Submit("checkpoints", "fifo_checkpoint, link_checkpoint, dir_link_checkpoint, swap_checkpoint");
  ASSERT_TRUE(WaitUntilFinished(db, 1, 90s)) << coordinator->err();
  const std::map<std::string, std::string> expected = {
      {"fifo_checkpoint", "its checkpoint 'ck' is not a regular file"},
      {"link_checkpoint", "its checkpoint 'ck' is not there (or a link, which is not followed)"},
      {"dir_link_checkpoint", "its checkpoint 'sub/ck' is not inside the job's directory"},
      {"swap_checkpoint", "its checkpoint 'ck' is not"},
  };
  const auto jobs = ByMode(db, 1);
  for (const auto& [mode, want] : expected) {
    const JobResult& job = jobs.at(mode).job;
    EXPECT_EQ(job.status, JobStatus::kFailed) << mode;
    EXPECT_NE(job.error.find(want), std::string::npos) << mode << ": " << job.error;
    // A breach of the protocol: the same on every attempt, so there is no second.
    EXPECT_EQ(job.attempts, 1) << mode;
  }
  // Whatever the swap showed the worker, nothing from outside the job's directory was kept.
  EXPECT_EQ(RunSql(db, "SELECT count(*) FROM checkpoints WHERE instr(data, 'SECRET') > 0"), "0");
  EXPECT_TRUE(worker->running());
}

TEST_F(ProgramBreachTest, SigtermEndsTheWorkerAndAProgramThatIgnoresIt) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db);
  const std::string tag = "stubborn-test-" + std::to_string(getpid());
  auto worker = StartWorker("w", {"--program", HostileCommand(tag)});
  Submit("stubborn", "stubborn");
  bool running = false;
  for (int i = 0; i < 600 && !running; ++i) {
    std::this_thread::sleep_for(50ms);
    running = RunSql(db, "SELECT count(*) FROM episodes") == "1";
  }
  ASSERT_TRUE(running) << worker->err();
  worker->Signal(SIGTERM);
  EXPECT_EQ(worker->Wait(10s), 0) << worker->err();
  const auto left = test::RunCommand("/usr/bin/pgrep", {"-f", "^/usr/bin/python3 .*" + tag});
  EXPECT_EQ(left.out, "");
}

TEST_F(ProgramBreachTest, AProgramsFailuresAreItsJobsAndNeverSetItsWorkerAside) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db);  // 3 attempts a job, 3 failures in a row set aside
  auto worker = StartWorker("w", {"--program", HostileCommand()});
  Submit("garbage", "garbage");  // a breach: fails at once
  Submit("exit1", "exit1");      // its own failure: its 3 attempts
  Submit("breaches", "out_of_order, utf8_line");
  Submit("good", "ok", "seeds: [1, 2, 3, 4]\n");
  for (int64_t sweep = 1; sweep <= 4; ++sweep) {
    ASSERT_TRUE(WaitUntilFinished(db, sweep, 120s)) << "sweep " << sweep << coordinator->err();
  }
  EXPECT_EQ(ByMode(db, 1).at("garbage").job.attempts, 1);
  EXPECT_EQ(ByMode(db, 2).at("exit1").job.attempts, 3);
  EXPECT_EQ(ByMode(db, 2).at("exit1").job.status, JobStatus::kFailed);
  for (const auto& [id, s] : ReadSweep(db, 4)) EXPECT_EQ(s.job.status, JobStatus::kDone);
  EXPECT_EQ(coordinator->err().find("sending it no more work"), std::string::npos)
      << coordinator->err();
}

TEST_F(ProgramBreachTest, AWorkerThatCannotStartItsProgramIsSetAside) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db);
  // The shell finds no such command: exit 127 before a line, the worker's own doing.
  auto worker = StartWorker("w", {"--program", "hostile=/nonexistent/hostile-program"});
  Submit("missing", "ok", "seeds: [1, 2, 3, 4]\n");
  bool set_aside = false;
  for (int i = 0; i < 600 && !set_aside; ++i) {
    std::this_thread::sleep_for(50ms);
    set_aside = coordinator->err().find("3 jobs in a row failed; sending it no more work") !=
                std::string::npos;
  }
  EXPECT_TRUE(set_aside) << coordinator->err();
}

}  // namespace
}  // namespace mcsweep
