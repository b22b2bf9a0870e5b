// What a worker may claim about a job's episodes, checked against what the coordinator knows:
// the job's episode count and step limit, and the rules of its environment. MountainCar-v0
// charges -1 a step, so an episode's total reward is minus its steps, and an episode that did not
// reach the goal was cut by the step limit; MountainCarContinuous-v0 pays at most 100 for the
// goal and charges for every action. A claim outside these is a bug or a lie: never stored.
// Pure functions, safe from any thread, but CheckReplay, which reads the store.
#ifndef MCSWEEP_COORDINATOR_EPISODE_VALIDATION_H_
#define MCSWEEP_COORDINATOR_EPISODE_VALIDATION_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/database/results_reader.h"
#include "common/records.h"
#include "common/status.h"

namespace mcsweep {

// The environment of a user's program's jobs: rules we do not know, so only what every episode
// obeys is checked (an index in range, finite numbers, at least 0 steps, bounded metrics).
inline constexpr std::string_view kProgramEnvironment = "program";

struct EpisodeBounds {
  std::string environment;  // "MountainCar-v0", "MountainCarContinuous-v0"; "": rules unknown
  int64_t episodes = 0;     // the job's episodes: indices lie in [0, episodes)
  int64_t max_steps = 0;    // the job's step limit
};

// OK, or InvalidArgument saying which field of which episode breaks which rule.
Status CheckEpisodeClaim(const EpisodeBounds& bounds, const EpisodeResult& e);

// Every episode of a batch, and their indices one after another in order.
Status CheckBatchClaim(const EpisodeBounds& bounds, const std::vector<EpisodeResult>& batch);

// The episodes of `rows` the store already holds for job `job_id` (below `episodes_stored`: a
// rerun from episode 0, or a batch sent again) must be the stored ones: OK, or why the first that
// differs does not match. A store that cannot be read now passes (the insert keeps what is
// stored).
Status CheckReplay(ResultsReader& reader, int64_t job_id, int64_t episodes_stored,
                   const std::vector<EpisodeResult>& rows);

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_EPISODE_VALIDATION_H_
