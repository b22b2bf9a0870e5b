// Epsilon-greedy exploration as the paper schedules it: epsilon starts at `epsilon`, drops by
// `epsilon_decay` after every episode and stops at `epsilon_min` (0.5 reaches 0.01 after 245
// episodes). Shared by the trainers that explore this way; header-only and stateless.
#ifndef MCSWEEP_WORKER_EXPLORATION_H_
#define MCSWEEP_WORKER_EXPLORATION_H_

#include <algorithm>
#include <vector>

#include "common/algorithms/exploration_params.h"

namespace mcsweep {

// Epsilon for the next episode. A value already at or under the floor stays where it is.
inline double DecayEpsilon(double epsilon, double decay, double floor) {
  return epsilon > floor ? std::max(floor, epsilon - decay) : epsilon;
}

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_EXPLORATION_H_
