// BuildReport on hand-made sweeps whose scores are known: which configurations are drawn, how the
// curves are faceted, and the order of the summary.
#include "client/report/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "client/report/svg_plot.h"
#include "common/score.h"
#include "common/text.h"
#include "tests/testutil.h"

namespace mcsweep {
namespace {

using test::Count;

// What a database gives of each job's episodes (the mean of its last 100, its last evaluation),
// from `data`'s episodes: the figures the report ranks configurations by.
void Rescore(ReportData* data) {
  for (JobResult& job : data->jobs) {
    const auto it = data->episodes.find(job.job_id);
    if (it == data->episodes.end()) continue;
    const std::vector<EpisodeResult>& rows = it->second;
    const size_t from = rows.size() > 100 ? rows.size() - 100 : 0;
    double sum = 0;
    for (size_t i = from; i < rows.size(); ++i) sum += rows[i].total_reward;
    job.final_moving_average = rows.empty() ? NAN : sum / static_cast<double>(rows.size() - from);
    job.last_eval = NAN;
    for (const EpisodeResult& r : rows) {
      if (!std::isnan(r.eval_reward)) job.last_eval = r.eval_reward;
    }
    const bool eval = data->objectives.front().kind == Objective::Kind::kEval;
    job.scores = {eval ? job.last_eval : job.final_moving_average};
  }
}

// One job per entry of `params` (a JSON object), with `episodes` episodes all scoring `score`.
ReportData Sweep(const std::vector<std::pair<std::string, double>>& params, int episodes) {
  ReportData data;
  data.sweep.sweep_id = 1;
  data.sweep.name = "hand-made";
  data.sweep.algorithm = "qlearning";
  int64_t id = 0;
  for (const auto& [json, score] : params) {
    JobResult job;
    job.job_id = ++id;
    job.params_json = json;
    job.seed = 1;
    job.status = JobStatus::kDone;
    job.episodes = episodes;
    data.jobs.push_back(job);
    for (int e = 0; e < episodes; ++e) {
      EpisodeResult row;
      row.episode = e;
      row.total_reward = score;
      row.steps = 100;
      row.eval_reward = NAN;
      data.episodes[job.job_id].push_back(row);
    }
    data.sweep.done += 1;
    data.sweep.episodes_stored += episodes;
  }
  Rescore(&data);
  return data;
}

// The page without its closing search section (history and importance, tested on their own).
// The page before its parallel coordinates, search history and importance.
std::string WithoutSearch(const std::string& html) {
  return html.substr(0, std::min({html.find("<h2>Parameters and score</h2>"),
                                  html.find("<h2>Search</h2>"), html.find("<h2>Importance</h2>")}));
}

TEST(BuildReportTest, DrawsOnlyTheBestConfigurationsAndListsAllInTheSummary) {
  std::vector<std::pair<std::string, double>> params;
  for (int k = 1; k <= 15; ++k) {
    // alpha = 0.01 ... 0.15; the score falls with alpha but for alpha = 0.02, the best.
    params.push_back({"{\"alpha\":0." + std::string(k < 10 ? "0" : "") + std::to_string(k) + "}",
                      k == 2 ? 0.0 : -10.0 * k});
  }
  ReportOptions options;
  options.max_curves = 10;
  const std::string html = WithoutSearch(BuildReport(Sweep(params, 20), options));
  EXPECT_NE(html.find("the 10 best of 15 configurations"), std::string::npos);
  // The legend names the ten drawn: alpha 0.01 to 0.10, the best of them 0.02.
  EXPECT_EQ(Count(html, "class=\"legend\""), 10u);
  EXPECT_NE(html.find(">alpha = 0.02</text>"), std::string::npos);
  EXPECT_NE(html.find(">alpha = 0.1</text>"), std::string::npos);  // parameters as JSON writes them
  EXPECT_EQ(html.find(">alpha = 0.11</text>"), std::string::npos);
  EXPECT_EQ(html.find(">alpha = 0.15</text>"), std::string::npos);
  // Ten faint runs and ten bold means: one series each (one seed, so no band).
  EXPECT_EQ(Count(html, "class=\"series\""), 20u);
  // The summary has all fifteen, the best first and the worst last.
  const size_t table = html.find("<table>");
  ASSERT_NE(table, std::string::npos);
  EXPECT_EQ(Count(html.substr(table), "<tr>"), 16u);  // a header and fifteen rows
  const size_t best = html.find("<td class=\"l\">0.02</td>", table);
  const size_t second = html.find("<td class=\"l\">0.01</td>", table);
  const size_t worst = html.find("<td class=\"l\">0.15</td>", table);
  EXPECT_LT(best, second);
  EXPECT_LT(second, worst);
  EXPECT_NE(worst, std::string::npos);

  // Hovering names what is under the pointer: a run with its seed, a mean, a point's score.
  EXPECT_NE(html.find("<title>alpha = 0.02, seed 1</title>"), std::string::npos);
  EXPECT_NE(html.find("<title>alpha = 0.02: mean of 1 run, final score 0.0</title>"),
            std::string::npos);
  EXPECT_NE(html.find("<title>alpha = 0.15: -150.0 over 1 seed</title>"), std::string::npos);

  // With room for all, all are drawn and nothing is said.
  options.max_curves = 15;
  const std::string all = WithoutSearch(BuildReport(Sweep(params, 20), options));
  EXPECT_EQ(all.find("best of"), std::string::npos);
  EXPECT_EQ(Count(all, "class=\"legend\""), 15u);
}

TEST(BuildReportTest, FacetsByTheFirstParameterOnlyWhenItHasFewValues) {
  std::vector<std::pair<std::string, double>> grid;
  for (const char* alpha : {"0.1", "0.5", "0.9"}) {
    for (const char* gamma : {"0.9", "1.0"}) {
      grid.push_back({std::string("{\"alpha\":") + alpha + ",\"gamma\":" + gamma + "}", -100});
    }
  }
  const std::string faceted = WithoutSearch(BuildReport(Sweep(grid, 5), ReportOptions{}));
  EXPECT_NE(faceted.find("Total reward per episode, alpha = 0.1<"), std::string::npos);
  EXPECT_NE(faceted.find("Total reward per episode, alpha = 0.9<"), std::string::npos);
  EXPECT_EQ(Count(faceted, "Total reward per episode"), 3u);
  const std::string curves = faceted.substr(0, faceted.find("<h2>Summary"));
  EXPECT_EQ(Count(curves, ">gamma = 0.9</text>"), 3u);  // the legend inside each facet
  EXPECT_EQ(faceted.find(">alpha = 0.1, gamma = 0.9</text>"), std::string::npos);

  // In the sensitivity plots the points are coloured by the other parameter, named in a legend,
  // and those at one x set side by side: twelve circles (six per plot) at twelve places.
  EXPECT_EQ(Count(faceted, ">gamma = 0.9</text>"), 3u + 1u);
  EXPECT_EQ(Count(faceted, ">alpha = 0.5</text>"), 1u);
  std::set<std::string> places;
  size_t circles = 0;
  for (size_t at = faceted.find("<circle"); at != std::string::npos;
       at = faceted.find("<circle", at + 1)) {
    const size_t cx = faceted.find("cx=", at);
    places.insert(faceted.substr(cx, faceted.find(" r=", cx) - cx));
    ++circles;
  }
  EXPECT_EQ(circles, 12u);
  EXPECT_EQ(places.size(), 12u);

  // Chosen: by gamma, two plots whose legends name alpha; or none, one plot naming both.
  ReportOptions by_gamma;
  by_gamma.facet_by = "gamma";
  const std::string g = BuildReport(Sweep(grid, 5), by_gamma);
  EXPECT_EQ(Count(g, "Total reward per episode"), 2u);
  EXPECT_NE(g.find("Total reward per episode, gamma = 1.0<"), std::string::npos);
  EXPECT_EQ(Count(g.substr(0, g.find("<h2>Summary")), ">alpha = 0.5</text>"), 2u);
  ReportOptions none;
  none.facet_by = "none";
  const std::string n = BuildReport(Sweep(grid, 5), none);
  EXPECT_EQ(Count(n, "Total reward per episode"), 1u);
  EXPECT_NE(n.find(">alpha = 0.5, gamma = 1.0</text>"), std::string::npos);

  // A random search: every configuration has its own alpha, so one plot (of the best ten).
  std::vector<std::pair<std::string, double>> random;
  for (int k = 0; k < 30; ++k) {
    random.push_back({"{\"alpha\":0." + std::to_string(100 + k) + ",\"gamma\":0." +
                          std::to_string(900 + k % 7) + "}",
                      -static_cast<double>(k)});
  }
  const std::string one = BuildReport(Sweep(random, 5), ReportOptions{});
  EXPECT_EQ(Count(one, "Total reward per episode"), 1u);
  EXPECT_NE(one.find("the 10 best of 30"), std::string::npos);
  EXPECT_EQ(Count(one.substr(0, one.find("<h2>Summary")), "class=\"legend\""), 10u);
  EXPECT_NE(one.find(">alpha = 0.1, gamma = 0.9</text>"), std::string::npos);  // the best
}

// The paper's figures 3b and 4b exist because one collapsed run squashes every other curve.
// Means over decades (a configuration that never reaches the goal): a log axis of the reward's
// size, said so. Else the axis fits the means and says what it cuts off. Bands keep to what a
// reward can be; the header counts every state.
TEST(BuildReportTest, OneCollapsedRunNeitherSquashesTheCurvesNorHidesThatItIsCutOff) {
  ReportData data =
      Sweep({{"{\"alpha\":0.1}", -150}, {"{\"alpha\":0.1}", -160}, {"{\"alpha\":0.5}", -300}}, 50);
  data.jobs[1].seed = 2;
  for (EpisodeResult& e : data.episodes[2]) e.total_reward = -25000;  // seed 2 collapsed
  Rescore(&data);
  data.reward_min = -25000;
  data.reward_max = -1;
  data.sweep.cancelled = 2;
  const std::string html = WithoutSearch(BuildReport(data, ReportOptions{}));
  const std::string curves = html.substr(0, html.find("<h2>Summary"));
  EXPECT_NE(curves.find("Log scale of the reward's size: the means span -12,575 to -300."),
            std::string::npos)
      << curves;
  EXPECT_NE(curves.find(">-1,000<"), std::string::npos) << curves;
  EXPECT_NE(curves.find(">-10,000<"), std::string::npos) << curves;
  EXPECT_NE(html.find("cut to the rewards an episode can have, -25,000 to -1"), std::string::npos);
  EXPECT_NE(html.find("(3 done, 2 cancelled, 0 failed, 0 unfinished)"), std::string::npos);
  // The sensitivity interval (-12,575 +- 158,000 over two seeds) stops at the bounds.
  const std::string sensitivity = html.substr(html.find("<h2>Sensitivity"));
  EXPECT_EQ(sensitivity.find("0,000<"), std::string::npos) << sensitivity;

  // Nine seeds at -150 and one at -2,000: the means span less than a decade, so a linear axis
  // that fits them, and the one run below it is cut off and said to be.
  std::vector<std::pair<std::string, double>> ten;
  for (int seed = 1; seed <= 10; ++seed)
    ten.push_back({"{\"alpha\":0.1}", seed < 10 ? -150 : -2000});
  ten.push_back({"{\"alpha\":0.5}", -160});
  ReportData linear = Sweep(ten, 50);
  for (int i = 0; i < 10; ++i) linear.jobs[i].seed = i + 1;
  const std::string plain = WithoutSearch(BuildReport(linear, ReportOptions{}));
  EXPECT_NE(plain.find("The y axis fits the means; 1 line goes beyond it (lowest -2,000) and is "
                       "cut off there."),
            std::string::npos)
      << plain.substr(0, 4000);
  EXPECT_EQ(plain.find("Log scale"), std::string::npos);
}

TEST(BuildReportTest, ALogUniformParameterGetsALogAxisAndShortLabels) {
  std::vector<std::pair<std::string, double>> search;
  for (int k = 0; k < 6; ++k) {
    const double lr = 0.00014713837050964206 * std::pow(10.0, k * 0.5);
    search.push_back({"{\"lr\":" + FormatDouble(lr) + "}", -100.0 - k});
  }
  const std::string html = WithoutSearch(BuildReport(Sweep(search, 5), ReportOptions{}));
  EXPECT_NE(html.find("lr (log scale)"), std::string::npos);
  EXPECT_NE(html.find(">lr = 1.47e-4</text>"), std::string::npos) << html.substr(0, 3000);
  EXPECT_NE(html.find(">1.47e-4</td>"), std::string::npos);
}

// With the sweep's file at hand its log axes are those of LogScaleParameters, whatever the values
// span; without it, the values decide (over two decades).
TEST(BuildReportTest, TheSweepFileDecidesTheLogAxesWhereThereIsOne) {
  std::vector<std::pair<std::string, double>> search;
  for (int k = 0; k < 6; ++k) {
    search.push_back({"{\"lr\":" + FormatDouble(0.001 * (1 + k)) +
                          ",\"x\":" + FormatDouble(0.001 * std::pow(10.0, k)) + "}",
                      -100.0 - k});
  }
  ReportData data = Sweep(search, 5);
  const std::string by_values = WithoutSearch(BuildReport(data, ReportOptions{}));
  EXPECT_EQ(by_values.find("lr (log scale)"), std::string::npos);  // 0.001 to 0.006
  EXPECT_NE(by_values.find("x (log scale)"), std::string::npos);   // 0.001 to 100
  data.log_params = std::vector<std::string>{"lr"};  // lr drawn log_uniform, x a linear grid
  const std::string by_file = WithoutSearch(BuildReport(data, ReportOptions{}));
  EXPECT_NE(by_file.find("lr (log scale)"), std::string::npos);
  EXPECT_EQ(by_file.find("x (log scale)"), std::string::npos);
}

TEST(BuildReportTest, ASearchOfFiveOrMoreConfigurationsShowsItsHistoryAndImportance) {
  // Scores -50, -10, -30, -5, -40 in the order tried: the best so far -50, -10, -10, -5, -5.
  const std::vector<std::pair<std::string, double>> tried = {{"{\"alpha\":0.1,\"bins\":10}", -50},
                                                             {"{\"alpha\":0.5,\"bins\":10}", -10},
                                                             {"{\"alpha\":0.2,\"bins\":20}", -30},
                                                             {"{\"alpha\":0.6,\"bins\":20}", -5},
                                                             {"{\"alpha\":0.3,\"bins\":30}", -40}};
  const std::string html = BuildReport(Sweep(tried, 10), ReportOptions{});
  const size_t search = html.find("<h2>Search</h2>");
  ASSERT_NE(search, std::string::npos);
  const std::string section = html.substr(search);
  EXPECT_NE(section.find("<title>configuration 4 (job 4): -5.0</title>"), std::string::npos);
  EXPECT_EQ(Count(section, "<circle"), 5u);
  EXPECT_NE(section.find(">best so far</text>"), std::string::npos);
  // alpha orders the scores (0.1 < 0.2 < 0.3 < 0.5 < 0.6 give -50 -30 -40 -10 -5) better than
  // bins; both are listed, most important first.
  EXPECT_LT(section.find("<td class=\"l\">alpha</td>"), section.find("<td class=\"l\">bins</td>"));
  // Four configurations are not a search.
  const std::string small =
      BuildReport(Sweep({tried.begin(), tried.begin() + 4}, 10), ReportOptions{});
  EXPECT_EQ(small.find("<h2>Search</h2>"), std::string::npos);
}

// Evaluated, the search is scored as `metric: eval` searches rank: by the last evaluation.
TEST(BuildReportTest, AnEvaluatedSearchIsScoredByItsLastEvaluations) {
  std::vector<std::pair<std::string, double>> tried;
  for (int k = 0; k < 5; ++k) tried.push_back({"{\"alpha\":0." + std::to_string(k + 1) + "}", -50});
  ReportData data = Sweep(tried, 10);
  data.search = true;  // a random search's file
  for (int64_t job = 1; job <= 5; ++job) data.episodes[job].back().eval_reward = -100.0 - job;
  data.objectives = {ObjectiveOf(Objective::Kind::kEval)};
  Rescore(&data);
  const std::string html = BuildReport(data, ReportOptions{});
  const std::string section = html.substr(html.find("<h2>Search</h2>"));
  EXPECT_NE(section.find("<title>configuration 3 (job 3): -103.0</title>"), std::string::npos);
  EXPECT_NE(section.find("its greedy evaluation"), std::string::npos);
  // Ranked by reward, the same sweep reads its final scores.
  data.objectives = {Objective()};
  Rescore(&data);
  const std::string mixed = BuildReport(data, ReportOptions{});
  const std::string by_reward = mixed.substr(mixed.find("<h2>Search</h2>"));
  EXPECT_NE(by_reward.find("<title>configuration 3 (job 3): -50.0</title>"), std::string::npos);
  EXPECT_NE(by_reward.find("its final score"), std::string::npos);
}

// Two objectives: the Objectives section draws every configuration scored under both, names
// each point's configuration, and joins front 0 with the pick best gives it; one objective has
// no such section.
TEST(BuildReportTest, TwoObjectivesDrawTheFrontWithEachPointsPick) {
  ReportData data = Sweep(
      {{"{\"alpha\":0.1}", -100.0}, {"{\"alpha\":0.2}", -150.0}, {"{\"alpha\":0.3}", -200.0}}, 10);
  EXPECT_EQ(BuildReport(data, ReportOptions{}).find("<h2>Objectives</h2>"), std::string::npos);
  data.objectives = {Objective(), ObjectiveOf(Objective::Kind::kEnvSteps, "", true)};
  // Costs: alpha 0.1 the best reward at the highest cost, 0.2 cheaper, 0.3 dominated by 0.2.
  const double costs[] = {5000, 3000, 4000};
  for (size_t i = 0; i < data.jobs.size(); ++i) {
    data.jobs[i].scores = {data.jobs[i].final_moving_average, costs[i]};
  }
  const std::string html = BuildReport(data, ReportOptions{});
  const size_t at = html.find("<h2>Objectives</h2>");
  ASSERT_NE(at, std::string::npos);
  const std::string section = html.substr(at, html.find("</svg>", at) - at);
  EXPECT_NE(section.find(
                "alpha = 0.1: final_ma100 -100.0, env_steps 5000.0 (front; mcsweep best --pick 1)"),
            std::string::npos)
      << section;
  EXPECT_NE(section.find(
                "alpha = 0.2: final_ma100 -150.0, env_steps 3000.0 (front; mcsweep best --pick 2)"),
            std::string::npos);
  EXPECT_NE(section.find("alpha = 0.3: final_ma100 -200.0, env_steps 4000.0 (front 1)"),
            std::string::npos);
  EXPECT_NE(section.find("2 of 3 configurations on the front"), std::string::npos);
  EXPECT_EQ(Count(section, "class=\"series\""), 1u);  // front 0 joined
}

TEST(BuildReportTest, AFailedJobWithoutEpisodesIsListedAndPlotsNothing) {
  ReportData data = Sweep({{"{\"alpha\":0.1}", -50.0}, {"{\"alpha\":0.2}", -60.0}}, 10);
  data.jobs[1].status = JobStatus::kFailed;
  data.sweep.done = 1;
  data.sweep.failed = 1;
  data.episodes.erase(data.jobs[1].job_id);
  const std::string html = BuildReport(data, ReportOptions{});
  EXPECT_EQ(Count(html, "class=\"series\""), 2u);  // the good job's run and its mean
  EXPECT_NE(html.find("1 failed"), std::string::npos);
  EXPECT_NE(html.find("<td>0</td><td>&mdash;</td>"), std::string::npos);  // no seeds, no score
  EXPECT_EQ(html.find("nan"), std::string::npos);
  EXPECT_EQ(html.find("&amp;mdash;"), std::string::npos);
  EXPECT_NE(html.find("2 jobs (1 done, 1 failed"), std::string::npos);
  EXPECT_NE(html.find("2 configurations;"), std::string::npos);
  const std::string one = BuildReport(Sweep({{"{\"alpha\":0.1}", -50.0}}, 10), ReportOptions{});
  EXPECT_NE(one.find("1 job (1 done"), std::string::npos);
  EXPECT_NE(one.find("1 configuration;"), std::string::npos);
}

TEST(BuildReportTest, AStoppedRunIsDrawnToWhereItStoppedAndMarkedThere) {
  ReportData data = Sweep({{"{\"alpha\":0.1}", -50.0}, {"{\"alpha\":0.2}", -60.0}}, 10);
  data.jobs[1].status = JobStatus::kStopped;
  data.jobs[1].episodes = 4;
  data.jobs[1].error = "successive_halving: rung 1 (episode 4): ranked 2 of 2";
  data.episodes[2].resize(4);
  Rescore(&data);
  data.sweep.done = 1;
  data.sweep.stopped = 1;
  const std::string html = BuildReport(data, ReportOptions{});
  EXPECT_NE(html.find("2 jobs (1 done, 1 stopped early by the scheduler, 0 failed"),
            std::string::npos);
  EXPECT_NE(html.find("ending in a dot where the scheduler stopped it"), std::string::npos);
  EXPECT_NE(html.find("alpha = 0.2, seed 1: stopped after 4 episodes (successive_halving: rung 1 "
                      "(episode 4): ranked 2 of 2)"),
            std::string::npos);
  EXPECT_EQ(Count(html, "stopped after "), 1u) << "only the stopped run is marked";
  EXPECT_NE(html.find("1 stopped at 4</td>"), std::string::npos);
  // Without a stopped job, nothing of it.
  const std::string plain = BuildReport(Sweep({{"{\"alpha\":0.1}", -50.0}}, 10), ReportOptions{});
  for (const char* mark : {"stopped after", "stopped at", "stopped early", "scheduler"}) {
    EXPECT_EQ(plain.find(mark), std::string::npos) << mark;
  }
}

// What RunReport does for a big sweep: every run summarised, episodes kept for the drawn ones only.
// The report is the same, byte for byte.
TEST(BuildReportTest, SummariesAndTheDrawnRunsGiveTheSameReportAsEveryEpisode) {
  std::vector<std::pair<std::string, double>> params;
  for (int k = 1; k <= 15; ++k) {
    params.push_back(
        {"{\"alpha\":0." + std::string(k < 10 ? "0" : "") + std::to_string(k) + "}", -10.0 * k});
  }
  ReportData full = Sweep(params, 150);
  for (auto& [job, rows] : full.episodes) {  // some variety: goals, evaluations, a late dip
    for (EpisodeResult& r : rows) {
      r.reached_goal = (r.episode + job) % 3 == 0;
      r.total_reward += static_cast<double>((r.episode * 7 + job) % 11);
      r.seconds = 0.001 * static_cast<double>(job);
      if (r.episode % 50 == 49) r.eval_reward = -static_cast<double>(r.episode);
    }
  }
  Rescore(&full);
  ReportOptions options;
  options.window = 40;
  options.zoom_from = 60;
  const std::vector<int64_t> drawn = JobsToDraw(full, options);
  EXPECT_EQ(drawn, (std::vector<int64_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));  // the ten best

  ReportData lean;
  lean.sweep = full.sweep;
  lean.jobs = full.jobs;
  for (const auto& [job, rows] : full.episodes) {
    lean.summaries[job] = SummariseRun(rows, options.window);
  }
  for (const int64_t job : drawn) lean.episodes[job] = full.episodes[job];
  EXPECT_EQ(JobsToDraw(lean, options), drawn);
  EXPECT_EQ(BuildReport(lean, options), BuildReport(full, options));
}

// LoadRuns reads every job once while the episodes fit `keep_rows`; past that it reads the drawn
// runs again and keeps only theirs. Either way the report is the one of every episode.
TEST(BuildReportTest, LoadRunsReadsOnceWhenItFitsAndBoundsWhatItKeepsWhenNot) {
  std::vector<std::pair<std::string, double>> params;
  for (int k = 1; k <= 12; ++k) params.push_back({"{\"alpha\":" + std::to_string(k) + "}", -k});
  const ReportData full = Sweep(params, 30);
  ReportOptions options;
  options.max_curves = 4;
  for (const size_t keep_rows : {size_t{1000000}, size_t{0}}) {
    ReportData data;
    data.sweep = full.sweep;
    data.jobs = full.jobs;
    std::map<int64_t, int> reads;
    const Status s = LoadRuns(
        [&](int64_t job) -> StatusOr<std::vector<EpisodeResult>> {
          ++reads[job];
          return full.episodes.at(job);
        },
        options, keep_rows, &data);
    ASSERT_TRUE(s.ok()) << s.message();
    EXPECT_EQ(data.summaries.size(), 12u);
    EXPECT_EQ(data.episodes.size(), 4u) << "only the drawn runs are kept";
    for (const auto& [job, n] : reads) {
      const bool drawn = data.episodes.count(job) > 0;
      EXPECT_EQ(n, keep_rows == 0 && drawn ? 2 : 1) << "job " << job << ", keep " << keep_rows;
    }
    EXPECT_EQ(BuildReport(data, options), BuildReport(full, options));
  }
  // A read that fails is the loader's failure.
  ReportData data;
  data.jobs = full.jobs;
  const Status failed = LoadRuns(
      [](int64_t) -> StatusOr<std::vector<EpisodeResult>> { return Status::IoError("gone"); },
      options, 0, &data);
  EXPECT_EQ(failed.message(), "gone");
}

TEST(BuildReportTest, StepsArePlottedWhenTheTrainerDeclaresThem) {
  ReportData data = Sweep({{"{\"alpha\":0.1}", -50.0}, {"{\"alpha\":0.2}", -60.0}}, 10);
  EXPECT_EQ(BuildReport(data, ReportOptions{}).find("Steps per episode"), std::string::npos);
  data.steps_curves = true;
  EXPECT_NE(BuildReport(data, ReportOptions{}).find("Steps per episode"), std::string::npos);
}

TEST(BuildReportTest, AProgramsMetricsArePlottedEachOnItsOwn) {
  ReportData data = Sweep({{"{\"lr\":0.1}", 10.0}, {"{\"lr\":0.2}", 20.0}}, 10);
  EXPECT_EQ(BuildReport(data, ReportOptions{}).find("(the program's metric)"), std::string::npos);
  EXPECT_NE(BuildReport(data, ReportOptions{}).find("<th>first goal episode</th>"),
            std::string::npos);
  data.sweep.algorithm = "program";
  for (auto& [job, rows] : data.episodes) {
    for (EpisodeResult& r : rows) {
      r.metrics = {{"entropy", 0.5 * static_cast<double>(job)}, {"loss", 1.0}};
    }
  }
  const std::string html = BuildReport(data, ReportOptions{});
  EXPECT_NE(html.find("entropy per episode (the program's metric)"), std::string::npos);
  EXPECT_NE(html.find("loss per episode (the program's metric)"), std::string::npos);
  // Each configuration's curve says where it ends: job 2's entropy is 1.0 throughout.
  EXPECT_NE(html.find("lr = 0.2: mean of 1 run, entropy 1.000 at the end"), std::string::npos);
  // Mountain Car's goal and greedy evaluations mean nothing for a program: not in its summary.
  EXPECT_EQ(html.find("first goal episode"), std::string::npos);
  EXPECT_EQ(html.find("greedy eval"), std::string::npos);
}

TEST(BuildReportTest,
     APbtSweepsConfigurationsAreItsMembersAndItDrawsNoSensitivityOfTheirLastParameters) {
  // Four members, one job each; members 1 and 3 drew the same parameters at their last
  // generation, so they share a row.
  ReportData data = Sweep({{R"({"alpha":0.342,"gamma":0.9})", -150},
                           {R"({"alpha":0.1,"gamma":0.99})", -200},
                           {R"({"alpha":0.342,"gamma":0.9})", -160},
                           {R"({"alpha":0.5,"gamma":0.95})", -300}},
                          120);
  for (int64_t member = 0; member < 4; ++member) {
    for (int64_t generation = 0; generation < 2; ++generation) {
      LineageStep s;
      s.sweep_id = 1;
      s.job_id = member + 1;
      s.member = member;
      s.generation = generation;
      s.episode = generation * 60;
      s.params_json = data.jobs[static_cast<size_t>(member)].params_json;
      s.score = -100.0 * static_cast<double>(member + 1);
      data.lineage.push_back(s);
    }
  }
  const std::string html = BuildReport(data, ReportOptions{});
  EXPECT_NE(html.find("3 members;"), std::string::npos);
  EXPECT_EQ(html.find("configurations;"), std::string::npos);
  // Legends and the summary name members, never the last parameters as if they trained them.
  EXPECT_NE(html.find("members 0, 2"), std::string::npos);
  EXPECT_NE(html.find("member 1"), std::string::npos);
  EXPECT_EQ(html.find("alpha = 0.342"), std::string::npos);
  EXPECT_NE(html.find("<th class=\"l\">member</th><th class=\"l\">alpha (last)</th>"),
            std::string::npos);
  // Nothing drawn against the last parameters: no sensitivity plot, axes or importance.
  EXPECT_NE(html.find("<h2>Sensitivity</h2>\n<p class=\"note\">None drawn"), std::string::npos);
  EXPECT_EQ(html.find("Final score against"), std::string::npos);
  EXPECT_EQ(html.find("<h2>Parameters and score</h2>"), std::string::npos);
  EXPECT_EQ(html.find("<h2>Importance</h2>"), std::string::npos);
  EXPECT_NE(html.find("<h2>Population-based training</h2>"), std::string::npos);
  // The same sweep without its lineage: configurations, labelled by their parameters.
  data.lineage.clear();
  const std::string plain = BuildReport(data, ReportOptions{});
  EXPECT_NE(plain.find("3 configurations;"), std::string::npos);
  EXPECT_NE(plain.find("alpha = 0.342"), std::string::npos);
}

TEST(BuildReportTest, SummariseRunTakesTheTailOfTheWindow) {
  std::vector<EpisodeResult> run(5);
  for (int i = 0; i < 5; ++i) {
    run[i].episode = i;
    run[i].total_reward = 10.0 * i;  // 0 10 20 30 40
    run[i].reached_goal = i >= 2;
    run[i].seconds = 0.5;
    run[i].eval_reward = i == 3 ? 7.0 : NAN;
  }
  const RunSummary s = SummariseRun(run, 2);
  EXPECT_EQ(s.episodes, 5);
  EXPECT_EQ(s.tail, 2);
  EXPECT_EQ(s.tail_goals, 2);
  EXPECT_EQ(s.first_goal, 2.0);
  EXPECT_EQ(s.last_eval, 7.0);
  EXPECT_DOUBLE_EQ(s.seconds, 2.5);
  EXPECT_EQ(SummariseRun({}, 100).tail, 0);
}

// A plain grid: no "order tried" (its order is the file's), importance by value (three values
// of alpha are three groups), a heading that states the ranking rule, and parallel coordinates
// with a log axis for a parameter whose values span decades.
TEST(BuildReportTest, AGridHasImportanceByValueAndParallelCoordinatesButNoSearchHistory) {
  std::vector<std::pair<std::string, double>> grid;
  for (const char* lr : {"0.0001", "0.001", "0.01"}) {
    for (const char* gamma : {"0.9", "0.99", "1.0"}) {
      grid.push_back({std::string("{\"lr\":") + lr + ",\"gamma\":" + gamma + "}",
                      -100.0 - 10 * std::string(lr).size() - std::string(gamma).size()});
    }
  }
  ReportData data = Sweep(grid, 10);
  data.search = false;
  data.log_params = std::vector<std::string>{"lr"};
  const std::string html = BuildReport(data, ReportOptions{});
  EXPECT_EQ(html.find("<h2>Search</h2>"), std::string::npos);
  EXPECT_EQ(html.find("order tried"), std::string::npos);
  const size_t importance = html.find("<h2>Importance</h2>");
  ASSERT_NE(importance, std::string::npos);
  // lr's three values set the score's hundreds apart, gamma's only its units.
  EXPECT_NE(html.find("<td class=\"l\">lr</td><td>0.997</td><td>3</td>", importance),
            std::string::npos)
      << html.substr(importance);
  EXPECT_NE(html.find("<td class=\"l\">gamma</td><td>0.003</td><td>3</td>", importance),
            std::string::npos);
  EXPECT_NE(
      html.find("<h2>Summary</h2>\n<p class=\"note\">Configurations " + RankingRule(Objective())),
      std::string::npos);
  const size_t parallel = html.find("<h2>Parameters and score</h2>");
  ASSERT_NE(parallel, std::string::npos);
  const std::string svg = html.substr(parallel, html.find("</svg>", parallel) - parallel);
  EXPECT_EQ(Count(svg, "<polyline"), 9u);  // a line per configuration
  EXPECT_NE(svg.find(">lr (log)</text>"), std::string::npos);
  EXPECT_NE(svg.find(">gamma</text>"), std::string::npos);
  EXPECT_NE(svg.find(">score</text>"), std::string::npos);
  // On the log axis 0.001 lies halfway between 0.0001 and 0.01: every line through lr = 0.001
  // crosses lr's axis (the second, at x 435) at the middle height (y 166 of 36..296).
  EXPECT_EQ(Count(svg, " 435.0,166.0 "), 3u) << svg;
}

// A search's stopped configurations are drawn orange in its history, as its caption says.
TEST(BuildReportTest, ASearchsStoppedConfigurationsAreOrangeAsTheCaptionSays) {
  std::vector<std::pair<std::string, double>> tried;
  for (int k = 0; k < 6; ++k)
    tried.push_back({"{\"alpha\":0." + std::to_string(k + 1) + "}", -50.0 - k});
  ReportData data = Sweep(tried, 10);
  data.search = true;
  data.jobs[2].status = JobStatus::kStopped;
  data.sweep.stopped = 1;
  const std::string html = BuildReport(data, ReportOptions{});
  const std::string section = html.substr(html.find("<h2>Search</h2>"));
  EXPECT_NE(section.find("orange: stopped early"), std::string::npos);
  EXPECT_EQ(Count(section, "fill=\"" + PaletteColor(3) + "\""), 1u) << section;
  EXPECT_EQ(PaletteColor(3), "#ff7f0e");  // orange
}

}  // namespace
}  // namespace mcsweep
