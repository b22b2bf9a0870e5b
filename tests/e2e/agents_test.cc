// A sweep's trained agents end to end: kept by the sweep's models: rule (the same bytes whether
// the sweep ran embedded or on a coordinator with worker processes), evaluated by
// `mcsweep evaluate` with the same numbers on any thread count, and refused with a message when
// there is nothing to act on. Real processes, loopback only; every wait is bounded.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "client/agent_view/agent_run.h"
#include "tests/e2e/e2e_util.h"
#include "worker/model.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::RunMcsweep;
using test::WriteFile;
using AgentsTest = test::E2eTest;

// One small sweep of each algorithm, every model kept.
const std::vector<std::pair<std::string, std::string>> kSweeps = {
    {"qlearning",
     "name: q\nalgorithm: qlearning\nepisodes: 200\nseeds: [1, 2]\nmodels: all\n"
     "parameters:\n  alpha: [0.25, 0.5]\n  bins: 12\n"},
    {"dqn",
     "name: d\nalgorithm: dqn\nepisodes: 6\nmax_steps: 200\nseeds: [1, 2]\nmodels: all\n"
     "parameters:\n  lr: [0.001, 0.0005]\n  hidden: [16, 16]\n  batch_size: 16\n"},
    {"a2c",
     "name: a\nalgorithm: a2c\nepisodes: 6\nmax_steps: 300\nseeds: [1, 2]\nmodels: all\n"
     "parameters:\n  actor_lr: [0.0001, 0.00005]\n  actor_hidden: [8]\n  critic_hidden: [8]\n"},
};

StatusOr<std::vector<StoredEvaluation>> LoadEvaluations(const std::string& db, int64_t job) {
  auto reader = ResultsReader::Open(db);
  if (!reader.ok()) return reader.status();
  return (*reader)->Evaluations(job);
}

std::vector<StoredModel> Models(const std::string& db, int64_t sweep) {
  auto reader = ResultsReader::Open(db);
  std::vector<StoredModel> out;
  if (!reader.ok()) return out;
  for (const auto& [job, bytes] : *(*reader)->ModelSizes(sweep)) {
    out.push_back(**(*reader)->Model(job));
  }
  return out;
}

// Every job's model is kept, loads, is of its algorithm and follows all its episodes; evaluate
// gives the same table and the same stored episodes with one thread and with two, and its
// figures are those of the stored episodes.
TEST_F(AgentsTest, EveryAlgorithmsModelsAreKeptAndEvaluateTheSameOnAnyThreadCount) {
  for (const auto& [algorithm, text] : kSweeps) {
    SCOPED_TRACE(algorithm);
    const std::string db = (dir_.path() / (algorithm + ".db")).string();
    const auto run = RunMcsweep({"run", WriteFile(dir_, algorithm + ".yaml", text), "--db", db});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    const std::vector<StoredModel> models = Models(db, 1);
    ASSERT_EQ(models.size(), 4u);
    auto reader = ResultsReader::Open(db);
    const std::vector<JobResult> results = *(*reader)->Results(1);
    for (size_t i = 0; i < models.size(); ++i) {
      EXPECT_EQ(models[i].job_id, results[i].job_id);
      EXPECT_EQ(models[i].episodes, results[i].episodes);
      auto model = LoadModel(models[i].data);
      ASSERT_TRUE(model.ok()) << model.status().message();
      EXPECT_EQ((*model)->algorithm(), algorithm);
    }
    const std::vector<std::string> args = {"evaluate", "1",          "--db", db,         "--seeds",
                                           "500-504",  "--episodes", "3",    "--format", "csv"};
    std::vector<std::string> one = args, two = args;
    one.insert(one.end(), {"--threads", "1"});
    two.insert(two.end(), {"--threads", "2"});
    const auto a = RunMcsweep(one);
    ASSERT_EQ(a.exit_code, 0) << a.err;
    const std::vector<StoredEvaluation> first = *LoadEvaluations(db, models[0].job_id);
    const auto b = RunMcsweep(two);
    ASSERT_EQ(b.exit_code, 0) << b.err;
    EXPECT_EQ(a.out, b.out);
    // The second replaced the first, with the same episodes.
    const std::vector<StoredEvaluation> second = *LoadEvaluations(db, models[0].job_id);
    ASSERT_EQ(first.size(), 1u);
    ASSERT_EQ(second.size(), 1u);
    ASSERT_EQ(second[0].rows.size(), 15u);
    for (size_t r = 0; r < 15; ++r) {
      EXPECT_EQ(first[0].rows[r].total_reward, second[0].rows[r].total_reward);
      EXPECT_EQ(first[0].rows[r].seed, 500 + r / 3);
      EXPECT_EQ(first[0].rows[r].episode, static_cast<int64_t>(r % 3));
    }
    EXPECT_EQ(second[0].max_steps, algorithm == "a2c" ? 999 : 200);
    // Each configuration's mean is the mean over its (job, seed) means of the stored episodes,
    // and they are printed best first.
    // So are its median, the median's interval (the 2nd and 9th of 10), its worst, and with
    // --above the share of (job, seed) means past the figure given.
    const auto lines = test::Lines(a.out);
    ASSERT_EQ(lines.size(), 3u);  // the header and two configurations
    const std::vector<std::string> header = Split(lines[0], ',');
    const auto column = [&header](const std::string& name) {
      return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
    };
    ASSERT_LT(column("worst"), header.size()) << lines[0];
    EXPECT_EQ(column("above"), header.size());  // not asked
    const std::string swept = header[0];
    double previous = INFINITY;
    for (size_t row = 1; row < lines.size(); ++row) {
      const auto fields = Split(lines[row], ',');
      const double mean = *ParseDouble(fields[column("mean")]);
      EXPECT_LE(mean, previous);
      previous = mean;
      std::vector<double> units;
      for (const JobResult& j : results) {
        if (ParamText(j.params_json, swept) != fields[0]) continue;
        const StoredEvaluation e = LoadEvaluations(db, j.job_id)->front();
        for (size_t seed = 0; seed < 5; ++seed) {
          double episodes = 0;
          for (size_t k = 0; k < 3; ++k) episodes += e.rows[seed * 3 + k].total_reward;
          units.push_back(episodes / 3);
        }
      }
      ASSERT_EQ(units.size(), 10u);
      double sum = 0;
      for (const double u : units) sum += u;
      EXPECT_NEAR(mean, sum / 10, 1e-9 * std::abs(mean)) << lines[row];
      std::sort(units.begin(), units.end());
      EXPECT_DOUBLE_EQ(*ParseDouble(fields[column("median")]), (units[4] + units[5]) / 2);
      EXPECT_DOUBLE_EQ(*ParseDouble(fields[column("median_ci95_low")]), units[1]);
      EXPECT_DOUBLE_EQ(*ParseDouble(fields[column("median_ci95_high")]), units[8]);
      EXPECT_DOUBLE_EQ(*ParseDouble(fields[column("worst")]), units[0]);
      if (row != 1) continue;
      // The share past this configuration's own 4th unit: 6 of 10 (when the 4th and 5th differ).
      std::vector<std::string> past = args;
      past.insert(past.end(), {"--above", fmt::format("{}", units[3])});
      const auto c = RunMcsweep(past);
      ASSERT_EQ(c.exit_code, 0) << c.err;
      const auto with = test::Lines(c.out);
      const std::vector<std::string> with_header = Split(with[0], ',');
      const size_t at = static_cast<size_t>(
          std::find(with_header.begin(), with_header.end(), "above") - with_header.begin());
      ASSERT_LT(at, with_header.size()) << with[0];
      const auto count =
          std::count_if(units.begin(), units.end(), [&](double u) { return u > units[3]; });
      EXPECT_DOUBLE_EQ(*ParseDouble(Split(with[1], ',')[at]), static_cast<double>(count) / 10);
    }
  }
}

// A sweep on a coordinator with two worker processes keeps the models an embedded run keeps,
// byte for byte, by its models: rule (the jobs of the two configurations `results --by-config`
// ranks first), and evaluate gives the same table from either database.
TEST_F(AgentsTest, ACoordinatorsWorkersKeepTheModelsAnEmbeddedRunKeeps) {
  const std::string text =
      "name: kept\nalgorithm: qlearning\nepisodes: 300\nseeds: [1, 2]\nmodels: {best: 2}\n"
      "parameters:\n  alpha: [0.1, 0.25, 0.5, 1.0]\n  bins: 12\n";
  const std::string spec = WriteFile(dir_, "kept.yaml", text);
  const std::string served = (dir_.path() / "served.db").string();
  const std::string embedded = (dir_.path() / "embedded.db").string();
  auto coordinator = StartCoordinator(served);
  ASSERT_FALSE(endpoint_.empty());
  auto w1 = StartWorker("w1");
  auto w2 = StartWorker("w2");
  const auto submit = RunMcsweep({"submit", spec, "--coordinator", endpoint_});
  ASSERT_EQ(submit.exit_code, 0) << submit.err;
  ASSERT_TRUE(WaitUntilFinished(served, 1, 60s)) << coordinator->err();
  ASSERT_EQ(RunMcsweep({"run", spec, "--db", embedded}).exit_code, 0);
  // Pruning follows the sweep's end: bounded wait for it.
  for (int i = 0; i < 100 && Models(served, 1).size() != 4; ++i) std::this_thread::sleep_for(50ms);
  const std::vector<StoredModel> a = Models(served, 1), b = Models(embedded, 1);
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].job_id, b[i].job_id);
    EXPECT_EQ(a[i].data, b[i].data) << "job " << a[i].job_id;
  }
  // The kept jobs are those of the two best configurations as results ranks them.
  const auto ranked =
      RunMcsweep({"results", "1", "--db", embedded, "--by-config", "--format", "json"});
  ASSERT_EQ(ranked.exit_code, 0) << ranked.err;
  const auto rows = nlohmann::json::parse(ranked.out);
  std::set<std::string> best = {rows[0]["params"]["alpha"].dump(),
                                rows[1]["params"]["alpha"].dump()};
  auto reader = ResultsReader::Open(embedded);
  std::set<int64_t> expected;
  for (const JobResult& j : *(*reader)->Results(1)) {
    if (best.count(ParamText(j.params_json, "alpha"))) expected.insert(j.job_id);
  }
  std::set<int64_t> kept;
  for (const StoredModel& m : b) kept.insert(m.job_id);
  EXPECT_EQ(kept, expected);
  const std::vector<std::string> args = {"evaluate", "1", "--seeds", "100-109", "--format", "csv"};
  std::vector<std::string> from_served = args, from_embedded = args;
  from_served.insert(from_served.end(), {"--db", served});
  from_embedded.insert(from_embedded.end(), {"--db", embedded});
  const auto x = RunMcsweep(from_served), y = RunMcsweep(from_embedded);
  ASSERT_EQ(x.exit_code, 0) << x.err;
  EXPECT_EQ(x.out, y.out);
  EXPECT_EQ(test::Lines(x.out).size(), 3u);  // two configurations
  // --top 1: the best configuration's two jobs.
  const auto top = RunMcsweep(
      {"evaluate", "1", "--db", embedded, "--seeds", "100-109", "--top", "1", "--format", "json"});
  ASSERT_EQ(top.exit_code, 0) << top.err;
  const auto top_rows = nlohmann::json::parse(top.out);
  ASSERT_EQ(top_rows.size(), 1u);
  EXPECT_EQ(top_rows[0]["params"]["alpha"], rows[0]["params"]["alpha"]);
  EXPECT_EQ(top_rows[0]["jobs"].size(), 2u);
}

// What evaluate, play and export-model cannot act on is refused with a message and exit 2, and
// nothing is stored or written: a job whose model the rule did not keep, a cancelled job, a job
// of another sweep, a seed range of a million, a sweep that kept no model, an --out that is a
// device, a Q-table asked for as ONNX.
TEST_F(AgentsTest, EvaluateRefusesWhatItCannotActOnAndStoresNothing) {
  const std::string db = (dir_.path() / "refused.db").string();
  auto coordinator = StartCoordinator(db);
  ASSERT_FALSE(endpoint_.empty());
  auto worker = StartWorker("w");
  const auto first =
      RunMcsweep({"submit",
                  WriteFile(dir_, "some.yaml",
                            "name: some\nalgorithm: qlearning\nepisodes: 100\nseeds: [1]\n"
                            "models: {best: 1}\nparameters:\n  alpha: [0.25, 0.5]\n  bins: 12\n"),
                  "--coordinator", endpoint_});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  ASSERT_TRUE(WaitUntilFinished(db, 1, 30s));
  // Long jobs (alpha 1 with a greedy policy never reaches the goal), cancelled mid-run.
  const auto second =
      RunMcsweep({"submit",
                  WriteFile(dir_, "long.yaml",
                            "name: long\nalgorithm: qlearning\nepisodes: 100000\nmodels: all\n"
                            "parameters:\n  alpha: 1.0\n  policy: greedy\n"),
                  "--coordinator", endpoint_});
  ASSERT_EQ(second.exit_code, 0) << second.err;
  bool running = false;
  for (int i = 0; i < 600 && !running; ++i) {
    auto store = ResultsReader::Open(db);
    running = store.ok() && (*(*store)->Counts(2))[0].running == 1;
    if (!running) std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(running);
  ASSERT_EQ(RunMcsweep({"cancel", "2", "--coordinator", endpoint_}).exit_code, 0);
  ASSERT_TRUE(WaitUntilFinished(db, 2, 20s));
  // Sweep 1 kept one of its two jobs' models: which one, its ranking says.
  std::vector<StoredModel> kept;
  for (int i = 0; i < 100 && (kept = Models(db, 1)).size() != 1; ++i) {
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_EQ(kept.size(), 1u);
  const std::string dropped = kept[0].job_id == 1 ? "2" : "1";
  const std::string onnx_out = (dir_.path() / "refused.out").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"evaluate", "1", "--jobs", dropped, "--seeds", "5-9"},
       "job " + dropped +
           " has no stored model; sweep 1 keeps the models of the jobs of its best configuration"},
      {{"evaluate", "2", "--jobs", "3", "--seeds", "5-9"}, "job 3 was cancelled after"},
      {{"evaluate", "1", "--jobs", "3", "--seeds", "5-9"}, "--jobs: job 3 is not in sweep 1"},
      {{"evaluate", "1", "--seeds", "0-999999"},
       "--seeds 0-999999: 1000000 seeds; an evaluation takes at most 10000"},
      {{"evaluate", "2", "--seeds", "1-2"}, "sweep 2 has no stored models"},
      {{"evaluate", "1", "--seeds", "9-1"}, "--seeds: expected A-B"},
      {{"evaluate", "1", "--seeds", "1-2", "--top", "1", "--jobs", "1"},
       "--jobs and --top: give one of them"},
      {{"evaluate", "7", "--seeds", "1-2"}, "no sweep 7"},
      {{"evaluate", "1", "--seeds", "1-2", "--above", "-100.85x"},
       "--above: expected a reward (a finite number), got '-100.85x'"},
      {{"evaluate", "1", "--seeds", "1-2", "--above", "inf"},
       "--above: expected a reward (a finite number), got 'inf'"},
      {{"play", dropped}, "job " + dropped + " has no stored model"},
      {{"play", "3"}, "job 3 was cancelled after"},
      {{"play", "9"}, "no job 9"},
      {{"play", std::to_string(kept[0].job_id), "--seed", "18446744073709551616"},
       "--seed: expected a non-negative integer, got '18446744073709551616'"},
      {{"play", std::to_string(kept[0].job_id), "--out", "/dev/null"},
       "--out /dev/null: not a regular file"},
      {{"play", std::to_string(kept[0].job_id), "--position", "0.9", "--velocity", "0"},
       "--position: expected a real number in [-1.2, 0.6], got '0.9'"},
      {{"play", std::to_string(kept[0].job_id), "--seed", "3", "--position", "0", "--velocity",
        "0"},
       "--seed and --position: give one of them"},
      {{"export-model", std::to_string(kept[0].job_id), "--format", "npz", "--out", "/dev/null"},
       "--out /dev/null: not a regular file"},
      {{"export-model", std::to_string(kept[0].job_id), "--format", "onnx", "--out", onnx_out},
       "a qlearning model is a table, not a network: export it as npz"},
      {{"export-model", dropped, "--format", "npz", "--out", onnx_out},
       "job " + dropped + " has no stored model"},
      {{"export-model", "3", "--format", "npz", "--out", onnx_out}, "job 3 was cancelled after"},
  };
  for (auto [args, message] : cases) {
    args.insert(args.end(), {"--db", db});
    const auto r = RunMcsweep(args);
    EXPECT_EQ(r.exit_code, 2) << args[0] << " " << args[1] << "\n" << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  for (const int64_t job : {1, 2, 3}) EXPECT_TRUE(LoadEvaluations(db, job)->empty()) << job;
  EXPECT_FALSE(std::filesystem::exists(onnx_out));
}

// Under successive halving, a job stopped at a rung keeps the agent it had there (the episodes
// it ran), and one promoted to the end the agent of its last episode.
TEST_F(AgentsTest, AStoppedJobKeepsTheModelOfTheRungItStoppedAt) {
  const std::string db = (dir_.path() / "halving.db").string();
  const std::string text =
      "name: halving\nalgorithm: qlearning\nepisodes: 90\nmax_steps: 2000\nseeds: [1, 2]\n"
      "models: all\nparameters:\n  alpha: [0.1, 0.5, 1.0]\n  bins: 12\n"
      "scheduler: {type: successive_halving, min_episodes: 10, window: 10}\n";
  const auto run = RunMcsweep({"run", WriteFile(dir_, "halving.yaml", text), "--db", db});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  auto reader = ResultsReader::Open(db);
  const std::vector<JobResult> results = *(*reader)->Results(1);
  int stopped = 0;
  for (const JobResult& j : results) {
    auto model = (*reader)->Model(j.job_id);
    ASSERT_TRUE(model.ok() && model->has_value()) << "job " << j.job_id;
    EXPECT_EQ((*model)->episodes, j.episodes) << "job " << j.job_id;
    EXPECT_TRUE(LoadModel((*model)->data).ok());
    if (j.status == JobStatus::kStopped) {
      ++stopped;
      EXPECT_LT(j.episodes, 90);
    } else {
      EXPECT_EQ(j.status, JobStatus::kDone);
      EXPECT_EQ(j.episodes, 90);
    }
  }
  EXPECT_GT(stopped, 0);
}

// play's CSV is what rollout prints for its actions from its start, number for number; from
// --seed S it drives the episode evaluate drives first from seed S (the same reward); from a
// given state it starts there.
TEST_F(AgentsTest, PlayReplaysThroughRolloutAndMatchesEvaluate) {
  for (const size_t which : {size_t{0}, size_t{2}}) {  // a discrete agent and a continuous one
    const auto& [algorithm, text] = kSweeps[which];
    SCOPED_TRACE(algorithm);
    const std::string db = (dir_.path() / (algorithm + ".db")).string();
    ASSERT_EQ(RunMcsweep({"run", WriteFile(dir_, algorithm + ".yaml", text), "--db", db}).exit_code,
              0);
    const auto played = RunMcsweep({"play", "2", "--db", db, "--seed", "42"});
    ASSERT_EQ(played.exit_code, 0) << played.err;
    const auto rows = test::Lines(played.out);
    ASSERT_GE(rows.size(), 3u);
    EXPECT_EQ(rows[0], "step,position,velocity,action,reward");
    const auto start = Split(rows[1], ',');
    EXPECT_EQ(start[0], "0");
    EXPECT_EQ(start[3], "");  // no action in the start state
    std::string actions;
    double reward = 0;
    for (size_t k = 2; k < rows.size(); ++k) {
      const auto f = Split(rows[k], ',');
      actions += (actions.empty() ? "" : ",") + f[3];
      reward += *ParseDouble(f[4]);
    }
    const auto rollout = RunMcsweep(
        {"rollout", "--env", algorithm == "a2c" ? "MountainCarContinuous-v0" : "MountainCar-v0",
         "--position", start[1], "--velocity", start[2], "--actions", actions});
    ASSERT_EQ(rollout.exit_code, 0) << rollout.err;
    const auto replayed = test::Lines(rollout.out);  // step,action,position,velocity,reward,...
    ASSERT_EQ(replayed.size(), rows.size() - 1);
    for (size_t k = 1; k < replayed.size(); ++k) {
      const auto r = Split(replayed[k], ',');
      const auto p = Split(rows[k + 1], ',');
      EXPECT_EQ(r[0], p[0]);
      EXPECT_EQ(r[2], p[1]) << "step " << k;
      EXPECT_EQ(r[3], p[2]) << "step " << k;
      EXPECT_EQ(r[4], p[4]) << "step " << k;
    }
    // The same episode as evaluate's first from seed 42.
    ASSERT_EQ(
        RunMcsweep({"evaluate", "1", "--db", db, "--jobs", "2", "--seeds", "42", "--episodes", "1"})
            .exit_code,
        0);
    const StoredEvaluation e = LoadEvaluations(db, 2)->front();
    ASSERT_EQ(e.rows.size(), 1u);
    EXPECT_DOUBLE_EQ(e.rows[0].total_reward, reward);
    EXPECT_EQ(e.rows[0].steps, static_cast<int64_t>(rows.size()) - 2);
    // From a given state: row 0 is that state.
    const auto given = RunMcsweep(
        {"play", "2", "--db", db, "--position", "-0.3", "--velocity", "0.01", "--max-steps", "5"});
    ASSERT_EQ(given.exit_code, 0) << given.err;
    const auto given_rows = test::Lines(given.out);
    EXPECT_EQ(given_rows[1], "0,-0.29999999999999999,0.01,,");
    EXPECT_LE(given_rows.size(), 7u);
  }
}

// models: none keeps none (its workers are told not to send them), and says so when asked.
TEST_F(AgentsTest, ASweepThatKeepsNoModelsStoresNone) {
  const std::string db = (dir_.path() / "none.db").string();
  const std::string text =
      "name: none\nalgorithm: qlearning\nepisodes: 50\nseeds: [1, 2]\nmodels: none\n"
      "parameters:\n  bins: 12\n";
  ASSERT_EQ(RunMcsweep({"run", WriteFile(dir_, "none.yaml", text), "--db", db}).exit_code, 0);
  EXPECT_TRUE(Models(db, 1).empty());
  const auto play = RunMcsweep({"play", "1", "--db", db});
  EXPECT_EQ(play.exit_code, 2);
  EXPECT_NE(play.err.find("job 1 has no stored model; sweep 1 keeps none (models: none)"),
            std::string::npos)
      << play.err;
}

}  // namespace
}  // namespace mcsweep
