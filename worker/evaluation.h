// Greedy evaluation, as the standard baselines report it: every `eval_every` training episodes,
// `eval_episodes` episodes with the greedy (or mean) action, cut at Gymnasium's own time limit
// (200 for MountainCar-v0, 999 for the continuous one), without learning. Their mean reward goes
// into that episode's `eval_reward`.
//
// Evaluation draws its reset states from its own Rng, derived from the run's seed, so turning it
// on or off never changes the training episodes. Header-only; one thread per evaluator.
#ifndef MCSWEEP_WORKER_EVALUATION_H_
#define MCSWEEP_WORKER_EVALUATION_H_

#include <cstdint>
#include <vector>

#include "common/rng.h"
#include "worker/mountain_car.h"
#include "common/algorithms/evaluation_params.h"

namespace mcsweep {

// The seed of a run's evaluation stream: independent of its training stream.
inline uint64_t EvaluationSeed(uint64_t seed) {
  uint64_t s = seed ^ 0x6576616c75617465ULL;  // "evaluate"
  return SplitMix64(s);
}

// Mean total reward of `episodes` episodes of `Env` acting with `policy(const CarState&)`, each
// cut at `Env::kGymTimeLimit` steps.
template <typename Env, typename Policy>
double EvaluatePolicy(const Policy& policy, int64_t episodes, Rng& rng) {
  double sum = 0.0;
  Env env;
  for (int64_t e = 0; e < episodes; ++e) {
    env.Reset(rng);
    for (int t = 0; t < Env::kGymTimeLimit; ++t) {
      const StepResult r = env.Step(policy(env.state()));
      sum += r.reward;
      if (r.terminated) break;
    }
  }
  return sum / static_cast<double>(episodes);
}

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_EVALUATION_H_
