// The report, the dashboard's server, `results --by-config` and a TPE search's history name the
// same configuration best, on real searches run by the real binary into a real database: one
// scored by the final moving average, one by the last greedy evaluation.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "client/dashboard/dashboard.h"
#include "client/query/results_format.h"
#include "client/report/report.h"
#include "common/params.h"
#include "common/score.h"
#include "common/sweep_spec.h"
#include "coordinator/coordinator.h"
#include "coordinator/store.h"
#include "tests/testutil.h"
#include "worker/trainer.h"

namespace mcsweep {
namespace {

using Json = nlohmann::json;

// The parameters of `job_id`'s configuration.
std::string ParamsOf(const std::vector<JobResult>& jobs, int64_t job_id) {
  for (const JobResult& j : jobs) {
    if (j.job_id == job_id) return j.params_json;
  }
  return "no job " + std::to_string(job_id);
}

class ScoreAgreementTest : public ::testing::TestWithParam<bool> {};

TEST_P(ScoreAgreementTest, TheReportTheDashboardResultsAndTheSearchNameTheSameBest) {
  const bool by_eval = GetParam();
  test::TempDir dir;
  const std::string spec_path = (dir.path() / "search.yaml").string();
  const std::string db = (dir.path() / "search.db").string();
  std::string text =
      "name: agreement\nalgorithm: qlearning\nmethod: tpe\ncount: 12\nseed: 5\nepisodes: 500\n"
      "seeds: [1, 2]\nparameters:\n  alpha: {log_uniform: [0.01, 1.0]}\n"
      "  gamma: {uniform: [0.8, 1.0]}\n  bins: 12\n  max_steps: 1000\n";
  text += by_eval ? "  eval_every: 100\n  eval_episodes: 5\ntpe: {batch: 4, metric: eval}\n"
                  : "tpe: {batch: 4}\n";
  std::ofstream(spec_path) << text;
  const test::CommandResult run = test::RunMcsweep({"run", spec_path, "--db", db});
  ASSERT_EQ(run.exit_code, 0) << run.err;

  auto store = ResultsReader::Open(db);
  ASSERT_TRUE(store.ok()) << store.status().message();
  auto jobs = (*store)->Results(1);
  ASSERT_TRUE(jobs.ok());
  ASSERT_EQ(jobs->size(), 24u);
  const Objective metric = (*store)->Objectives(1)->front();
  ASSERT_EQ(metric.kind, by_eval ? Objective::Kind::kEval : Objective::Kind::kReward);
  if (by_eval) {  // the sweep tells the metrics apart: ranking by the other one would show
    const auto by_reward = ScoreConfigurations(*(*store)->Results(1, {}, Objective()), Objective());
    const auto evaluated = ScoreConfigurations(*jobs, metric);
    ASSERT_NE(by_reward[BestFirst(by_reward).front()].params_json,
              evaluated[BestFirst(evaluated).front()].params_json);
  }

  // The search's history, as its batches learnt from it.
  auto spec = ParseSweepSpec(text, spec_path, RegisteredAlgorithms());
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  auto sweep_jobs = (*store)->SweepJobs(1);
  ASSERT_TRUE(sweep_jobs.ok());
  auto searched = ScoreSearch(**store, *sweep_jobs, *spec);
  ASSERT_TRUE(searched.ok());
  const std::string search_best = (*searched)[BestFirst(*searched).front()].params_json;

  // results --by-config: its first row.
  const Json by_config = Json::parse(FormatByConfig(*jobs, "json", {}, metric, 1));
  ASSERT_EQ(by_config.size(), 1u);
  const std::string results_best = by_config[0]["params"].dump();

  // The report: the one configuration it draws with --max-curves 1.
  ReportData data;
  data.jobs = *jobs;
  data.objectives = {metric};
  ReportOptions options;
  options.max_curves = 1;
  ASSERT_TRUE(
      LoadRuns([&](int64_t job) { return (*store)->Episodes(job); }, options, 1 << 20, &data).ok());
  const std::vector<int64_t> drawn = JobsToDraw(data, options);
  ASSERT_EQ(drawn.size(), 2u);  // its two seeds
  const std::string report_best = ParamsOf(*jobs, drawn[0]);
  EXPECT_EQ(ParamsOf(*jobs, drawn[1]), report_best);

  // The dashboard's reply: the first of its ranking, which the page draws first.
  const HttpReply reply = HandleDashboardRequest(db, "/api/sweeps/1", {});
  ASSERT_EQ(reply.status, 200) << reply.body;
  const Json sweep = Json::parse(reply.body);
  ASSERT_EQ(sweep["search"]["objective"]["metric"], metric.MetricName());
  // Its log axes are the file's, as the report's are (LogScaleParameters).
  EXPECT_EQ(sweep["spec"]["log_params"], Json(LogScaleParameters(*spec)));
  EXPECT_EQ(sweep["spec"]["log_params"], Json::array({"alpha"}));
  EXPECT_EQ(sweep["spec"]["method"], "tpe");
  ASSERT_EQ(sweep["search"]["best_first"].size(), 12u);
  const std::string dashboard_best =
      ParamsOf(*jobs, sweep["search"]["best_first"][0][0].get<int64_t>());

  EXPECT_EQ(Json::parse(search_best), Json::parse(results_best));
  EXPECT_EQ(report_best, search_best);
  EXPECT_EQ(dashboard_best, search_best);
  // And the search's scores are the ones results prints: the same figure for each configuration.
  const std::vector<ConfigScore> client = ScoreConfigurations(*jobs, metric);
  ASSERT_EQ(client.size(), searched->size());
  for (size_t i = 0; i < client.size(); ++i) {
    EXPECT_EQ(client[i].params_json, (*searched)[i].params_json);
    EXPECT_NEAR(client[i].score, (*searched)[i].score, 1e-9) << client[i].params_json;
  }
}

// A program whose reward and metric disagree: reward x (higher x better by reward), distance
// |x - 3|. A sweep minimising distance, under successive halving on the same objective, names
// x = 3 best in every view: by-config, history, sort, best, the report and the dashboard; by
// reward (`--metric reward`) it would be x = 8.
TEST(ObjectiveAgreementTest, AProgramsMinimisedMetricRanksEveryView) {
  test::TempDir dir;
  const std::string program = (dir.path() / "disagree.sh").string();
  std::ofstream(program) << R"(read -r job
x=$(printf '%s\n' "$job" | sed -n 's/.*"x": *\([0-9.]*\).*/\1/p')
seed=$(printf '%s\n' "$job" | sed -n 's/.*"seed": *\([0-9]*\).*/\1/p')
awk -v x="$x" -v seed="$seed" 'BEGIN { for (i = 0; i < 27; i++) {
  d = x > 3 ? x - 3 : 3 - x
  printf "{\"episode\": %d, \"reward\": %.17g, \"steps\": 1, \"metrics\": {\"distance\": %.17g}}\n", i, x + seed / 1000, d + seed / 1e6
  fflush() } }'
)";
  const std::string spec_path = (dir.path() / "objective.yaml").string();
  const std::string db = (dir.path() / "objective.db").string();
  std::ofstream(spec_path)
      << "name: objective\nalgorithm: program\nprogram: disagree\nepisodes: 27\nseeds: [1, 2]\n"
         "objective: {metric: distance, mode: min}\nscheduler: {type: successive_halving}\n"
         "parameters:\n  x: [0, 1, 3, 5, 8, 2, 4, 6, 7]\n";
  const test::CommandResult run =
      test::RunMcsweep({"run", spec_path, "--db", db, "--program", "disagree=sh " + program});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto x_of = [](const std::string& params) { return ParamText(params, "x"); };

  // results --by-config: x = 3 first, the header says by what and which way.
  const auto by_config = test::RunMcsweep({"results", "--db", db, "--by-config"});
  ASSERT_EQ(by_config.exit_code, 0) << by_config.err;
  EXPECT_EQ(test::Lines(by_config.out)[0],
            "ranked by mean final_distance over seeds, lowest first (each job's mean distance of "
            "its last 100 episodes); stopped or unfinished configurations after finished ones");
  EXPECT_NE(test::Lines(by_config.out)[1].find("seeds  mean final_distance  95% interval"),
            std::string::npos)
      << by_config.out;
  EXPECT_EQ(test::Lines(by_config.out)[2].substr(0, 8), "3  done ") << by_config.out;
  // The halving stopped the far ones by distance, not by reward: x = 8 is among them.
  EXPECT_NE(by_config.out.find("8  stopped"), std::string::npos) << by_config.out;
  const auto by_reward =
      test::RunMcsweep({"results", "--db", db, "--by-config", "--metric", "reward"});
  ASSERT_EQ(by_reward.exit_code, 0) << by_reward.err;
  EXPECT_NE(test::Lines(by_reward.out)[0].find("final_ma100"), std::string::npos);
  // Among the finished ones alone (the halving left x = 3 only): reward ranks it still first.
  const auto unknown = test::RunMcsweep({"results", "--db", db, "--by-config", "--metric", "loss"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("--metric loss: not a metric of these jobs; expected one of auto, "
                             "reward, eval, steps, env_steps, distance"),
            std::string::npos)
      << unknown.err;

  // --history: the best so far ends at x = 3's distance.
  const auto history = test::RunMcsweep({"results", "--db", db, "--history", "--format", "json"});
  ASSERT_EQ(history.exit_code, 0) << history.err;
  const Json trials = Json::parse(history.out);
  ASSERT_EQ(trials.size(), 9u);
  EXPECT_EQ(trials.back()["best_so_far"].get<double>(), trials[2]["score"].get<double>());
  EXPECT_EQ(trials[2]["x"].get<double>(), 3);

  // --sort by the objective's column: the lowest first.
  const auto sorted = test::RunMcsweep({"results", "--db", db, "--sort", "final_distance"});
  ASSERT_EQ(sorted.exit_code, 0) << sorted.err;
  std::istringstream first_row(test::Lines(sorted.out)[1]);
  std::string job_column, x_column;
  first_row >> job_column >> x_column;
  EXPECT_EQ(x_column, "3") << sorted.out;

  // best: x = 3, and its file keeps the objective.
  const auto best = test::RunMcsweep({"best", "--db", db});
  ASSERT_EQ(best.exit_code, 0) << best.err;
  EXPECT_NE(best.out.find("\n  x: 3\n"), std::string::npos) << best.out;
  EXPECT_NE(
      best.out.find("objective: {metric: distance, mode: min, window: 100, over_seeds: mean}"),
      std::string::npos)
      << best.out;

  // The report: its summary's first row, and its heading.
  auto store = ResultsReader::Open(db);
  ASSERT_TRUE(store.ok());
  ReportData data;
  data.jobs = *(*store)->Results(1);
  data.objectives = *(*store)->Objectives(1);
  ReportOptions options;
  options.max_curves = 1;
  ASSERT_TRUE(
      LoadRuns([&](int64_t job) { return (*store)->Episodes(job); }, options, 1 << 20, &data).ok());
  const std::vector<int64_t> drawn = JobsToDraw(data, options);
  ASSERT_EQ(drawn.size(), 2u);
  EXPECT_EQ(x_of(ParamsOf(data.jobs, drawn[0])), "3");
  const std::string html = BuildReport(data, options);
  EXPECT_NE(html.find("<th>distance (last 100, lower is better)</th>"), std::string::npos);

  // The dashboard's reply ranks the same.
  const HttpReply reply = HandleDashboardRequest(db, "/api/sweeps/1", {});
  ASSERT_EQ(reply.status, 200) << reply.body;
  const Json sweep = Json::parse(reply.body);
  EXPECT_TRUE(sweep["search"]["objective"]["minimize"].get<bool>());
  EXPECT_EQ(sweep["search"]["objective"]["column"], "final_distance");
  EXPECT_EQ(x_of(ParamsOf(data.jobs, sweep["search"]["best_first"][0][0].get<int64_t>())), "3");
}

// A population-based training sweep: results --by-config, the report, the dashboard and the
// lineage's final scores name the same member best, by the objective (the members' last
// configurations, their seeds together).
TEST(ObjectiveAgreementTest, APbtSweepsViewsNameTheSameMemberBest) {
  test::TempDir dir;
  const std::string spec_path = (dir.path() / "pbt.yaml").string();
  const std::string db = (dir.path() / "pbt.db").string();
  std::ofstream(spec_path)
      << "name: pbt\nalgorithm: qlearning\nepisodes: 200\nmax_steps: 2000\nseeds: [1, 2]\n"
         "seed: 5\nmethod: pbt\nparameters:\n  alpha: {uniform: [0.05, 0.9]}\n"
         "pbt:\n  population: 4\n  interval: 50\n  window: 20\n  mutations:\n"
         "    alpha: {uniform: [0.05, 0.9]}\n    gamma: [0.9, 0.95, 0.99]\n";
  const test::CommandResult run = test::RunMcsweep({"run", spec_path, "--db", db});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  auto store = ResultsReader::Open(db);
  ASSERT_TRUE(store.ok());
  const std::vector<JobResult> jobs = *(*store)->Results(1);
  const std::vector<Objective> objectives = *(*store)->Objectives(1);
  const auto by_config =
      test::RunMcsweep({"results", "--db", db, "--by-config", "--format", "json"});
  ASSERT_EQ(by_config.exit_code, 0) << by_config.err;
  const std::string results_best = Json::parse(by_config.out)[0]["params"].dump();
  // The lineage's best member by its final score, and its configuration.
  const std::map<int64_t, double> finals =
      MemberFinals(*(*store)->Lineage(1), jobs, objectives.front());
  ASSERT_EQ(finals.size(), 4u);
  int64_t best_member = finals.begin()->first;
  for (const auto& [member, score] : finals) {
    if (objectives.front().Better(score, finals.at(best_member))) best_member = member;
  }
  std::string lineage_best;
  for (const LineageStep& s : *(*store)->Lineage(1)) {
    if (s.member == best_member) lineage_best = ParamsOf(jobs, s.job_id);
  }
  ReportData data;
  data.jobs = jobs;
  data.objectives = objectives;
  ReportOptions options;
  options.max_curves = 1;
  ASSERT_TRUE(
      LoadRuns([&](int64_t job) { return (*store)->Episodes(job); }, options, 1 << 20, &data).ok());
  const std::string report_best = ParamsOf(jobs, JobsToDraw(data, options).at(0));
  const HttpReply reply = HandleDashboardRequest(db, "/api/sweeps/1", {});
  ASSERT_EQ(reply.status, 200) << reply.body;
  const std::string dashboard_best =
      ParamsOf(jobs, Json::parse(reply.body)["search"]["best_first"][0][0].get<int64_t>());
  EXPECT_EQ(Json::parse(report_best), Json::parse(results_best));
  EXPECT_EQ(dashboard_best, report_best);
  EXPECT_EQ(lineage_best, report_best);
}

INSTANTIATE_TEST_SUITE_P(ByRewardAndByEvaluation, ScoreAgreementTest, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "ByEval" : "ByReward"; });

}  // namespace
}  // namespace mcsweep
