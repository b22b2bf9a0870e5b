// What a search learns from, and where it stops: its configurations scored as every view scores
// them (common/score.h), the history an earlier sweep gives it (`start_from:`), and whether its
// budget (`budget:`) is spent before its next batch. Pure functions over the store's reads; the
// planner (sweep_planner.h) calls them on the coordinator's thread.
#ifndef MCSWEEP_COORDINATOR_SEARCH_HISTORY_H_
#define MCSWEEP_COORDINATOR_SEARCH_HISTORY_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/database/results_reader.h"
#include "common/params.h"
#include "common/score.h"
#include "common/status.h"
#include "common/sweep_spec.h"
#include "common/tpe.h"
#include "coordinator/store.h"

namespace mcsweep {

// A job as the rankings take it (common/score.h), before its scores are read.
JobResult Unscored(const SweepJob& j);

// What a search learns from: the configurations of its `jobs` scored as common/score.h
// scores them everywhere (a failed job left out, a stopped one where it stopped), by the
// sweep's objective at `position` (0: its first), read from `store`; in the order tried.
StatusOr<std::vector<ConfigScore>> ScoreSearch(ResultsReader& store,
                                               const std::vector<SweepJob>& jobs,
                                               const SweepSpec& spec, size_t position = 0);

// The configurations of `jobs` that score by `spec`'s first objective (every one, when `all`:
// NaN for none), each with its score by every one of them (unoriented), in the order tried.
StatusOr<std::vector<WarmTrial>> ScoredConfigurations(ResultsReader& store,
                                                      const std::vector<SweepJob>& jobs,
                                                      const SweepSpec& spec, bool all = false);

// `scored` as the search's history holds it: its value of each of `spec`'s distributions and its
// scores oriented (higher better). nullopt when a value is missing, is not one the distribution
// can give, or it has no score (unless `unscored`: its score then NaN); `why` (when given) then
// says which.
std::optional<TpeTrial> TrialOf(const SweepSpec& spec, const std::vector<ParamSpec>& params,
                                const WarmTrial& scored, std::string* why = nullptr,
                                bool unscored = false);

// `start_from:`'s sweep read (spec.start_from set) for a sweep file named `file`: its scored
// configurations that fit `spec`'s space, and how many did not (the first one's reason too).
// InvalidArgument naming the file and key for a database that cannot be read, no such sweep
// there, or a sweep of another algorithm or program.
struct WarmStartRead {
  std::vector<WarmTrial> trials;
  int64_t skipped = 0;
  std::string first_skipped;  // why the first skipped one was
};
StatusOr<WarmStartRead> ReadWarmStart(const SweepSpec& spec, const std::vector<ParamSpec>& params,
                                      const std::string& file);

// Why `spec`'s budget is spent before its next batch, or "" while it is not (or it has none):
// `max_failed` of its `jobs` failed, one of its own configurations (`own`, its history without
// what it started from) reached the target, or `elapsed` seconds since its submit passed the
// time budget; in that order.
std::string BudgetSpent(const SweepSpec& spec, const std::vector<SweepJob>& jobs,
                        const std::vector<TpeTrial>& own, double elapsed);

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_SEARCH_HISTORY_H_
