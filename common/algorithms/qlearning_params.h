// qlearning's configuration and parameters: each declared once, bound to its field
// (common/algorithms/param_binding.h), with the algorithm's registry entry. Its trainer is
// worker/qlearning.h.
#ifndef MCSWEEP_COMMON_ALGORITHMS_QLEARNING_PARAMS_H_
#define MCSWEEP_COMMON_ALGORITHMS_QLEARNING_PARAMS_H_

#include <cstdint>
#include <vector>

#include "common/algorithms/evaluation_params.h"
#include "common/algorithms/param_binding.h"
#include "common/algorithms/registry.h"

namespace mcsweep {

enum class QPolicy { kEpsilonGreedy, kGreedy, kRandom };

struct QLearningConfig {
  int bins = 25;
  double alpha = 0.5;
  double gamma = 0.8;
  double epsilon = 0.5;
  double epsilon_decay = 0.002;
  double epsilon_min = 0.01;
  QPolicy policy = QPolicy::kEpsilonGreedy;
  int64_t max_steps = 25000;
  EvaluationSchedule eval;

  // Precondition: `params` was resolved against QLearningAlgorithm().params.
  static QLearningConfig FromParams(const ParamSet& params);
};

// Its parameters, bound to the config's fields.
const ParamBinding<QLearningConfig>& QLearningParams();

// Its registry entry: name, environment, summary, parameters, cost.
AlgorithmSpec QLearningAlgorithm();

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_ALGORITHMS_QLEARNING_PARAMS_H_
