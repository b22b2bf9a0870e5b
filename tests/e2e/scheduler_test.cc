// Schedulers end to end, with real processes: the deterministic ones (median, successive
// halving, hyperband) stop the same jobs at the same episodes with one trainer or two, and after
// the coordinator is killed with SIGKILL mid-sweep and restarted; every job's episodes, stopped
// or not, are the first episodes of `mcsweep train` with its parameters and seed, bit for bit
// (pausing at a rung and resuming from the checkpoint there changes nothing).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <functional>
#include <set>

#include "common/text.h"
#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::WriteFile;

// Ten configurations x two seeds; alpha 1 and the low gammas are hopeless.
std::string Sweep(const std::string& name, const std::string& scheduler, int episodes = 270) {
  return "name: " + name + "\nalgorithm: qlearning\nepisodes: " + std::to_string(episodes) +
         "\nmax_steps: 2000\nseeds: [1, 2]\nparameters:\n  alpha: [0.1, 0.25, 0.5, 0.75, 1.0]\n"
         "  gamma: [0.9, 0.99]\nscheduler:\n" +
         scheduler;
}

// What a scheduler decided, job by job: status, episodes, rung and reason, and a digest of the
// stored episodes (every column but seconds).
std::string Decisions(const std::string& db, int64_t sweep) {
  auto store = ResultsReader::Open(db);
  EXPECT_TRUE(store.ok()) << store.status().message();
  if (!store.ok()) return "";
  std::string out;
  for (const JobResult& j : *(*store)->Results(sweep)) {
    out += fmt::format("{} {} {} {} | {}\n", j.job_id, JobStatusName(j.status), j.episodes, j.error,
                       SpecHash(test::StoredCsv(**store, j.job_id)));
  }
  return out;
}

// Every job's stored episodes are the first of `mcsweep train` with its parameters and seed.
void ExpectEpisodesArePrefixesOfTrain(const std::string& db, int64_t sweep) {
  auto store = ResultsReader::Open(db);
  ASSERT_TRUE(store.ok());
  const TrainerInfo* info = *FindTrainer("qlearning");
  for (const JobResult& job : *(*store)->Results(sweep)) {
    auto params = ParamSetFromJson("qlearning", info->params, job.params_json);
    ASSERT_TRUE(params.ok());
    std::vector<std::string> args = {"train",   "--algo", "qlearning",
                                     "--quiet", "--seed", std::to_string(job.seed)};
    for (const auto& [k, v] : params->values()) {
      args.push_back("--set");
      args.push_back(k + "=" +
                     (k == "episodes" ? std::to_string(job.episodes) : FormatParamValue(v)));
    }
    const auto train = test::RunMcsweep(args);
    ASSERT_EQ(train.exit_code, 0) << train.err;
    EXPECT_EQ(test::StoredCsv(**store, job.job_id), test::TrainCsv(train.out))
        << "job " << job.job_id << " (" << job.status << " after " << job.episodes << ")";
  }
}

class SchedulerE2eTest : public test::E2eTest {
 protected:
  std::string Run(const std::string& spec, int threads) { return RunEmbedded(spec, threads); }
};

struct Kind {
  const char* name;
  const char* scheduler;
};

class DeterministicSchedulerTest : public SchedulerE2eTest,
                                   public ::testing::WithParamInterface<Kind> {};

TEST_P(DeterministicSchedulerTest, StopsTheSameJobsWithOneTrainerOrTwo) {
  const std::string spec = Sweep(std::string("e2e-") + GetParam().name, GetParam().scheduler);
  const std::string one = Run(spec, 1);
  const std::string two = Run(spec, 2);
  const std::string decided = Decisions(one, 1);
  EXPECT_EQ(decided, Decisions(two, 1));
  // It did stop some, and let some finish.
  EXPECT_NE(decided.find(" stopped "), std::string::npos) << decided;
  EXPECT_NE(decided.find(" done 270 "), std::string::npos) << decided;
  ExpectEpisodesArePrefixesOfTrain(two, 1);
}

INSTANTIATE_TEST_SUITE_P(
    All, DeterministicSchedulerTest,
    ::testing::Values(
        Kind{"median", "  type: median\n  grace_episodes: 30\n  interval: 60\n  window: 10\n"},
        Kind{"halving", "  type: successive_halving\n  min_episodes: 10\n  window: 10\n"},
        Kind{"hyperband", "  type: hyperband\n  min_episodes: 10\n  window: 10\n"}),
    [](const ::testing::TestParamInfo<Kind>& info) { return std::string(info.param.name); });

// The service with two worker processes (one trainer each) against one embedded trainer.
TEST_F(SchedulerE2eTest, TwoWorkerProcessesStopTheSameJobsAsOneTrainer) {
  const std::string spec = Sweep("e2e-two-workers",
                                 "  type: hyperband\n  min_episodes: 10\n"
                                 "  window: 10\n");
  const std::string one = Run(spec, 1);
  const std::string db = RunWithTwoWorkers(spec);
  EXPECT_EQ(Decisions(db, 1), Decisions(one, 1));
  // Both workers ran some of it.
  auto store = ResultsReader::Open(db);
  std::set<std::string> workers;
  for (const JobResult& j : *(*store)->Results(1)) workers.insert(j.worker);
  EXPECT_EQ(workers.size(), 2u);
}

TEST_F(SchedulerE2eTest, AshaFinishesEverySweepAndKeepsItsEpisodesExact) {
  const std::string db =
      Run(Sweep("e2e-asha", "  type: asha\n  min_episodes: 10\n  window: 10\n"), 2);
  auto store = ResultsReader::Open(db);
  const SweepCounts c = (*(*store)->Counts(1))[0];
  EXPECT_EQ(c.queued + c.running + c.paused, 0);
  EXPECT_GT(c.done, 0);
  EXPECT_GT(c.stopped, 0);
  ExpectEpisodesArePrefixesOfTrain(db, 1);
}

// The coordinator is killed with SIGKILL once the scheduler has stopped jobs and before the
// sweep ends, and restarted on the same database: the sweep stops exactly the jobs an
// uninterrupted run stops, at the same episodes, for the same reasons.
TEST_F(SchedulerE2eTest, ACoordinatorKilledMidSweepStopsTheSameJobsAfterItsRestart) {
  const std::string spec =
      Sweep("e2e-restart", "  type: successive_halving\n  min_episodes: 30\n  window: 20\n", 2700);
  const std::string clean = Run(spec, 2);

  const std::string db = (dir_.path() / "killed.db").string();
  // Once the first rung's decisions are stored.
  ASSERT_NO_FATAL_FAILURE(KillTheCoordinatorMidWay(spec, db, [](ResultsReader& store) {
    auto counts = store.Counts(1);
    return counts.ok() && !counts->empty() && (*counts)[0].stopped > 0;
  }));
  EXPECT_EQ(Decisions(db, 1), Decisions(clean, 1));
}

// A TPE search: 5 batches of 4 configurations x 2 seeds; the model from the third batch on.
std::string TpeSearch(const std::string& name, const std::string& extra = "") {
  return "name: " + name +
         "\nalgorithm: qlearning\nmethod: tpe\ncount: 20\nseed: 5\nepisodes: 200\n"
         "max_steps: 2000\nseeds: [1, 2]\nparameters:\n  alpha: {log_uniform: [0.01, 1.0]}\n"
         "  gamma: {uniform: [0.8, 1.0]}\n  epsilon: {choice: [0.1, 0.5]}\n"
         "tpe: {batch: 4, startup: 8}\n" +
         extra;
}

// Every job's configuration and seed, in order, and a digest of its episodes.
std::string Proposals(const std::string& db, int64_t sweep) {
  auto store = ResultsReader::Open(db);
  EXPECT_TRUE(store.ok());
  if (!store.ok()) return "";
  std::string out;
  for (const JobResult& j : *(*store)->Results(sweep)) {
    out += fmt::format("{} {} {} {} {} | {}\n", j.job_id, j.params_json, j.seed, JobStatusName(j.status),
                       j.episodes, SpecHash(test::StoredCsv(**store, j.job_id)));
  }
  return out;
}

TEST_F(SchedulerE2eTest, ATpeSearchProposesTheSameConfigurationsWithOneTrainerOrTwo) {
  const std::string one = Run(TpeSearch("e2e-tpe"), 1);
  const std::string two = Run(TpeSearch("e2e-tpe"), 2);
  const std::string proposed = Proposals(one, 1);
  EXPECT_EQ(proposed, Proposals(two, 1));
  EXPECT_EQ(std::count(proposed.begin(), proposed.end(), '\n'), 40) << proposed;
  auto store = ResultsReader::Open(two);
  EXPECT_EQ((*(*store)->Counts(1))[0].done, 40);
  // Another search seed proposes other configurations.
  std::string reseeded = TpeSearch("e2e-tpe");
  reseeded.replace(reseeded.find("seed: 5"), 7, "seed: 6");
  EXPECT_NE(Proposals(Run(reseeded, 2), 1), proposed);
  ExpectEpisodesArePrefixesOfTrain(two, 1);
}

TEST_F(SchedulerE2eTest, ATpeSearchUnderAScheduler) {
  const std::string db = Run(TpeSearch("e2e-tpe-halving",
                                       "scheduler: {type: successive_halving, min_episodes: 20, "
                                       "window: 20}\n"),
                             2);
  auto store = ResultsReader::Open(db);
  const SweepCounts c = (*(*store)->Counts(1))[0];
  EXPECT_EQ(c.done + c.stopped, 40);
  EXPECT_GT(c.stopped, 0);
  EXPECT_EQ(c.to_propose, 0);
  ExpectEpisodesArePrefixesOfTrain(db, 1);
}

// The coordinator is killed with SIGKILL mid-search (after its second batch was proposed) and
// restarted: the search goes on from the stored scores and proposes what an uninterrupted one
// proposes.
TEST_F(SchedulerE2eTest, ATpeSearchKilledMidWayProposesTheSameAfterItsRestart) {
  const std::string spec = TpeSearch("e2e-tpe-restart");
  const std::string clean = Run(spec, 2);

  const std::string db = (dir_.path() / "killed-tpe.db").string();
  // Once the second batch was proposed.
  ASSERT_NO_FATAL_FAILURE(KillTheCoordinatorMidWay(spec, db, [](ResultsReader& store) {
    auto jobs = store.SweepJobs(1);
    return jobs.ok() && jobs->size() > 8;
  }));
  EXPECT_EQ(Proposals(db, 1), Proposals(clean, 1));
}

// Two objectives (the final reward, and the environment steps it cost): MOTPE and NSGA-II
// searches propose the same configurations, store the same episodes and give the same front with
// one trainer or two, and after a coordinator killed mid-search; the front is a real one.
std::string TwoObjectiveSearch(const std::string& name, const std::string& method) {
  return "name: " + name + "\nalgorithm: qlearning\nmethod: " + method +
         "\ncount: 16\nseed: 3\nepisodes: 150\nmax_steps: 2000\nseeds: [1]\n"
         "objectives: [{metric: reward}, {metric: env_steps}]\nparameters:\n"
         "  alpha: {log_uniform: [0.01, 1.0]}\n  gamma: {uniform: [0.8, 1.0]}\n" +
         (method == "tpe" ? "tpe: {batch: 4, startup: 4}\n" : "nsga2: {population: 4}\n");
}

std::string Front(const std::string& db) {
  const auto pareto = test::RunMcsweep({"results", "1", "--db", db, "--pareto", "--format", "csv"});
  EXPECT_EQ(pareto.exit_code, 0) << pareto.err;
  return pareto.out;
}

TEST_F(SchedulerE2eTest, TwoObjectiveSearchesReplayWithOneTrainerOrTwoAndAfterACoordinatorKill) {
  for (const std::string method : {"tpe", "nsga2"}) {
    const std::string spec = TwoObjectiveSearch("e2e-two-" + method, method);
    const std::string one = Run(spec, 1);
    const std::string two = Run(spec, 2);
    EXPECT_EQ(Proposals(one, 1), Proposals(two, 1)) << method;
    const std::string front = Front(one);
    EXPECT_EQ(front, Front(two)) << method;
    // Fronts that rank: several of them (NSGA-II may propose a configuration twice: its jobs are
    // one configuration of two seeds).
    const std::vector<std::string> rows = test::Lines(front);
    ASSERT_GE(rows.size(), 9u) << front;
    const auto fields = [](const std::string& row) {
      std::vector<std::string> out(1);
      for (const char c : row) {
        if (c == ',') {
          out.emplace_back();
        } else {
          out.back().push_back(c);
        }
      }
      return out;
    };
    const std::vector<std::string> header = fields(rows[0]);
    const size_t at = std::find(header.begin(), header.end(), "front") - header.begin();
    ASSERT_LT(at, header.size()) << rows[0];
    std::set<std::string> fronts;
    for (size_t i = 1; i < rows.size(); ++i) fronts.insert(fields(rows[i])[at]);
    EXPECT_EQ(*fronts.begin(), "0") << front;
    EXPECT_GE(fronts.size(), 3u) << front;
    const std::string db = (dir_.path() / ("killed-" + method + ".db")).string();
    ASSERT_NO_FATAL_FAILURE(KillTheCoordinatorMidWay(spec, db, [](ResultsReader& store) {
      auto jobs = store.SweepJobs(1);
      return jobs.ok() && jobs->size() > 4;  // the second batch proposed
    }));
    EXPECT_EQ(Proposals(db, 1), Proposals(one, 1)) << method;
    EXPECT_EQ(Front(db), front) << method;
  }
}

// Successive halving under two objectives stops the same jobs with one trainer or two, and
// stops some: those enough others dominate at a rung.
TEST_F(SchedulerE2eTest, HalvingUnderTwoObjectivesStopsTheSameJobsWithOneTrainerOrTwo) {
  std::string spec = Sweep("e2e-two-halving", "  type: successive_halving\n  min_episodes: 10\n");
  spec += "objectives: [{metric: reward, window: 10}, {metric: env_steps}]\n";
  const std::string one = Run(spec, 1);
  const std::string decided = Decisions(one, 1);
  EXPECT_EQ(decided, Decisions(Run(spec, 2), 1));
  EXPECT_NE(decided.find(" stopped "), std::string::npos) << decided;
  EXPECT_NE(decided.find(" done 270 "), std::string::npos) << decided;
  EXPECT_NE(decided.find("by front"), std::string::npos) << decided;
  ExpectEpisodesArePrefixesOfTrain(one, 1);
}

// A search that ranks by evaluations reads the same from a coordinator as from its database, and
// its history scores the evaluations (cut at 200 steps), not the training episodes (up to 2,000).
TEST_F(SchedulerE2eTest, ASearchsHistoryScoresItsEvaluationsFromTheCoordinatorAsFromTheFile) {
  std::string spec = TpeSearch("e2e-tpe-eval");
  spec.replace(spec.find("tpe: {batch: 4, startup: 8}"), 27,
               "tpe: {batch: 4, startup: 8, metric: eval}");
  spec.replace(spec.find("parameters:\n"), 12,
               "parameters:\n  eval_every: 50\n  eval_episodes: 5\n");
  const std::string db = (dir_.path() / "eval-tpe.db").string();
  auto coordinator = StartCoordinator(db);
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  auto worker = StartWorker("w1");
  const std::string file = WriteFile(dir_, "eval-tpe.yaml", spec);
  ASSERT_EQ(test::RunMcsweep({"submit", file, "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 1, 120s)) << coordinator->err();

  const auto remote = test::RunMcsweep(
      {"results", "1", "--history", "--format", "csv", "--coordinator", endpoint_});
  const auto local = test::RunMcsweep({"results", "1", "--history", "--format", "csv", "--db", db});
  ASSERT_EQ(remote.exit_code, 0) << remote.err;
  EXPECT_EQ(remote.out, local.out);
  const std::vector<std::string> rows = test::Lines(local.out);
  ASSERT_EQ(rows.size(), 21u) << local.out;  // a header and 20 configurations
  const std::vector<std::string> header = Split(rows[0], ',');
  const size_t score = std::find(header.begin(), header.end(), "score") - header.begin();
  ASSERT_LT(score, header.size());
  for (size_t i = 1; i < rows.size(); ++i) {
    const double value = std::stod(Split(rows[i], ',')[score]);
    EXPECT_GE(value, -200.0) << rows[i];
    EXPECT_LE(value, 0.0) << rows[i];
  }
  // By training reward instead, some configuration scores below what an evaluation can.
  const auto by_reward = test::RunMcsweep(
      {"results", "1", "--history", "--metric", "reward", "--format", "csv", "--db", db});
  bool below = false;
  for (const std::string& row : test::Lines(by_reward.out)) {
    if (row.rfind("trial", 0) != 0) below = below || std::stod(Split(row, ',')[score]) < -200.0;
  }
  EXPECT_TRUE(below) << by_reward.out;
}

}  // namespace
}  // namespace mcsweep
