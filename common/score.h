// What "best" means, in one place: a job's score, a configuration's, and their ranking, under
// the sweep's objective (common/objective.h). The report, the dashboard, `results`, `best`,
// `evaluate --top`, the models a sweep keeps, a TPE search's history and PBT's final ranking all
// rank through here, so they name the same configurations best. A scheduler's rung ranks its
// groups' values there (not their final scores) by the same rule, RanksAbove.
//
// A job's score is its value of the objective (JobResult::scores, read from its stored episodes
// by the one formula, common/database/objective_sql.h), of the episodes it has: a stopped job is
// scored where it stopped. A failed job has no score (HasResult), nor a job without episodes or
// without that figure. A configuration (the jobs that share their parameters, one per seed)
// scores its jobs' scores aggregated as the objective says (their mean by default). One rule
// ranks them: a configuration whose scored jobs all ran to the end (done) ranks above one scored
// part of the way (stopped by a scheduler, cancelled, or still running), as Optuna never names a
// pruned trial best; then the better score (higher, or lower for a minimised objective); of
// equal scores the configuration tried first. Pure functions, safe from any thread.
#ifndef MCSWEEP_COMMON_SCORE_H_
#define MCSWEEP_COMMON_SCORE_H_

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "common/objective.h"
#include "common/records.h"

namespace mcsweep {

// The episodes a reward score averages by default (JobResult::final_moving_average's).
inline constexpr int64_t kScoreWindow = 100;

// A job's score: its value of the objective at `position` (0: the first), NaN when it has none.
double JobScore(const JobResult& job, size_t position = 0);

struct ConfigScore {
  std::string params_json;
  int64_t first_job = 0;           // its lowest job id: when it was tried
  std::vector<int64_t> jobs;       // every job of it, scored or not, in the order given
  double score = NAN;              // job_scores over seeds, as the objective says; NaN: none
  bool minimize = false;           // the objective's direction: lower scores are better
  int seeds = 0;                   // jobs that scored
  std::vector<double> job_scores;  // of the jobs that scored, in job order
  uint64_t best_seed = 0;          // the seed of the best of them (the first of equal ones)
  double best_job_score = NAN;
  bool stopped = false;   // a scheduler stopped one of its jobs: scored where it stopped
  bool complete = false;  // it has a score and every job that scored ran to the end (done)
  int64_t episodes = 0;   // the most episodes any of its jobs ran
};

// Every configuration of `jobs`, in the order tried (by first_job), scored under `objective`,
// its jobs' scores at `position` (those without a score too: score NaN, seeds 0).
std::vector<ConfigScore> ScoreConfigurations(const std::vector<JobResult>& jobs,
                                             const Objective& objective, size_t position = 0);
// Those of `configs` with a score, in their order.
std::vector<ConfigScore> OnlyScored(std::vector<ConfigScore> configs);

// Whether configuration `a` ranks above `b`: a score above none; a complete configuration above
// one scored part of the way; the better score; of equal scores (or none), the one tried first.
bool RanksAbove(const ConfigScore& a, const ConfigScore& b);
// The indices of `configs`, best first (RanksAbove).
std::vector<size_t> BestFirst(const std::vector<ConfigScore>& configs);

// For each i, the score of the configuration that ranks best (RanksAbove) among the first i + 1:
// the best so far, by the rule that names the best (NaN until one has a score). It can fall when
// the first complete configuration follows a better one scored part of the way.
std::vector<double> BestSoFar(const std::vector<ConfigScore>& configs);

// Several objectives: a configuration's score under each, and its Pareto front.
struct ParetoConfig {
  ConfigScore config;          // under the first objective (its parameters, jobs, seeds, ...)
  std::vector<double> scores;  // under each objective, in order
  int front = 0;               // 0: no other dominates it; 1: only those of front 0 do; ...
};

// Every configuration of `jobs` under all of `objectives` (their scores at positions 0, 1, ...)
// best first: the complete configurations scored under every objective by their fronts
// (NSGA-II's fast non-dominated sort, in each objective's direction), then the rest (scored part
// of the way, or not under every objective) likewise, their fronts numbered on from there; in a
// front, the better first objective first, ties to the configuration tried first.
std::vector<ParetoConfig> ParetoFronts(const std::vector<JobResult>& jobs,
                                       const std::vector<Objective>& objectives);

// A population-based training sweep's members' final scores, by member: its seeds' scores (at
// `position`) aggregated as `objective` says (seeds without one left out).
std::map<int64_t, double> MemberFinals(const std::vector<LineageStep>& steps,
                                       const std::vector<JobResult>& jobs,
                                       const Objective& objective, size_t position = 0);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_SCORE_H_
