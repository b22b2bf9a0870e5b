// Epsilon-greedy exploration's three parameters, as the trainers that explore this way declare
// them; the schedule itself is worker/exploration.h's. Header-only.
#ifndef MCSWEEP_COMMON_ALGORITHMS_EXPLORATION_PARAMS_H_
#define MCSWEEP_COMMON_ALGORITHMS_EXPLORATION_PARAMS_H_

#include "common/algorithms/param_binding.h"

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

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_ALGORITHMS_EXPLORATION_PARAMS_H_
