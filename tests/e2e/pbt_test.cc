// Population-based training end to end, with real processes: the same database (every job's
// episodes, its final parameters and the whole lineage) with one trainer or two, with two worker
// processes, and after the coordinator is killed with SIGKILL mid-run and restarted; and for each
// trainer, `mcsweep replay` of a member that took another's state writes a file whose run gives
// the member's line of episodes bit for bit.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <map>
#include <random>
#include <set>

#include "common/rng.h"
#include "common/text.h"
#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using test::WriteFile;

// Six members x two seeds of tabular Q-learning; alpha and gamma mutate.
std::string QLearningPbt(const std::string& name, int episodes, int interval) {
  return fmt::format(R"(name: {}
algorithm: qlearning
episodes: {}
max_steps: 2000
seeds: [1, 2]
seed: 11
method: pbt
parameters:
  alpha: {{uniform: [0.05, 0.9]}}
  gamma: [0.9, 0.95, 0.99]
pbt:
  population: 6
  interval: {}
  window: 20
  mutations:
    alpha: {{uniform: [0.05, 0.9]}}
    gamma: [0.9, 0.95, 0.99]
)",
                     name, episodes, interval);
}

// Everything a PBT run decided and stored: each job's status, final parameters and a digest of
// its episodes (every column but seconds), then every lineage step.
std::string Outcome(const std::string& db) {
  auto store = ResultsReader::Open(db);
  EXPECT_TRUE(store.ok()) << store.status().message();
  if (!store.ok()) return "";
  std::string out;
  for (const JobResult& j : *(*store)->Results(1)) {
    out += fmt::format("job {} {} {} {} | {}\n", j.job_id, JobStatusName(j.status), j.episodes,
                       j.params_json, SpecHash(test::StoredCsv(**store, j.job_id)));
  }
  for (const LineageStep& s : *(*store)->Lineage(1)) {
    out +=
        fmt::format("g{} job {} member {} from {} ({}) {} {}\n", s.generation, s.job_id, s.member,
                    s.parent_job_id, s.parent_member, s.params_json, FormatDouble(s.score));
  }
  return out;
}

int Exploited(const std::string& db) {
  auto store = ResultsReader::Open(db);
  int n = 0;
  for (const LineageStep& s : *(*store)->Lineage(1)) n += s.exploited() ? 1 : 0;
  return n;
}

class PbtE2eTest : public test::E2eTest {};

TEST_F(PbtE2eTest, GivesTheSameDatabaseWithOneTrainerOrTwoOrTwoWorkerProcesses) {
  const std::string spec = QLearningPbt("e2e-pbt", 240, 60);
  const std::string one = RunEmbedded(spec, 1);
  const std::string two = RunEmbedded(spec, 2);
  const std::string outcome = Outcome(one);
  EXPECT_EQ(outcome, Outcome(two));
  // Three generations of six members: the worst quarter (two members, four jobs) takes a better
  // member's state at each.
  EXPECT_EQ(Exploited(one), 3 * 2 * 2) << outcome;
  EXPECT_NE(outcome.find("g3 "), std::string::npos) << outcome;
  EXPECT_EQ(outcome.find("g4 "), std::string::npos) << outcome;
  EXPECT_EQ(Outcome(RunWithTwoWorkers(spec)), outcome);
  // A member is no configuration: `best` points to its replay.
  const auto best = test::RunMcsweep({"best", "1", "--db", one});
  EXPECT_EQ(best.exit_code, 2);
  EXPECT_NE(best.err.find("mcsweep replay "), std::string::npos) << best.err;
}

// In each of 20 trials the coordinator is killed with SIGKILL three times, at moments drawn from
// a seed the test prints (MCSWEEP_KILL_SEED gives it again), and restarted on the same database
// and endpoint each time, its worker running on: every trial's database is the uninterrupted
// run's, whichever pauses, states and decisions each kill cut short.
TEST_F(PbtE2eTest, ACoordinatorKilledAtRandomMomentsTakesTheSameDecisionsAfterEachRestart) {
  using namespace std::chrono_literals;
  const std::string spec = QLearningPbt("e2e-pbt-restart", 600, 100);
  const std::string clean = Outcome(RunEmbedded(spec, 2));
  const char* given = std::getenv("MCSWEEP_KILL_SEED");
  const uint64_t seed = given != nullptr ? std::stoull(given) : std::random_device{}();
  std::cout << "MCSWEEP_KILL_SEED=" << seed << "\n";
  Rng rng(seed);
  const std::vector<std::string> fast = {"--heartbeat-ms", "200", "--liveness", "3"};
  const std::string file = WriteFile(dir_, "killed.yaml", spec);
  for (int trial = 0; trial < 20; ++trial) {
    const std::string db = (dir_.path() / ("killed" + std::to_string(trial) + ".db")).string();
    auto coordinator = StartCoordinator(db, fast);
    ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
    const std::string endpoint = endpoint_;
    auto worker = StartWorker("w" + std::to_string(trial), {"--heartbeat-ms", "200"});
    ASSERT_EQ(test::RunMcsweep({"submit", file, "--coordinator", endpoint}).exit_code, 0);
    std::string kills;
    for (int kill = 0; kill < 3; ++kill) {
      // 50 to 800 ms after the (re)start: a uniform draw from the generator's top 53 bits.
      const double u = static_cast<double>(rng.NextU64() >> 11) * 0x1.0p-53;
      const auto wait = std::chrono::milliseconds(50 + static_cast<int>(u * 750));
      std::this_thread::sleep_for(wait);
      kills += std::to_string(wait.count()) + " ms ";
      coordinator->Signal(SIGKILL);
      ASSERT_EQ(coordinator->Wait(5s), -1);
      coordinator = StartCoordinator(db, fast, endpoint);
      ASSERT_EQ(endpoint_, endpoint) << coordinator->err();
    }
    ASSERT_TRUE(WaitUntilFinished(db, 1, 120s)) << "trial " << trial << coordinator->err();
    EXPECT_EQ(Outcome(db), clean) << "trial " << trial << ", kills after " << kills
                                  << "(MCSWEEP_KILL_SEED=" << seed << ")";
  }
}

TEST_F(PbtE2eTest, ABadPbtSectionExitsTwoNamingItsLineAndKey) {
  std::string spec = QLearningPbt("e2e-pbt-bad", 240, 60);
  spec.replace(spec.find("population: 6"), 13, "population: 1");
  const std::string file = WriteFile(dir_, "bad.yaml", spec);
  const auto run = test::RunMcsweep({"run", file, "--db", (dir_.path() / "bad.db").string()});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find(file + ":12: pbt.population: a population of 1 has no other member"),
            std::string::npos)
      << run.err;
}

// A coordinator sends a sweep's lineage page by page: `results --lineage` through it shows
// what the database holds, in every format, and the report draws it.
TEST_F(PbtE2eTest, ResultsLineageFromACoordinatorIsTheDatabases) {
  using namespace std::chrono_literals;
  const std::string db = (dir_.path() / "service.db").string();
  auto coordinator = StartCoordinator(db, {"--heartbeat-ms", "200"});
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  auto worker = StartWorker("w1", {"--heartbeat-ms", "200"});
  const std::string file = WriteFile(dir_, "lineage.yaml", QLearningPbt("e2e-pbt-wire", 240, 60));
  ASSERT_EQ(test::RunMcsweep({"submit", file, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 120s)) << coordinator->err();
  for (const char* format : {"table", "csv", "json"}) {
    const auto wire = test::RunMcsweep(
        {"results", "1", "--lineage", "--format", format, "--coordinator", endpoint_});
    const auto local =
        test::RunMcsweep({"results", "1", "--lineage", "--format", format, "--db", db});
    ASSERT_EQ(wire.exit_code, 0) << wire.err;
    ASSERT_EQ(local.exit_code, 0) << local.err;
    EXPECT_EQ(wire.out, local.out) << format;
  }
  EXPECT_NE(test::RunMcsweep({"results", "1", "--lineage", "--db", db}).out.find("\n3 "),
            std::string::npos)
      << "three generations";
  const std::string page = (dir_.path() / "report.html").string();
  const auto report = test::RunMcsweep({"report", "1", "--coordinator", endpoint_, "--out", page});
  ASSERT_EQ(report.exit_code, 0) << report.err;
  EXPECT_NE(test::ReadFile(page).find("<h2>Population-based training</h2>"), std::string::npos);
}

struct Trainer {
  const char* name;
  std::string spec;
};

class PbtLineTest : public test::E2eTest {
 protected:
  // `mcsweep replay` of the member of sweep 1 in `db` whose line crosses most jobs, run again:
  // its episodes are those of its line, bit for bit.
  void ExpectTheLongestLineReplays(const std::string& db, const std::string& name);
};

class PbtReplayTest : public PbtLineTest, public ::testing::WithParamInterface<Trainer> {};

// The stored episodes of `line`'s stretches, each from its job, as CSV rows without seconds.
std::string LineCsv(ResultsReader& store, const std::vector<std::pair<int64_t, int64_t>>& line,
                    int64_t episodes) {
  std::string out;
  for (size_t i = 0; i < line.size(); ++i) {
    const int64_t end = i + 1 < line.size() ? line[i + 1].first : episodes;
    for (const EpisodeResult& r : *store.Episodes(line[i].second)) {
      if (r.episode < line[i].first || r.episode >= end) continue;
      EpisodeResult e = r;
      e.seconds = 0;
      e.metrics.clear();
      out += EpisodeCsvRow(e);
    }
  }
  return out;
}

void PbtLineTest::ExpectTheLongestLineReplays(const std::string& db, const std::string& name) {
  auto store = ResultsReader::Open(db);
  ASSERT_TRUE(store.ok());
  const std::vector<LineageStep> steps = *(*store)->Lineage(1);
  // The member's line that crosses most jobs: (first episode, job) of each stretch.
  std::map<std::pair<int64_t, int64_t>, const LineageStep*> at;
  int64_t generations = 0;
  for (const LineageStep& s : steps) {
    at[{s.job_id, s.generation}] = &s;
    generations = std::max(generations, s.generation);
  }
  int64_t chosen = 0;
  size_t crossed = 0;
  std::vector<std::pair<int64_t, int64_t>> longest;
  for (const JobResult& j : *(*store)->Results(1)) {
    std::vector<std::pair<int64_t, int64_t>> line;
    std::set<int64_t> jobs;
    int64_t job = j.job_id;
    for (int64_t g = generations; g >= 0; --g) {
      const LineageStep* s = at.at({job, g});
      line.insert(line.begin(), {s->episode, job});
      jobs.insert(job);
      if (g > 0) job = s->parent_job_id;
    }
    if (jobs.size() > crossed) {
      chosen = j.job_id;
      crossed = jobs.size();
      longest = line;
    }
  }
  ASSERT_GE(crossed, 2u) << "no member took another's state";
  const std::string file = (dir_.path() / "replay.yaml").string();
  const auto replay =
      test::RunMcsweep({"replay", std::to_string(chosen), "--db", db, "--out", file});
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  const std::string replayed = RunEmbedded(test::ReadFile(file), 1);
  auto again = ResultsReader::Open(replayed);
  ASSERT_TRUE(again.ok());
  const std::vector<JobResult> jobs = *(*again)->Results(1);
  ASSERT_EQ(jobs.size(), 1u);
  const std::string expected = LineCsv(**store, longest, jobs[0].episodes);
  EXPECT_FALSE(expected.empty());
  EXPECT_EQ(test::StoredCsv(**again, jobs[0].job_id), expected) << name << " job " << chosen << "\n"
                                                                << test::ReadFile(file);
}

TEST_P(PbtReplayTest, AReplayedMemberGivesItsLineOfEpisodesBitForBit) {
  ExpectTheLongestLineReplays(RunEmbedded(GetParam().spec, 2), GetParam().name);
}

// The states the database holds for asynchronous PBT; -1 when it cannot be read.
int64_t HeldStates(const std::string& db) {
  sqlite3* handle = nullptr;
  int64_t n = -1;
  sqlite3_stmt* s = nullptr;
  if (sqlite3_open_v2(db.c_str(), &handle, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK &&
      sqlite3_prepare_v2(handle, "SELECT COUNT(*) FROM pbt_states", -1, &s, nullptr) == SQLITE_OK &&
      sqlite3_step(s) == SQLITE_ROW) {
    n = sqlite3_column_int64(s, 0);
  }
  sqlite3_finalize(s);
  sqlite3_close(handle);
  return n;
}

// Every job of sweep 1 in `db` ended with all its `episodes`, numbered from 0, and a lineage
// step at each generation, and no state is held once the sweep is over.
void ExpectEveryJobEndedWithItsLineage(const std::string& db, size_t jobs, int64_t episodes,
                                       int64_t generations) {
  auto store = ResultsReader::Open(db);
  ASSERT_TRUE(store.ok());
  const std::vector<JobResult> results = *(*store)->Results(1);
  ASSERT_EQ(results.size(), jobs);
  std::map<int64_t, std::set<int64_t>> reached;  // by job
  for (const LineageStep& s : *(*store)->Lineage(1)) reached[s.job_id].insert(s.generation);
  std::set<int64_t> every;
  for (int64_t g = 0; g <= generations; ++g) every.insert(g);
  for (const JobResult& j : results) {
    EXPECT_EQ(j.status, JobStatus::kDone) << j.job_id;
    const std::vector<EpisodeResult> stored = *(*store)->Episodes(j.job_id);
    ASSERT_EQ(static_cast<int64_t>(stored.size()), episodes) << j.job_id;
    for (size_t i = 0; i < stored.size(); ++i) EXPECT_EQ(stored[i].episode, int64_t(i));
    EXPECT_EQ(reached[j.job_id], every) << j.job_id;
  }
  EXPECT_EQ(HeldStates(db), 0);
}

std::string Asynchronous(std::string spec) {
  return spec.replace(spec.find("  population: 6\n"), 16,
                      "  population: 6\n  synchronous: false\n");
}

// Ray Tune's way: no member waits for the others. Every job still runs all its episodes, each
// generation of each job is in the lineage, members take better ones' states, and a member's
// line, though its decisions depended on the order members arrived in, replays bit for bit.
TEST_F(PbtLineTest, AsOneArrivesEveryJobEndsWithItsLineageAndAMembersLineReplays) {
  const std::string db = RunEmbedded(Asynchronous(QLearningPbt("e2e-pbt-async", 300, 50)), 2);
  ASSERT_NO_FATAL_FAILURE(ExpectEveryJobEndedWithItsLineage(db, 12, 300, 5));
  EXPECT_GT(Exploited(db), 0) << Outcome(db);
  ExpectTheLongestLineReplays(db, "qlearning, asynchronous");
}

// Killed with SIGKILL once members have been decided, the coordinator takes the sweep up again
// from the states it held: every job ends with all its episodes and lineage.
TEST_F(PbtLineTest, AsOneArrivesACoordinatorKilledMidRunEndsTheSweepAfterItsRestart) {
  const std::string spec = Asynchronous(QLearningPbt("e2e-pbt-async-restart", 1500, 250));
  const std::string db = (dir_.path() / "killed.db").string();
  ASSERT_NO_FATAL_FAILURE(KillTheCoordinatorMidWay(spec, db, [](ResultsReader& store) {
    auto steps = store.Lineage(1);
    return steps.ok() && std::any_of(steps->begin(), steps->end(),
                                     [](const LineageStep& s) { return s.generation > 0; });
  }));
  ASSERT_NO_FATAL_FAILURE(ExpectEveryJobEndedWithItsLineage(db, 12, 1500, 5));
  ExpectTheLongestLineReplays(db, "qlearning, asynchronous, restarted");
}
INSTANTIATE_TEST_SUITE_P(
    EveryTrainer, PbtReplayTest,
    ::testing::Values(Trainer{"qlearning", QLearningPbt("e2e-replay-q", 300, 100)},
                      Trainer{"dqn", R"(name: e2e-replay-dqn
algorithm: dqn
episodes: 24
max_steps: 300
seeds: [1]
seed: 4
method: pbt
parameters:
  hidden: [16]
  batch_size: 16
  replay_size: 2000
  epsilon: 0.6
pbt:
  population: 4
  interval: 6
  window: 6
  mutations:
    lr: {log_uniform: [0.0001, 0.01]}
    gamma: [0.9, 0.95, 0.99]
    epsilon: {uniform: [0.1, 0.6]}
)"},
                      Trainer{"a2c", R"(name: e2e-replay-a2c
algorithm: a2c
episodes: 12
max_steps: 300
seeds: [1]
seed: 4
method: pbt
parameters:
  actor_hidden: [8]
  critic_hidden: [16]
pbt:
  population: 4
  interval: 4
  window: 4
  mutations:
    actor_lr: {log_uniform: [0.00001, 0.001]}
    critic_lr: {log_uniform: [0.0001, 0.01]}
    entropy: {uniform: [0.0, 0.1]}
)"}),
    [](const ::testing::TestParamInfo<Trainer>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace mcsweep
