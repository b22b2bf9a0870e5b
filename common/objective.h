// A sweep's objective: what "best" means for it, declared once in its file and stored with it,
// so the search, the schedulers, PBT, the models a sweep keeps and every view rank by the same
// figure, the same way.
//
//   objective: {metric: distance, mode: min, window: 50, over_seeds: quantile(0.25)}
//
// A job's value is read from its stored episodes (common/database/objective_sql.h holds the one
// formula): the mean of `reward`, `steps` or a program's metric over its last `window` episodes,
// or its last greedy evaluation (`eval`). A configuration's value aggregates its seeds' values
// (`over_seeds`). Pure values and functions, safe from any thread.
#ifndef MCSWEEP_COMMON_OBJECTIVE_H_
#define MCSWEEP_COMMON_OBJECTIVE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mcsweep {

struct Objective {
  // env_steps: the environment steps a job took in all its episodes (what reaching its score
  // cost), no window.
  enum class Kind { kReward, kEval, kSteps, kMetric, kEnvSteps };
  enum class OverSeeds { kMean, kMedian, kMin, kQuantile };

  Kind kind = Kind::kReward;
  std::string metric;  // kMetric: the name of a metric the program reports
  bool minimize = false;
  int64_t window = 100;  // reward, steps and metrics: the episodes averaged
  OverSeeds over_seeds = OverSeeds::kMean;
  double quantile = 0.5;  // kQuantile's q, in [0, 1]

  // What the sweep file's `metric:` says: reward, eval, steps or the metric's name.
  std::string MetricName() const;
  // Its column in the tables: final_ma100 (reward over the last 100), eval, final_NAME (a
  // program's metric over 100), else NAME_maN (reward_ma50, steps_ma100).
  std::string Column() const;
  // "mean", "median", "min", "quantile(0.25)", as over_seeds: spells it.
  std::string OverSeedsName() const;
  // "max" or "min".
  std::string_view Mode() const { return minimize ? "min" : "max"; }

  // `value` with higher better: negated when the objective is minimised.
  double Oriented(double value) const { return minimize ? -value : value; }
  // Whether `a` is better than `b` (neither NaN).
  bool Better(double a, double b) const { return minimize ? a < b : a > b; }
  // A configuration's value from its seeds' values (none NaN, at least one), as over_seeds says.
  // min and quantile(q) count from the worst seed (the lowest reward, the highest loss), so a
  // low quantile scores the seeds that go worst; mean and median are the usual ones.
  double OverSeedsOf(std::vector<double> values) const;

  bool operator==(const Objective& o) const;
  bool operator!=(const Objective& o) const { return !(*this == o); }
};

// An objective of `kind` (its metric `metric` for kind metric), the default otherwise.
Objective ObjectiveOf(Objective::Kind kind, std::string metric = "", bool minimize = false);

// The rule that ranks configurations under `objective`, in words for a table's or a page's
// header: "ranked by mean final_ma100 over seeds (each job's mean reward of its last 100
// episodes); stopped or unfinished configurations after finished ones".
std::string RankingRule(const Objective& objective);
// What one job's value is, in words: "each job's mean reward of its last 100 episodes".
std::string JobValueWords(const Objective& objective);

// over_seeds: mean, median, min or quantile(q) with q in [0, 1]; nullopt for anything else.
std::optional<Objective> WithOverSeeds(Objective objective, std::string_view text);

// The objective as the database stores it, one column each (objectives table).
std::string_view KindName(Objective::Kind kind);  // reward, eval, steps, metric, env_steps
std::optional<Objective::Kind> KindFromName(std::string_view name);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_OBJECTIVE_H_
