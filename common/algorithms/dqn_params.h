// dqn's configuration and parameters: each declared once, bound to its field
// (common/algorithms/param_binding.h), with the algorithm's registry entry. Its trainer is
// worker/dqn.h.
#ifndef MCSWEEP_COMMON_ALGORITHMS_DQN_PARAMS_H_
#define MCSWEEP_COMMON_ALGORITHMS_DQN_PARAMS_H_

#include <cstdint>
#include <vector>

#include "common/algorithms/evaluation_params.h"
#include "common/algorithms/param_binding.h"
#include "common/algorithms/registry.h"

namespace mcsweep {

struct DqnConfig {
  double lr = 0.001;
  double gamma = 0.99;
  double epsilon = 0.5;
  double epsilon_decay = 0.002;
  double epsilon_min = 0.01;
  std::vector<int> hidden = {24, 48};
  int batch_size = 120;
  int64_t replay_size = 20000;
  int64_t target_update = 0;  // env steps between target-network syncs; 0 = no target network
  bool double_dqn = false;
  bool huber = false;
  int train_every = 1;
  int64_t learning_starts = 0;  // env steps before training; never before a batch is stored
  int gradient_steps = 1;       // gradient steps at each training point
  // > 0: epsilon falls linearly from `epsilon` to `epsilon_min` over this many env steps, then
  // stays (SB3's exploration_fraction x total timesteps); epsilon_decay is then unused.
  int64_t exploration_steps = 0;
  double max_grad_norm = 0;   // > 0: the gradient's L2 norm clipped to this before Adam
  bool scale_inputs = false;  // position and velocity scaled to [-1, 1] (ScaledPosition)
  // The learning rate falls linearly from `lr` towards 0 over the run's `episodes` (SB3's
  // linear schedules, by episode here), so the last episodes refine instead of churning.
  bool lr_linear = false;
  int64_t episodes = 5000;  // the run's length, for the schedule
  int64_t max_steps = 1000;
  EvaluationSchedule eval;

  // Precondition: `params` was resolved against DqnAlgorithm().params.
  static DqnConfig FromParams(const ParamSet& params);
};

// Its parameters, bound to the config's fields.
const ParamBinding<DqnConfig>& DqnParams();

// Its registry entry: name, environment, summary, parameters, cost.
AlgorithmSpec DqnAlgorithm();

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_ALGORITHMS_DQN_PARAMS_H_
