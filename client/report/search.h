// What a search looks like from its results, as optuna-dashboard shows it: each configuration's
// score in the order the search tried them with the best so far (the optimisation history), and
// how much of the scores' spread each swept parameter explains (its importance).
//
// A configuration's score is the mean over its seeds of one figure per job: the last greedy
// evaluation (ScoreMetric::kEval, what a `tpe.metric: eval` search ranks by) or the final moving
// average (kReward: the mean reward of the last 100 episodes). A stopped job's is where it
// stopped; jobs without that figure are left out.
//
// Importance is the correlation ratio eta^2 of the parameter's marginal: the share of the
// scores' variance between the groups of configurations that share a value of it (numeric
// parameters with more distinct values than groups are cut into equal-count bins by rank, at
// most 10 and at least 5 configurations a bin). Each parameter is measured on its own, so the
// shares need not sum to 1, and with few configurations a parameter that does nothing still
// explains some variance by chance (about (groups - 1) / (configurations - 1)). Pure functions.
#ifndef MCSWEEP_CLIENT_REPORT_SEARCH_H_
#define MCSWEEP_CLIENT_REPORT_SEARCH_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/records.h"

namespace mcsweep {

struct ConfigScore {
  std::string params_json;
  int64_t first_job = 0;  // its lowest job id: when the search tried it
  double score = 0;
  int seeds = 0;         // jobs that scored
  bool stopped = false;  // a scheduler stopped it: its score is from where it stopped
};

enum class ScoreMetric { kReward, kEval };

// kEval when every job that ran has an evaluation (a sweep that evaluates: eval_every > 0 and
// reached), else kReward.
ScoreMetric DefaultScoreMetric(const std::vector<JobResult>& jobs);

// A job's figure under `metric`; NaN when it has none (no episodes yet, or no evaluation).
double JobScore(const JobResult& job, ScoreMetric metric);

// One per configuration with a score, in the order they were tried.
std::vector<ConfigScore> ScoreConfigurations(const std::vector<JobResult>& jobs,
                                             ScoreMetric metric = ScoreMetric::kReward);

// The best score among the first i + 1 configurations, for each i.
std::vector<double> BestSoFar(const std::vector<ConfigScore>& configs);

struct Importance {
  std::string parameter;
  double eta_squared = 0;  // in [0, 1]
  int groups = 0;
};
// Each of `parameters`, most important first (ties in the given order).
std::vector<Importance> ParameterImportance(const std::vector<ConfigScore>& configs,
                                            const std::vector<std::string>& parameters);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_REPORT_SEARCH_H_
