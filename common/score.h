// What "best" means, in one place: a job's score, a configuration's, and their ranking. The
// report, the dashboard, `results`, a TPE search's history and the schedulers all score
// through here, so they name the same configurations best.
//
// A job's score is one figure: its last greedy evaluation (ScoreMetric::kEval) or the mean
// total reward of its last kScoreWindow episodes (kReward), of the episodes it has: a stopped
// job is scored where it stopped. A failed job has no score (HasResult), nor a job without
// episodes or without that figure. A configuration (the jobs that share their parameters, one
// per seed) scores the mean of its jobs' scores. One rule ranks them: a configuration whose
// scored jobs all ran to the end (done) ranks above one scored part of the way (stopped by a
// scheduler, cancelled, or still running), as Optuna never names a pruned trial best; then the
// higher score; of equal scores the configuration tried first. Pure functions, safe from any
// thread.
#ifndef MCSWEEP_COMMON_SCORE_H_
#define MCSWEEP_COMMON_SCORE_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/records.h"

namespace mcsweep {

enum class ScoreMetric { kReward, kEval };

// The episodes a reward score averages (JobResult::final_moving_average's).
inline constexpr int64_t kScoreWindow = 100;

// "reward" or "eval", as sweep files and --metric spell it.
std::string_view ScoreMetricName(ScoreMetric metric);
// The rule that ranks configurations under `metric`, in words for a table's or a page's header:
// "ranked by mean eval over seeds (each job's last greedy evaluation); stopped or unfinished
// configurations after finished ones".
std::string RankingRule(ScoreMetric metric);

// The metric a sweep is scored by when none is asked for: kEval when every job that ran has an
// evaluation (a sweep that evaluates: eval_every > 0 and reached), else kReward.
ScoreMetric DefaultScoreMetric(const std::vector<JobResult>& jobs);

// A job's score under `metric`; NaN when it has none.
double JobScore(const JobResult& job, ScoreMetric metric);

struct ConfigScore {
  std::string params_json;
  int64_t first_job = 0;           // its lowest job id: when it was tried
  std::vector<int64_t> jobs;       // every job of it, scored or not, in the order given
  double score = NAN;              // the mean of job_scores; NaN when no job scored
  int seeds = 0;                   // jobs that scored
  std::vector<double> job_scores;  // of the jobs that scored, in job order
  uint64_t best_seed = 0;          // the seed of the best of them (the first of equal ones)
  double best_job_score = NAN;
  bool stopped = false;  // a scheduler stopped one of its jobs: scored where it stopped
  bool complete = false;  // it has a score and every job that scored ran to the end (done)
  int64_t episodes = 0;   // the most episodes any of its jobs ran
};

// Every configuration of `jobs`, in the order tried (by first_job), scored under `metric`
// (those without a score too: score NaN, seeds 0).
std::vector<ConfigScore> ScoreConfigurations(const std::vector<JobResult>& jobs,
                                             ScoreMetric metric);
// Those of `configs` with a score, in their order.
std::vector<ConfigScore> OnlyScored(std::vector<ConfigScore> configs);

// Whether configuration `a` ranks above `b`: a score above none; a complete configuration above
// one scored part of the way; the higher score; of equal scores (or none), the one tried first.
bool RanksAbove(const ConfigScore& a, const ConfigScore& b);
// The indices of `configs`, best first (RanksAbove).
std::vector<size_t> BestFirst(const std::vector<ConfigScore>& configs);

// For each i, the score of the configuration that ranks best (RanksAbove) among the first i + 1:
// the best so far, by the rule that names the best (NaN until one has a score). It can fall when
// the first complete configuration follows a better one scored part of the way.
std::vector<double> BestSoFar(const std::vector<ConfigScore>& configs);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_SCORE_H_
