// A sweep's jobs: its grid points or sampled configurations, each with every seed; a TPE search's
// batches, each proposed from the scores of those before it (common/tpe.h). Pure functions; safe
// from any thread.
#ifndef MCSWEEP_COMMON_SWEEP_EXPANSION_H_
#define MCSWEEP_COMMON_SWEEP_EXPANSION_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/params.h"
#include "common/status.h"
#include "common/sweep_spec.h"

namespace mcsweep {

// One job: a complete parameter set and the seed to train it with.
struct JobSpec {
  ParamSet params;
  uint64_t seed = 0;
};

// A check of one configuration beyond its parameters' ranges (what a job of it would cost, say):
// OK, or InvalidArgument saying what is too much.
using JobCheck = std::function<Status(const std::string& algorithm, const ParamSet& params)>;

// Expands `spec` into jobs: grid points in file order of the axes (the first axis slowest), each
// with every seed, seeds innermost; or `count` sampled configurations, each with every seed.
// Fails (InvalidArgument, naming `file`) when there would be more than `max_jobs` jobs, or when
// `check` (if given) refuses a configuration.
StatusOr<std::vector<JobSpec>> ExpandSweep(const SweepSpec& spec, const std::string& file,
                                           const AlgorithmParams& algorithms, int64_t max_jobs,
                                           const JobCheck& check = {});

// The changes a job's schedules make (SweepSpec::schedules): from each episode after 0 where a
// schedule has a point, `base` with every scheduled parameter at its value there. Ascending.
std::vector<std::pair<int64_t, ParamSet>> ScheduledChanges(
    const ParamSet& base, const std::vector<ParamScheduleSpec>& schedules);

struct TpeTrial;

// TPE: how many batches make the sweep's `count` configurations.
int64_t TpeBatchCount(const SweepSpec& spec);
// TPE: the jobs of batch `batch_index` (its configurations x the seeds), proposed after the
// scored configurations of `history` (every earlier batch's). ExpandSweep gives batch 0.
StatusOr<std::vector<JobSpec>> ExpandTpeBatch(const SweepSpec& spec, const std::string& file,
                                              const AlgorithmParams& algorithms,
                                              const std::vector<TpeTrial>& history,
                                              int64_t batch_index, const JobCheck& check = {});

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_SWEEP_EXPANSION_H_
