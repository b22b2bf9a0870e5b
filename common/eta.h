// How long a sweep has left, from environment steps: an RL episode's cost falls by orders of
// magnitude as its agent learns (Mountain Car's first episodes run thousands of steps, a trained
// agent's about 150), so episodes per second early on say little about the rest, while steps per
// second stay nearly constant. Each job's remaining episodes are costed at its own recent steps
// per episode; a job not yet seen enough at what a whole job costs; the sum over the recent
// steps per second. Pure functions, safe from any thread.
#ifndef MCSWEEP_COMMON_ETA_H_
#define MCSWEEP_COMMON_ETA_H_

#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

namespace mcsweep {

// What the coordinator has seen of a job's cost.
struct JobSteps {
  int64_t planned = 0;  // episodes it runs in all
  int64_t done = 0;     // episodes stored
  int64_t seen = 0;   // of those, episodes whose steps this coordinator saw (not before a restart)
  int64_t steps = 0;  // their environment steps
  double recent = NAN;  // steps per episode lately: a moving average over about 10 episodes
  int64_t count = 1;    // jobs alike (queued ones that never ran: one entry for them all)
};

// Episodes a job must have been seen running before its own recent cost is trusted.
inline constexpr int64_t kEtaMinSeen = 5;

// The moving average `recent` after an episode of `steps` (NaN: none yet).
double UpdateRecentSteps(double recent, int64_t steps);

// The environment steps `jobs` (the unfinished ones) have left, given `finished_steps`: the
// steps of whole jobs of the sweep that ran every episode (their mean is what a job costs).
// nullopt while it cannot be estimated: a job not seen enough and no whole job's cost to go by.
std::optional<double> RemainingSteps(const std::vector<JobSteps>& jobs,
                                     const std::vector<int64_t>& finished_steps);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_ETA_H_
