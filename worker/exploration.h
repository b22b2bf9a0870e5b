// Epsilon-greedy exploration as the paper schedules it: epsilon starts at `epsilon`, drops by
// `epsilon_decay` after every episode and stops at `epsilon_min` (0.5 reaches 0.01 after 245
// episodes). Shared by the trainers that explore this way; header-only and stateless.
#ifndef MCSWEEP_WORKER_EXPLORATION_H_
#define MCSWEEP_WORKER_EXPLORATION_H_

#include <algorithm>
#include <vector>

#include "worker/param_binding.h"

namespace mcsweep {

// The three parameters, bound to a config's `epsilon`, `epsilon_decay` and `epsilon_min` (the
// paper's defaults: 0.5, 0.002, 0.01).
template <typename Config>
void AddEpsilonParams(ParamBinding<Config>& b) {
  b.Real("epsilon", &Config::epsilon, Interval::Closed(0, 1), "initial exploration rate")
      .Real("epsilon_decay", &Config::epsilon_decay, Interval::Closed(0, 1),
            "epsilon decrease per episode")
      .Real("epsilon_min", &Config::epsilon_min, Interval::Closed(0, 1), "floor of epsilon");
}

// Epsilon for the next episode. A value already at or under the floor stays where it is.
inline double DecayEpsilon(double epsilon, double decay, double floor) {
  return epsilon > floor ? std::max(floor, epsilon - decay) : epsilon;
}

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_EXPLORATION_H_
