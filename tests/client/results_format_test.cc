#include "client/query/results_format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "client/progress.h"
#include "client/report/stats.h"
#include "common/text.h"
#include "tests/common/scored.h"

namespace mcsweep {
namespace {

std::vector<JobResult> TwoJobs() {
  JobResult a;
  a.job_id = 1;
  a.params_json = "{\"alpha\":0.25,\"gamma\":0.9,\"policy\":\"greedy\"}";
  a.seed = 1;
  a.status = JobStatus::kDone;
  a.episodes = 300;
  a.final_moving_average = -150.25;
  a.best_reward = -90;
  a.seconds = 0.5;
  a.attempts = 1;
  JobResult b = a;
  b.job_id = 2;
  b.params_json = "{\"alpha\":0.5,\"gamma\":0.9,\"policy\":\"greedy\"}";
  b.status = JobStatus::kQueued;
  b.episodes = 0;
  b.final_moving_average = std::nan("");
  b.best_reward = std::nan("");
  b.seconds = 0;
  return {a, b};
}

TEST(ResultsFormatTest, SweptParametersAreTheOnesThatDiffer) {
  EXPECT_EQ(SweptParameters(TwoJobs()), (std::vector<std::string>{"alpha"}));
}

TEST(ResultsFormatTest, TableShowsSweptParametersAndBlanksForMissingScores) {
  const std::string t = FormatResults(TwoJobs(), "table", Objective());
  EXPECT_EQ(t,
            "job  alpha  seed  status  episodes  final_ma100  best   seconds\n"
            "1    0.25   1     done    300       -150.2       -90.0  0.50\n"
            "2    0.5    1     queued  0                             0.00\n");
}

// Seeds of three configurations: (alpha 0.1) -100, -120, -110; (0.5) -300, -200; (0.9) none yet.
std::vector<JobResult> ThreeConfigs() {
  std::vector<JobResult> jobs;
  const auto add = [&](double alpha, int64_t seed, double score) {
    JobResult j;
    j.job_id = static_cast<int64_t>(jobs.size()) + 1;
    j.params_json = "{\"alpha\":" + FormatDouble(alpha) + ",\"gamma\":0.9}";
    j.seed = seed;
    j.status = std::isnan(score) ? JobStatus::kQueued : JobStatus::kDone;
    j.episodes = std::isnan(score) ? 0 : 100;
    j.final_moving_average = score;
    j.last_eval = std::isnan(score) ? NAN : score + 1;
    jobs.push_back(j);
  };
  add(0.5, 1, -300);
  add(0.5, 2, -200);
  add(0.1, 1, -100);
  add(0.1, 2, -120);
  add(0.1, 3, -110);
  add(0.9, 1, NAN);
  return jobs;
}

TEST(ResultsFormatTest, ByConfigGivesMeanIntervalSeedsAndBestSeedBestFirst) {
  const std::vector<JobResult> jobs = ThreeConfigs();
  // Mean -110, sd 10, t(2) = 4.302653: half width 24.84. The rule that ranks the rows heads them.
  EXPECT_EQ(
      FormatByConfig(test::Scored(jobs), "table", {"alpha"}, Objective(), 0),
      RankingRule(Objective()) +
          "\n"
          "alpha  status  episodes  seeds  mean final_ma100  95% interval     best seed  its "
          "score\n"
          "0.1    done    100       3      -110.0            [-134.8, -85.2]  1          -100.0\n"
          "0.5    done    100       2      -250.0            [-885.3, 385.3]  2          -200.0\n"
          "0.9    queued  0         0\n");
  // Rewards of at most -1: the interval is cut there, and the table says so.
  const std::string cut =
      FormatByConfig(test::Scored(jobs), "table", {"alpha"}, Objective(), 0, ScoreBounds{-500, -1});
  EXPECT_NE(cut.find("\n95% intervals cut to what a score can be, -500 to -1\n"), std::string::npos)
      << cut;
  EXPECT_NE(cut.find("[-500.0, -1.0]"), std::string::npos) << cut;
  const std::string csv = FormatByConfig(test::Scored(jobs, Objective::Kind::kEval), "csv",
                                         {"alpha"}, ObjectiveOf(Objective::Kind::kEval), 1);
  EXPECT_EQ(csv,
            "alpha,gamma,metric,status,episodes,complete,seeds,mean,ci95_low,ci95_high,best_seed,"
            "best_score\n"
            "0.1,0.9,eval,done,100,true,3,-109," +
                FormatDouble(-109 - 10 * StudentT975(2) / std::sqrt(3.0)) + "," +
                FormatDouble(-109 + 10 * StudentT975(2) / std::sqrt(3.0)) + ",1,-99\n");
  const std::string json = FormatByConfig(test::Scored(jobs), "json", {"alpha"}, Objective(), 0);
  EXPECT_NE(json.find("{\"params\":{\"alpha\":0.9,\"gamma\":0.9},\"metric\":\"final_moving_"
                      "average\",\"status\":\"queued\",\"episodes\":0,\"complete\":false,"
                      "\"seeds\":0,\"mean\":null,\"ci95_low\":null,\"ci95_high\":null,"
                      "\"best_seed\":null,\"best_score\":null}"),
            std::string::npos)
      << json;
}

// Under a scheduler a configuration stopped at a rung shows how far it ran and ranks after the
// finished ones, however high its early score; one of two statuses is counted.
TEST(ResultsFormatTest, ByConfigMarksStoppedConfigurationsAndRanksThemAfterFinishedOnes) {
  std::vector<JobResult> jobs = ThreeConfigs();
  jobs[0].status = jobs[1].status = JobStatus::kStopped;  // alpha 0.5, at episode 30
  jobs[0].episodes = jobs[1].episodes = 30;
  jobs[0].final_moving_average = jobs[1].final_moving_average = -50;
  jobs[4].status = JobStatus::kFailed;  // alpha 0.1's third seed: no score
  const std::vector<std::string> lines =
      Split(FormatByConfig(test::Scored(jobs), "table", {"alpha"}, Objective(), 0), '\n');
  ASSERT_GE(lines.size(), 4u);
  EXPECT_EQ(lines[2].substr(0, 30), "0.1    done 2, failed 1  100  ");
  EXPECT_EQ(lines[3].substr(0, 38), "0.5    stopped           30        2  ");
  EXPECT_NE(lines[3].find("-50.0"), std::string::npos);
}

TEST(ResultsFormatTest, TablesShowTheParametersAskedForEvenWhenTheRowsShareThem) {
  const std::vector<JobResult> jobs = ThreeConfigs();
  const std::vector<JobResult> one(jobs.begin(), jobs.begin() + 1);
  const std::string t = FormatResults(one, "table", {"alpha", "gamma"}, Objective());
  EXPECT_EQ(t.substr(0, t.find('\n')), "job  alpha  gamma  seed  status  episodes  final_ma100  best  "
                                        "eval    seconds");
}

TEST(ResultsFormatTest, SortTakesTheColumnNamesTheOutputShows) {
  std::vector<JobResult> jobs = ThreeConfigs();
  ASSERT_TRUE(SortResults("final_ma100", Objective(), &jobs).ok());
  EXPECT_EQ(jobs.front().final_moving_average, -100);
  ASSERT_TRUE(SortResults("last_eval:asc", Objective(), &jobs).ok());
  EXPECT_EQ(jobs.front().final_moving_average, -300);
  ASSERT_TRUE(SortResults("job_id:desc", Objective(), &jobs).ok());
  EXPECT_EQ(jobs.front().job_id, 6);
  const Status bad = SortResults("final_ma10", Objective(), &jobs);
  EXPECT_NE(bad.message().find("not a column (job, seed, status, episodes, final_ma100"),
            std::string::npos)
      << bad.message();
}

TEST(ResultsFormatTest, CsvHasEveryParameterAndJsonKeepsThemAsAnObject) {
  const std::string csv = FormatResults(TwoJobs(), "csv", Objective());
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "job_id,alpha,gamma,policy,seed,status,episodes_stored,final_moving_average,"
            "best_reward,last_eval,seconds,attempts,error");
  EXPECT_NE(csv.find("\n1,0.25,0.9,greedy,1,done,300,-150.25,-90,,0.5,1,\n"), std::string::npos);
  EXPECT_NE(csv.find("\n2,0.5,0.9,greedy,1,queued,0,,,,0,1,\n"), std::string::npos);
  const std::string json = FormatResults(TwoJobs(), "json", Objective());
  EXPECT_NE(json.find("\"params\":{\"alpha\":0.25,\"gamma\":0.9,\"policy\":\"greedy\"}"),
            std::string::npos);
  EXPECT_NE(json.find("\"final_moving_average\":null"), std::string::npos);
  EXPECT_NE(json.find("\"last_eval\":null"), std::string::npos);
}

// A sweep that evaluates shows each job's last evaluation, and sorts by it.
TEST(ResultsFormatTest, AnEvaluatedSweepShowsAndSortsByTheLastEvaluation) {
  std::vector<JobResult> jobs = TwoJobs();
  jobs[1].episodes = 300;
  jobs[1].final_moving_average = -160;
  jobs[1].best_reward = -95;
  jobs[0].last_eval = -130;
  jobs[1].last_eval = -110.5;
  const std::string t = FormatResults(jobs, "table", Objective());
  EXPECT_EQ(t.substr(0, t.find('\n')),
            "job  alpha  seed  status  episodes  final_ma100  best   eval    seconds");
  EXPECT_NE(t.find("-110.5"), std::string::npos) << t;
  EXPECT_NE(FormatResults(jobs, "csv", Objective()).find(",-95,-110.5,"), std::string::npos);
  ASSERT_TRUE(SortResults("eval", Objective(), &jobs).ok());
  EXPECT_EQ(jobs[0].job_id, 2);  // the better evaluation first
}

TEST(ResultsFormatTest, SortPutsTheBestScoresFirstAndMissingOnesLast) {
  auto jobs = TwoJobs();
  JobResult c = jobs[0];
  c.job_id = 3;
  c.final_moving_average = -120;
  c.params_json = "{\"alpha\":0.1,\"gamma\":0.9,\"policy\":\"greedy\"}";
  jobs.push_back(c);
  ASSERT_TRUE(SortResults("final_moving_average", Objective(), &jobs).ok());
  EXPECT_EQ(jobs[0].job_id, 3);
  EXPECT_EQ(jobs[1].job_id, 1);
  EXPECT_EQ(jobs[2].job_id, 2);  // NaN last
  ASSERT_TRUE(SortResults("final_moving_average:asc", Objective(), &jobs).ok());
  EXPECT_EQ(jobs[0].job_id, 1);
  ASSERT_TRUE(SortResults("alpha", Objective(), &jobs).ok());  // a parameter, numerically
  EXPECT_EQ(jobs[0].job_id, 3);
  EXPECT_EQ(jobs[2].job_id, 2);
  ASSERT_TRUE(SortResults("job:desc", Objective(), &jobs).ok());
  EXPECT_EQ(jobs[0].job_id, 3);
  EXPECT_FALSE(SortResults("nope", Objective(), &jobs).ok());
  EXPECT_FALSE(SortResults("alpha:sideways", Objective(), &jobs).ok());
}

TEST(ResultsFormatTest, ExportRenamesParametersThatShadowEpisodeColumns) {
  JobResult j;
  j.job_id = 4;
  j.seed = 2;
  j.params_json = "{\"alpha\":0.5,\"epsilon\":0.5,\"policy\":\"greedy\"}";
  EpisodeResult r;
  r.episode = 0;
  r.total_reward = -200;
  r.steps = 200;
  r.epsilon = 0.25;
  r.seconds = 0.5;
  r.eval_reward = std::nan("");
  std::ostringstream csv, json;
  {
    EpisodeExporter e(csv, "csv", {j});
    e.Row(4, r);
    e.Row(99, r);  // not a job of this sweep: skipped
    e.Finish();
  }
  EXPECT_EQ(csv.str(),
            "job_id,alpha,param_epsilon,policy,seed,episode,total_reward,steps,reached_goal,"
            "epsilon,seconds,eval_reward\n4,0.5,0.5,greedy,2,0,-200,200,0,0.25,0.5,\n");
  EpisodeExporter e(json, "json", {j});
  e.Row(4, r);
  e.Finish();
  EXPECT_EQ(json.str(),
            "[\n{\"job_id\":4,\"alpha\":0.5,\"param_epsilon\":0.5,\"policy\":\"greedy\",\"seed\":2,"
            "\"episode\":0,\"total_reward\":-200.0,\"steps\":200,\"reached_goal\":false,"
            "\"epsilon\":0.25,\"seconds\":0.5,\"eval_reward\":null}\n]\n");
}

TEST(ResultsFormatTest, StatusTableShowsProgress) {
  SweepCounts c;
  c.sweep_id = 3;
  c.name = "n";
  c.algorithm = "dqn";
  c.done = 1;
  c.queued = 1;
  c.episodes_stored = 50;
  c.episodes_total = 200;
  const std::string t = FormatStatus({c});
  EXPECT_NE(t.find("50/200"), std::string::npos);
  EXPECT_NE(t.find("25.0%"), std::string::npos);
}

// With a scheduler: paused and stopped jobs counted, and the ETA over what will still run.
TEST(ResultsFormatTest, ProgressCountsPausedAndStoppedJobsAndOnlyTheWorkThatWillRun) {
  SweepCounts c;
  c.done = 1;
  c.running = 1;
  c.paused = 2;
  c.stopped = 6;
  c.episodes_stored = 1000;
  c.episodes_total = 2000;  // what stopped jobs will not run is not in it
  c.eta_seconds = 10;
  EXPECT_EQ(ProgressLine(c, 100),
            "1/10 jobs done, 1 running, 2 paused, 6 stopped early, 0 failed, 1000/2000 episodes, "
            "100 episodes/s, ETA 10 s");
  EXPECT_FALSE(Finished(c)) << "paused jobs still run";
  c.paused = 0;
  c.running = 0;
  EXPECT_TRUE(Finished(c));
  const std::string t = FormatStatus({c});
  EXPECT_NE(t.find("paused  done  stopped"), std::string::npos) << t;
  SweepCounts plain;
  plain.done = 2;
  EXPECT_EQ(ProgressLine(plain, 0).find("stopped"), std::string::npos);
}

}  // namespace
}  // namespace mcsweep
