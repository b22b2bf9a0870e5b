// Which of a sweep's trained models its `models:` rule (common/sweep_spec.h) no longer keeps,
// ranked by the sweep's objective (common/score.h) as `results --by-config` ranks it. Only what can
// no longer change is dropped: a configuration once all its jobs have ended and `best` ended
// configurations rank above it (per sweep); a job once it has ended and `best` ended jobs of
// its configuration rank above it (per configuration). Running it as the sweep goes and once
// at its end therefore keeps what a single pass at the end would. Pure; safe from any thread.
#ifndef MCSWEEP_COMMON_MODEL_RETENTION_H_
#define MCSWEEP_COMMON_MODEL_RETENTION_H_

#include <cstdint>
#include <vector>

#include "common/records.h"
#include "common/sweep_spec.h"

namespace mcsweep {

// The ids of the jobs of `results` (one sweep's, with their scores) whose models `rule` drops
// when `objective` ranks them, in job order.
std::vector<int64_t> ModelsToDrop(const std::vector<JobResult>& results, const ModelsRule& rule,
                                  const Objective& objective);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_MODEL_RETENTION_H_
