// A user's own program swept end to end with real processes (docs/programs.md): a coordinator
// and workers on loopback, the programs those workers' operators declared, and the guarantees
// the built-in trainers have: jobs only on workers that have the program, every episode stored
// once, resume from the program's checkpoint after a worker is killed, and a program that breaks
// the contract failing its own job while the worker goes on.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <fstream>
#include <iterator>
#include <map>

#include "common/database/results_reader.h"
#include "tests/e2e/e2e_util.h"
#include "tests/e2e/program_util.h"
#include "worker/child_process.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::WriteFile;
using namespace test::programs;

class ProgramTest : public test::E2eTest {};

// A file's bytes.
std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The first column of each row of `sql` on the database at `db`, as text.
std::vector<std::string> Column(const std::string& db, const std::string& sql) {
  std::vector<std::string> out;
  sqlite3* s = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db.c_str(), &s, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(s, sql.c_str(), -1, &st, nullptr), SQLITE_OK) << sqlite3_errmsg(s);
  while (st != nullptr && sqlite3_step(st) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(st, 0);
    out.emplace_back(text ? reinterpret_cast<const char*>(text) : "");
  }
  sqlite3_finalize(st);
  sqlite3_close(s);
  return out;
}

TEST_F(ProgramTest, ItsJobsGoOnlyToWorkersThatHaveItAndWaitSaidSoMeanwhile) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db);
  auto plain = StartWorker("plain");  // no program: none of the sweep's jobs may go to it
  ASSERT_TRUE(WaitForWorkers(1, 10s));
  const std::string spec = WriteFile(dir_, "toy.yaml",
                                     "name: toy\nalgorithm: program\nprogram: toy\nepisodes: 40\n"
                                     "seeds: [1, 2]\nparameters:\n  scale: [0.5, 2]\n");
  const auto submitted = test::RunMcsweep({"submit", spec, "--coordinator", endpoint_});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  std::string status;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (status.find("wait for a worker with program 'toy'") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    status = test::RunMcsweep({"status", "--coordinator", endpoint_}).out;
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_NE(status.find("4 queued jobs wait for a worker with program 'toy' (mcsweep worker "
                        "--program toy=COMMAND)"),
            std::string::npos)
      << status;
  auto with = StartWorker("with-toy", {"--program", ToyCommand()});
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s));
  const auto sweep = ReadSweep(db, 1);
  ASSERT_EQ(sweep.size(), 4u);
  for (const auto& [id, s] : sweep) {
    EXPECT_EQ(s.job.status, JobStatus::kDone) << s.job.error;
    EXPECT_EQ(s.job.worker, "with-toy");
    ASSERT_EQ(s.episodes.size(), 40u);
    double total = 0;
    for (size_t i = 0; i < s.episodes.size(); ++i) {
      const EpisodeResult& e = s.episodes[i];
      EXPECT_EQ(e.episode, static_cast<int64_t>(i));
      EXPECT_EQ(e.steps, 10 + static_cast<int64_t>(i));
      // reward = -100 x scale + a draw in [0, 1): the job's own parameter reached the program.
      const double scale = s.job.params_json.find("\"scale\":0.5") != std::string::npos ? 0.5 : 2;
      EXPECT_GE(e.total_reward, -100 * scale);
      EXPECT_LT(e.total_reward, -100 * scale + 1);
      total += e.total_reward;
      ASSERT_EQ(e.metrics.size(), 1u);
      EXPECT_EQ(e.metrics[0].first, "total");
      EXPECT_NEAR(e.metrics[0].second, total, 1e-9);
    }
  }
  // The metrics are in SQL, by name.
  const auto sql = RunSql(db, "SELECT count(*) FROM episode_metrics WHERE name = 'total'");
  EXPECT_EQ(sql, "160");
  // Shown by results, from the coordinator and from the file alike: each metric's mean over the
  // last 100 episodes, a column of its own.
  const auto wire =
      test::RunMcsweep({"results", "1", "--coordinator", endpoint_, "--format", "csv"});
  const auto file = test::RunMcsweep({"results", "1", "--db", db, "--format", "csv"});
  ASSERT_EQ(wire.exit_code, 0) << wire.err;
  EXPECT_NE(wire.out.find(",final_total\n"), std::string::npos) << wire.out;
  EXPECT_EQ(wire.out, file.out);
  // And exported, each metric a column of its own.
  const auto csv = test::RunMcsweep({"export", "1", "--db", db});
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_EQ(csv.out.substr(0, csv.out.find('\n')),
            "job_id,episodes,scale,seed,episode,total_reward,steps,reached_goal,epsilon,seconds,"
            "eval_reward,metric.total");
}

TEST_F(ProgramTest, TheSameSweepGivesTheSameDatabaseWithOneWorkerOrTwo) {
  const std::string spec = WriteFile(dir_, "toy.yaml",
                                     "name: toy\nalgorithm: program\nprogram: toy\nepisodes: 25\n"
                                     "seeds: [1, 2, 3]\nparameters:\n  scale: [0.5, 1, 2]\n");
  std::vector<std::string> digests;
  for (const int threads : {1, 2}) {
    const std::string db = (dir_.path() / fmt::format("r{}.db", threads)).string();
    const auto run = test::RunMcsweep(
        {"run", spec, "--db", db, "--threads", std::to_string(threads), "--program", ToyCommand()});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    digests.push_back(Digest(ReadSweep(db, 1)));
  }
  EXPECT_EQ(digests[0], digests[1]);
  EXPECT_NE(digests[0].find("job 9 "), std::string::npos);
}

// Waits until `sql` on `db` gives at least `n`; false after `timeout`.
bool WaitForSql(const std::string& db, const std::string& sql, int64_t n,
                std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string v = RunSql(db, sql);
    if (!v.empty() && std::stoll(v) >= n) return true;
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

TEST_F(ProgramTest, AKilledWorkersJobResumesFromTheProgramsLastCheckpoint) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db, {"--heartbeat-ms", "200"});
  const std::vector<std::string> fast = {"--program", ToyCommand(),     "--checkpoint-seconds",
                                         "0.3",       "--heartbeat-ms", "200"};
  auto first = StartWorker("first", fast);
  const std::string spec = WriteFile(dir_, "slow.yaml",
                                     "name: slow\nalgorithm: program\nprogram: toy\n"
                                     "episodes: 120\nparameters:\n  scale: 1\n  sleep: 0.03\n");
  ASSERT_EQ(test::RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  // Killed once its program has checkpointed and more episodes are stored after.
  ASSERT_TRUE(WaitForSql(db, "SELECT count(*) FROM checkpoints", 1, 30s));
  ASSERT_TRUE(WaitForSql(db, "SELECT episodes FROM jobs WHERE id = 1", 40, 30s));
  first->Signal(SIGKILL);
  ASSERT_EQ(first->Wait(5000ms), -1);
  auto second = StartWorker("second", fast);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s));
  const auto sweep = ReadSweep(db, 1);
  ASSERT_EQ(sweep.size(), 1u);
  const Stored& job = sweep.begin()->second;
  EXPECT_EQ(job.job.status, JobStatus::kDone) << job.job.error;
  EXPECT_EQ(job.job.worker, "second");
  // Each episode once, in order, and the running total (the program's state) carried on from
  // the checkpoint: had it started again from 0 without its state, the total would restart.
  ASSERT_EQ(job.episodes.size(), 120u);
  double total = 0;
  for (size_t i = 0; i < job.episodes.size(); ++i) {
    EXPECT_EQ(job.episodes[i].episode, static_cast<int64_t>(i));
    total += job.episodes[i].total_reward;
    ASSERT_EQ(job.episodes[i].metrics.size(), 1u);
    EXPECT_NEAR(job.episodes[i].metrics[0].second, total, 1e-6) << i;
  }
  const std::string log = test::ReadFile(dir_.path() / "second.err");
  const size_t at = log.find("job 1: resumed from its checkpoint after episode ");
  ASSERT_NE(at, std::string::npos) << log;
  EXPECT_GT(std::stoll(log.substr(at + 49)), 0) << log;
}

TEST_F(ProgramTest, AProgramThatBreaksTheContractFailsItsOwnJobAndTheWorkerGoesOn) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db, {"--max-attempts", "1"});
  const std::string tag = "hostile-test-" + std::to_string(getpid());
  auto worker = StartWorker("w", {"--program", HostileCommand(tag), "--program-max-processes", "64",
                                  "--program-max-output-mib", "4"});
  const std::string spec = WriteFile(
      dir_, "hostile.yaml",
      "name: hostile\nalgorithm: program\nprogram: hostile\nepisodes: 1000\ntimeout: 2\n"
      "parameters:\n  mode: [garbage, huge_line, flood, silent, fork_bomb, exit1, out_of_order, "
      "ok]\n");
  ASSERT_EQ(test::RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 120s));
  const std::map<std::string, std::string> expected = {
      {"garbage", "line 1: not a JSON object: 'this is not json'"},
      {"huge_line", "line 1: a line of its output is over 1048576 bytes"},
      {"flood", "it wrote more than 4194304 bytes in a second"},
      {"silent", "no output for 2 s (the sweep's timeout)"},
      {"fork_bomb", "no output for 2 s (the sweep's timeout)"},
      {"exit1",
       "it exited with code 1 after 0 episodes; its stderr ends: something went wrong "
       "at the start"},
      {"out_of_order", "line 2: episode 2 out of order (expected 1)"},
  };
  for (const auto& [id, s] : ReadSweep(db, 1)) {
    const std::string mode = ParamText(s.job.params_json, "mode");
    if (mode == "ok") {
      // After every other: the worker lived through them all.
      EXPECT_EQ(s.job.status, JobStatus::kDone) << s.job.error;
      EXPECT_EQ(s.episodes.size(), 1000u);
      continue;
    }
    EXPECT_EQ(s.job.status, JobStatus::kFailed) << mode;
    EXPECT_NE(s.job.error.find(expected.at(mode)), std::string::npos)
        << mode << ": " << s.job.error;
  }
  EXPECT_TRUE(worker->running());
  // Where this machine lets the worker make a pids cgroup, the bomb stopped at the bound (64
  // processes, the program itself and its shell among them): its stderr says how far it got.
  if (CanBoundProcesses()) {
    for (const auto& [id, s] : ReadSweep(db, 1)) {
      if (ParamText(s.job.params_json, "mode") != "fork_bomb") continue;
      const size_t at = s.job.error.rfind("forks: ");
      ASSERT_NE(at, std::string::npos) << s.job.error;
      EXPECT_LT(std::stoll(s.job.error.substr(at + 7)), 64) << s.job.error;
    }
  }
  // Nothing of the fork bomb is left: its whole process group went with its job.
  const auto left = test::RunCommand("/usr/bin/pgrep", {"-f", "^/usr/bin/python3 .*" + tag});
  EXPECT_EQ(left.out, "");
}

TEST_F(ProgramTest, AProgramThatIgnoresItsRungIsEndedThereAndReplaysEquallyWhenPromoted) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db);
  auto worker = StartWorker("w", {"--program", HostileCommand()});
  // The program writes all its 90 episodes whatever its rung, and keeps no checkpoint.
  const std::string spec = WriteFile(
      dir_, "rungs.yaml",
      "name: rungs\nalgorithm: program\nprogram: hostile\nepisodes: 90\nseeds: [1, 2, 3]\n"
      "parameters:\n  mode: [ignores_stop]\nscheduler:\n  type: successive_halving\n"
      "  eta: 3\n  min_episodes: 10\n  per_job: true\n");
  ASSERT_EQ(test::RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s));
  int done = 0;
  for (const auto& [id, s] : ReadSweep(db, 1)) {
    // Stopped at a rung with exactly the rung's episodes, or promoted to the end: a job ran
    // again from 0 after each promotion (no checkpoint) and its stored episodes came again,
    // equal, or it would have failed.
    if (s.job.status == JobStatus::kDone) {
      ++done;
      EXPECT_EQ(s.episodes.size(), 90u);
    } else {
      EXPECT_EQ(s.job.status, JobStatus::kStopped) << s.job.error;
      EXPECT_TRUE(s.episodes.size() == 10 || s.episodes.size() == 30) << s.episodes.size();
    }
    for (size_t i = 0; i < s.episodes.size(); ++i) {
      EXPECT_EQ(s.episodes[i].total_reward, -static_cast<double>(i));
    }
  }
  EXPECT_GE(done, 1);
  EXPECT_NE(test::ReadFile(dir_.path() / "coord1.err").find("no checkpoint to resume from"),
            std::string::npos);
}

// The shipped examples (deploy/examples/), as their files are, through a coordinator and two
// workers: CartPole under successive halving and under TPE, and the shell program; the halving
// sweep's database equals an embedded run's with one trainer.
TEST_F(ProgramTest, TheExamplesRunThroughACoordinatorAndTwoWorkersUnderASchedulerAndTpe) {
  const std::string src = MCSWEEP_SOURCE_DIR;
  const std::string cartpole =
      "cartpole=/usr/bin/python3 " + src + "/deploy/examples/cartpole/cartpole.py";
  const std::string quadratic = "quadratic=sh " + src + "/deploy/examples/shell/noisy_quadratic.sh";
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db);
  auto a = StartWorker("a", {"--program", cartpole, "--program", quadratic});
  auto b = StartWorker("b", {"--program", cartpole, "--program", quadratic});
  for (const char* file :
       {"cartpole/halving.yaml", "cartpole/tpe.yaml", "shell/noisy_quadratic.yaml"}) {
    const auto submitted =
        test::RunMcsweep({"submit", src + "/deploy/examples/" + file, "--coordinator", endpoint_});
    ASSERT_EQ(submitted.exit_code, 0) << file << ": " << submitted.err;
  }
  for (int64_t sweep = 1; sweep <= 3; ++sweep) ASSERT_TRUE(WaitUntilFinished(db, sweep, 180s));
  // Halving: two thirds stopped at each rung, with exactly the rung's episodes.
  int done = 0, stopped = 0;
  for (const auto& [id, s] : ReadSweep(db, 1)) {
    ASSERT_TRUE(s.job.status == JobStatus::kDone || s.job.status == JobStatus::kStopped)
        << s.job.error;
    (s.job.status == JobStatus::kDone ? done : stopped) += 1;
    if (s.job.status == JobStatus::kDone) {
      EXPECT_EQ(s.episodes.size(), 900u);
    }
    for (const EpisodeResult& e : s.episodes) {
      ASSERT_EQ(e.metrics.size(), 2u);  // entropy and grad_norm, by name
      EXPECT_EQ(e.metrics[0].first, "entropy");
      EXPECT_LE(e.steps, 500);
    }
  }
  EXPECT_GT(stopped, done);
  EXPECT_GE(done, 1);
  // TPE: every one of its 16 configurations x 2 seeds proposed and run.
  const auto tpe = ReadSweep(db, 2);
  EXPECT_EQ(tpe.size(), 32u);
  for (const auto& [id, s] : tpe) EXPECT_EQ(s.job.status, JobStatus::kDone) << s.job.error;
  const auto shell = ReadSweep(db, 3);
  EXPECT_EQ(shell.size(), 12u);
  for (const auto& [id, s] : shell) EXPECT_EQ(s.episodes.size(), 50u);
  // The same sweep in one process with one trainer: the same database.
  const std::string one = (dir_.path() / "one.db").string();
  const auto run = test::RunMcsweep({"run", src + "/deploy/examples/cartpole/halving.yaml", "--db",
                                     one, "--threads", "1", "--program", cartpole});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(Digest(ReadSweep(one, 1)), Digest(ReadSweep(db, 1)));
  // Each job the rule keeps has its policy, numpy's .npy as cartpole.py wrote it, the same bytes
  // whichever worker ran it.
  const std::vector<std::string> kept = Column(db,
                                               "SELECT job_id FROM models m JOIN jobs j ON "
                                               "j.id = m.job_id WHERE j.sweep_id = 1");
  ASSERT_FALSE(kept.empty());
  const std::string from_two = (dir_.path() / "two.npy").string();
  const std::string from_one = (dir_.path() / "one.npy").string();
  ASSERT_EQ(test::RunMcsweep({"export-model", kept[0], "--db", db, "--out", from_two}).exit_code,
            0);
  ASSERT_EQ(test::RunMcsweep({"export-model", kept[0], "--db", one, "--out", from_one}).exit_code,
            0);
  EXPECT_EQ(ReadAll(from_two).rfind("\x93NUMPY", 0), 0u);
  EXPECT_EQ(ReadAll(from_two), ReadAll(from_one));
}

// A program's metric as the score: the shell example reports `distance`, |x - 3|. Halving by it
// keeps x = 3 with mode: min and the farthest x with mode: max (by reward it would be 3 both
// times); TPE minimising it proposes nearer 3 once it learns than at its random start.
TEST_F(ProgramTest, AProgramsMetricIsTheScoreOfASchedulerAndOfATpeSearch) {
  const std::string quadratic = std::string("quadratic=sh ") + MCSWEEP_SOURCE_DIR +
                                "/deploy/examples/shell/noisy_quadratic.sh";
  for (const std::string mode : {"min", "max"}) {
    const std::string spec = WriteFile(
        dir_, mode + ".yaml",
        "name: " + mode +
            "\nalgorithm: program\nprogram: quadratic\nepisodes: 27\nparameters:\n"
            "  x: [0, 1, 2, 3, 5, 8, 9, 10, 11]\nscheduler:\n  type: successive_halving\n  eta: 3\n"
            "  metric: distance\n  mode: " +
            mode + "\n");
    const std::string db = (dir_.path() / (mode + ".db")).string();
    const auto run = test::RunMcsweep({"run", spec, "--db", db, "--program", quadratic});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    std::vector<std::string> done;
    for (const auto& [id, s] : ReadSweep(db, 1)) {
      if (s.job.status == JobStatus::kDone) done.push_back(ParamText(s.job.params_json, "x"));
    }
    EXPECT_EQ(done, std::vector<std::string>{mode == "min" ? "3" : "11"}) << mode;
  }
  const std::string spec = WriteFile(
      dir_, "tpe.yaml",
      "name: tpe\nalgorithm: program\nprogram: quadratic\nepisodes: 5\nmethod: tpe\ncount: 24\n"
      "seed: 3\ntpe:\n  batch: 4\n  startup: 8\n  metric: distance\n  mode: min\n"
      "parameters:\n  x: {uniform: [0, 10]}\n");
  const std::string db = (dir_.path() / "tpe.db").string();
  const auto run = test::RunMcsweep({"run", spec, "--db", db, "--program", quadratic});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // The start line counts the whole search, in its batches (4 configurations x 1 seed).
  EXPECT_NE(run.err.find("': 24 jobs in batches of 4 on "), std::string::npos) << run.err;
  double start = 0, end = 0;
  for (const auto& [id, s] : ReadSweep(db, 1)) {
    const double distance = std::abs(std::stod(ParamText(s.job.params_json, "x")) - 3);
    if (id <= 8) start += distance / 8;
    if (id > 16) end += distance / 8;
  }
  EXPECT_LT(end, start / 2) << "random start " << start << ", last two batches " << end;
}

// A program that is not deterministic is found out, not stored twice: its job, run again from
// episode 0 after its worker is killed (it keeps no checkpoint), fails naming the first episode
// that came again unlike the stored one; and `verify` says the same of a stored job, while it
// passes a deterministic program's job and a built-in trainer's.
TEST_F(ProgramTest, AProgramThatIsNotDeterministicIsFoundOutOnReplayAndByVerify) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db, {"--heartbeat-ms", "200", "--max-attempts", "2"});
  const std::vector<std::string> fast = {"--program", HostileCommand(), "--heartbeat-ms", "200"};
  auto first = StartWorker("first", fast);
  const std::string spec =
      WriteFile(dir_, "random.yaml",
                "name: random\nalgorithm: program\nprogram: hostile\nepisodes: 100\nparameters:\n"
                "  mode: random\n  sleep: 0.03\n");
  ASSERT_EQ(test::RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitForSql(db, "SELECT episodes FROM jobs WHERE id = 1", 10, 30s));
  first->Signal(SIGKILL);
  auto second = StartWorker("second", fast);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s));
  const Stored job = ReadSweep(db, 1).at(1);
  EXPECT_EQ(job.job.status, JobStatus::kFailed);
  EXPECT_NE(job.job.error.find("episode 0: reward "), std::string::npos) << job.job.error;
  EXPECT_NE(job.job.error.find("came again unlike the one stored"), std::string::npos)
      << job.job.error;
  // What was stored before the kill is kept, once.
  EXPECT_GE(job.episodes.size(), 10u);
  EXPECT_EQ(job.episodes.front().episode, 0);
  const auto verify = test::RunMcsweep({"verify", "1", "--db", db, "--program", HostileCommand()});
  EXPECT_EQ(verify.exit_code, 1) << verify.err;
  EXPECT_EQ(verify.out.find("job 1: differs at episode 0: reward "), 0u) << verify.out;

  const std::string toy_spec = WriteFile(dir_, "toy.yaml",
                                         "name: toy\nalgorithm: program\nprogram: toy\n"
                                         "episodes: 20\nparameters:\n  scale: 1\n");
  const std::string toy_db = (dir_.path() / "toy.db").string();
  ASSERT_EQ(
      test::RunMcsweep({"run", toy_spec, "--db", toy_db, "--program", ToyCommand()}).exit_code, 0);
  const auto same = test::RunMcsweep({"verify", "1", "--db", toy_db, "--program", ToyCommand()});
  EXPECT_EQ(same.exit_code, 0) << same.err;
  EXPECT_EQ(same.out, "job 1: all 20 stored episodes came again, equal\n");
  const auto undeclared = test::RunMcsweep({"verify", "1", "--db", toy_db});
  EXPECT_EQ(undeclared.exit_code, 2);
  EXPECT_NE(undeclared.err.find("program 'toy' is not declared"), std::string::npos);
  const std::string q_spec =
      WriteFile(dir_, "q.yaml", "name: q\nalgorithm: qlearning\nepisodes: 200\n");
  const std::string q_db = (dir_.path() / "q.db").string();
  const auto q_run = test::RunMcsweep({"run", q_spec, "--db", q_db});
  ASSERT_EQ(q_run.exit_code, 0) << q_run.err;
  EXPECT_NE(q_run.err.find("sweep 1: 1 job done, 0 failed, 200 episodes stored"), std::string::npos)
      << q_run.err;
  const auto builtin = test::RunMcsweep({"verify", "1", "--db", q_db});
  EXPECT_EQ(builtin.exit_code, 0) << builtin.err;
  EXPECT_EQ(builtin.out, "job 1: all 200 stored episodes came again, equal\n");
}

TEST_F(ProgramTest, AFailedSweepIsRetriedOnceItsProgramIsFixedAndItsFailedRunsStayInTheHistory) {
  const std::string spec = WriteFile(dir_, "q.yaml",
                                     "name: q\nalgorithm: program\nprogram: quadratic\n"
                                     "episodes: 30\nseeds: [1, 2]\ntimeout: 10\n"
                                     "parameters:\n  x: [0, 3]\n");
  const std::string db = (dir_.path() / "q.db").string();
  const std::string wrong = "quadratic=sh " + (dir_.path() / "missing.sh").string();
  const std::string fixed = std::string("quadratic=sh ") + MCSWEEP_SOURCE_DIR +
                            "/deploy/examples/shell/noisy_quadratic.sh";
  const auto failed = test::RunMcsweep({"run", spec, "--db", db, "--program", wrong});
  EXPECT_EQ(failed.exit_code, 1) << failed.err;
  // Each failure is said once (by the coordinator, not again by the worker beside it), with what
  // follows: 4 jobs x 3 attempts, the last of each ending it.
  EXPECT_EQ(test::Count(failed.err, "[warning]"), 12u) << failed.err;
  EXPECT_EQ(test::Count(failed.err, "; queued again\n"), 8u) << failed.err;
  EXPECT_EQ(test::Count(failed.err, "(attempt 3): it exited with code 2"), 4u) << failed.err;
  EXPECT_EQ(test::Count(failed.err, "; it is failed\n"), 4u) << failed.err;
  // status counts the failed jobs apart: no progress, and what runs them again.
  const auto status = test::RunMcsweep({"status", "--db", db});
  EXPECT_NE(status.out.find(" 0/120 "), std::string::npos) << status.out;
  EXPECT_NE(status.out.find(" 0.0%"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("sweep 1: 4 jobs failed after their attempts (results shows each "
                            "error); mcsweep retry 1 runs them again from episode 0"),
            std::string::npos)
      << status.out;
  // The same command again names the flag.
  const auto again = test::RunMcsweep({"run", spec, "--db", db, "--program", fixed});
  EXPECT_EQ(again.exit_code, 1) << again.err;
  EXPECT_NE(again.err.find("(already done: nothing to run, all 4 jobs failed; the same command "
                           "with --retry-failed runs them again from episode 0)"),
            std::string::npos)
      << again.err;
  // Job 2 alone with `retry`, then the rest with `run --retry-failed`.
  const auto one = test::RunMcsweep({"retry", "1", "--db", db, "--jobs", "2", "--program", fixed});
  EXPECT_EQ(one.exit_code, 1) << one.err;  // three of its jobs are still failed
  EXPECT_NE(one.err.find("sweep 1: 1 failed job queued again from episode 0 (jobs 2); 3 jobs "
                         "still failed"),
            std::string::npos)
      << one.err;
  const auto done = test::RunMcsweep({"retry", "1", "--db", db, "--jobs", "2"});
  EXPECT_EQ(done.exit_code, 2);
  EXPECT_NE(done.err.find("job 2 is done, not failed"), std::string::npos) << done.err;
  const auto rest =
      test::RunMcsweep({"run", spec, "--db", db, "--program", fixed, "--retry-failed"});
  EXPECT_EQ(rest.exit_code, 0) << rest.err;
  EXPECT_NE(rest.err.find("(3 failed jobs again from episode 0)"), std::string::npos) << rest.err;
  EXPECT_NE(rest.err.find("sweep 1: 4 jobs done, 0 failed, 120 episodes stored"), std::string::npos)
      << rest.err;
  // What the failed runs had stays, a row per job retried; their attempts go on counting.
  EXPECT_EQ(Column(db,
                   "SELECT job_id || ':' || attempts || ':' || episodes FROM job_retries "
                   "ORDER BY job_id"),
            (std::vector<std::string>{"1:3:0", "2:3:0", "3:3:0", "4:3:0"}));
  for (const std::string& error : Column(db, "SELECT error FROM job_retries")) {
    EXPECT_NE(error.find("missing.sh"), std::string::npos) << error;
  }
  EXPECT_EQ(Column(db, "SELECT DISTINCT attempts FROM jobs"), (std::vector<std::string>{"4"}));
  // The same sweep fixed from the start stores the same episodes.
  const std::string clean = (dir_.path() / "clean.db").string();
  ASSERT_EQ(test::RunMcsweep({"run", spec, "--db", clean, "--program", fixed}).exit_code, 0);
  EXPECT_EQ(Digest(ReadSweep(db, 1)), Digest(ReadSweep(clean, 1)));
}

TEST_F(ProgramTest, AProgramsAgentIsItsArtifactOrLastCheckpointKeptByTheRuleAndExportedAsWritten) {
  // Three configurations, the best (scale 1: the highest reward) kept alone by the rule; each
  // names an artifact.
  const std::string spec = WriteFile(dir_, "a.yaml",
                                     "name: a\nalgorithm: program\nprogram: toy\nepisodes: 12\n"
                                     "models: {best: 1}\nparameters:\n  scale: [1, 2, 3]\n"
                                     "  artifact: 1\n");
  const std::string db = (dir_.path() / "a.db").string();
  const auto run = test::RunMcsweep({"run", spec, "--db", db, "--program", ToyCommand()});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(Column(db, "SELECT job_id FROM models"), (std::vector<std::string>{"1"}));
  const std::string out = (dir_.path() / "agent.txt").string();
  const auto exported = test::RunMcsweep({"export-model", "1", "--db", db, "--out", out});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  EXPECT_EQ(ReadAll(out), "agent of seed 0, scale 1, after 12 episodes\n");
  EXPECT_EQ(exported.out,
            "job 1: its program's file agent-0.txt (44 bytes, after episode 11) as it was "
            "written, in " +
                out + "\n");
  // The rule's words only for a job the rule dropped.
  const auto dropped = test::RunMcsweep({"export-model", "3", "--db", db, "--out", out});
  EXPECT_EQ(dropped.exit_code, 2);
  EXPECT_NE(dropped.err.find("job 3 has no stored model; sweep 1 keeps the models of the jobs of "
                             "its best configuration"),
            std::string::npos)
      << dropped.err;
  // What mcsweep cannot run, it says so plainly.
  const auto play = test::RunMcsweep({"play", "1", "--db", db});
  EXPECT_EQ(play.exit_code, 2);
  EXPECT_NE(play.err.find("job 1's agent is its program's own file (agent-0.txt, 44 bytes), which "
                          "only the program can run: evaluate, play and the agent's maps need a "
                          "built-in trainer's agent"),
            std::string::npos)
      << play.err;
  const auto evaluate = test::RunMcsweep({"evaluate", "1", "--db", db, "--seeds", "1-3"});
  EXPECT_EQ(evaluate.exit_code, 2);
  EXPECT_NE(evaluate.err.find("sweep 1 is of a program: its agents are the program's own files"),
            std::string::npos)
      << evaluate.err;
  // The dashboard's job page offers the file itself.
  const auto npz =
      test::RunMcsweep({"export-model", "1", "--db", db, "--out", out, "--format", "npz"});
  EXPECT_EQ(npz.exit_code, 2);
  EXPECT_NE(npz.err.find("leave out --format"), std::string::npos) << npz.err;

  // No artifact named: its checkpoint after its last episode is kept; neither: the reason is
  // the program's, not the rule's (models: all keeps everything).
  const std::string plain = WriteFile(dir_, "p.yaml",
                                      "name: p\nalgorithm: program\nprogram: toy\nepisodes: 5\n"
                                      "models: all\nparameters:\n  scale: 1\n"
                                      "  checkpoint_at_end: [1, 0]\n");
  const std::string plain_db = (dir_.path() / "p.db").string();
  ASSERT_EQ(test::RunMcsweep({"run", plain, "--db", plain_db, "--program", ToyCommand()}).exit_code,
            0);
  const auto checkpoint = test::RunMcsweep({"export-model", "1", "--db", plain_db, "--out", out});
  ASSERT_EQ(checkpoint.exit_code, 0) << checkpoint.err;
  EXPECT_EQ(ReadAll(out), "{\"next\": 5}");
  EXPECT_NE(checkpoint.out.find("its program's last checkpoint final.json"), std::string::npos)
      << checkpoint.out;
  const auto none = test::RunMcsweep({"play", "2", "--db", plain_db});
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("job 2 has no stored model (its program named no artifact and wrote no "
                          "checkpoint at its end"),
            std::string::npos)
      << none.err;

  // Past the bound, the job fails saying it; the worker goes on.
  const std::string big = WriteFile(dir_, "b.yaml",
                                    "name: b\nalgorithm: program\nprogram: toy\nepisodes: 3\n"
                                    "parameters:\n  scale: 1\n  artifact: 1\n"
                                    "  artifact_pad: 8400000\n");
  const std::string big_db = (dir_.path() / "b.db").string();
  const auto too_big = test::RunMcsweep({"run", big, "--db", big_db, "--program", ToyCommand()});
  EXPECT_EQ(too_big.exit_code, 1) << too_big.err;
  EXPECT_EQ(
      Column(big_db, "SELECT error FROM jobs")
          .at(0)
          .find("its artifact 'agent-0.txt' is over 8384512 bytes (the most a job keeps of one)"),
      0u)
      << Column(big_db, "SELECT error FROM jobs").at(0);
}

}  // namespace
}  // namespace mcsweep
