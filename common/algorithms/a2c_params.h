// a2c's configuration and parameters: each declared once, bound to its field
// (common/algorithms/param_binding.h), with the algorithm's registry entry. Its trainer is
// worker/a2c.h.
#ifndef MCSWEEP_COMMON_ALGORITHMS_A2C_PARAMS_H_
#define MCSWEEP_COMMON_ALGORITHMS_A2C_PARAMS_H_

#include <cstdint>
#include <vector>

#include "common/algorithms/evaluation_params.h"
#include "common/algorithms/param_binding.h"
#include "common/algorithms/registry.h"

namespace mcsweep {

struct A2cConfig {
  double actor_lr = 1e-4;
  double critic_lr = 5e-3;
  double gamma = 0.99;
  std::vector<int> actor_hidden = {40, 40};
  std::vector<int> critic_hidden = {400, 400};
  double entropy = 0.0;
  bool scale_inputs = false;
  // Sampled actions clipped to the force range [-1, 1] before the environment, which otherwise
  // charges energy for the part beyond it that moves nothing. The log-probability is still of the
  // sampled action.
  bool clip_actions = false;
  // The environment gets tanh of the sampled action, the mean action tanh of the mean (SAC's
  // squashing, Haarnoja et al. 2018). Clipped, every mean beyond 1 applies full force and costs
  // as much, so nothing teaches a saturated policy to push more gently; squashed, a smaller
  // mean always costs less. The score-function gradient is the Gaussian's: for a fixed applied
  // action, tanh's Jacobian does not depend on the policy. Takes precedence over clip_actions.
  bool tanh_actions = false;
  // > 0: the actor's loss no longer widens a standard deviation at or above this (a soft cap:
  // Adam's momentum may carry it a little past; it can still narrow). With clip_actions, wide
  // noise costs no more energy than full force, and the entropy bonus would otherwise widen the
  // policy until every action is a random full push.
  double max_std = 0;
  // Both learning rates fall linearly towards 0 over the run's `episodes` (as DQN's).
  bool lr_linear = false;
  int64_t episodes = 1000;  // the run's length, for the schedule
  int64_t max_steps = 1000;
  EvaluationSchedule eval;

  // Precondition: `params` was resolved against A2cAlgorithm().params.
  static A2cConfig FromParams(const ParamSet& params);
};

// Its parameters, bound to the config's fields.
const ParamBinding<A2cConfig>& A2cParams();

// Its registry entry: name, environment, summary, parameters, cost.
AlgorithmSpec A2cAlgorithm();

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_ALGORITHMS_A2C_PARAMS_H_
