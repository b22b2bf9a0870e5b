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
#include <limits>
#include <string>
#include <vector>

#include "common/algorithms/evaluation_params.h"
#include "common/rng.h"
#include "worker/checkpoint.h"
#include "worker/mountain_car.h"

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

// eval_keep_best: the agent of a run's best evaluation so far (the first of equals), which its
// job keeps instead of the last, as the baselines' evaluation callbacks keep their best model.
// It travels in the trainer's checkpoint, so a run resumed or paused keeps the same.
class BestAgent {
 public:
  // After an evaluation that scored `reward`: `model()` makes the agent's model, called only
  // when it is the best yet.
  template <typename MakeModel>
  void Consider(double reward, MakeModel model) {
    if (!(reward > reward_)) return;  // a NaN never
    reward_ = reward;
    model_ = model();
  }
  // Whether an evaluation has kept an agent; the model of the best.
  bool kept() const { return !model_.empty(); }
  const std::string& model() const { return model_; }

  void Save(CheckpointWriter& w) const {
    w.Put(reward_);
    w.PutArray(model_.data(), model_.size());
  }
  bool Load(CheckpointReader& r) {
    std::vector<char> bytes;
    if (!r.Get(&reward_) || !r.GetVector(&bytes, r.left())) return false;
    model_.assign(bytes.begin(), bytes.end());
    return true;
  }

 private:
  double reward_ = -std::numeric_limits<double>::infinity();
  std::string model_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_EVALUATION_H_
