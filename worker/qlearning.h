// Tabular Q-learning on MountainCar-v0 over a bins x bins grid of (position, velocity), as in the
// paper's sections 3-6: Q in one flat array initialised to zero, the update of its equation 2,
// epsilon decayed linearly per episode down to a floor, and three behaviour policies.
//
// One instance per thread; see trainer.h for the determinism contract.
#ifndef MCSWEEP_WORKER_QLEARNING_H_
#define MCSWEEP_WORKER_QLEARNING_H_

#include <cstdint>
#include <vector>

#include "common/algorithms/qlearning_params.h"
#include "common/params.h"
#include "common/rng.h"
#include "worker/evaluation.h"
#include "worker/exploration.h"
#include "worker/mountain_car.h"
#include "worker/trainer.h"

namespace mcsweep {

class QLearning : public Trainer {
 public:
  QLearning(const QLearningConfig& config, uint64_t seed);

  EpisodeResult TrainEpisode() override;
  std::string SaveCheckpoint() const override;
  Status RestoreCheckpoint(std::string_view checkpoint) override;
  std::string SaveModel() const override;
  // alpha, gamma, epsilon_decay and epsilon_min apply from the next episode; a new epsilon is
  // the exploration rate from there, decaying as before.
  Status Mutate(const ParamSet& params) override;

  // The discrete state of `s`: position bin * bins + velocity bin.
  int StateIndex(const CarState& s) const;
  // Q(s, a) += alpha * (reward + gamma * max_a' Q(next, a') - Q(s, a)); the max term is left out
  // when `terminal`, since nothing follows the goal.
  void Update(int state, int action, double reward, int next_state, bool terminal);
  // The first action with the largest Q(s, .) (ties go to the lowest action, as numpy's argmax).
  int GreedyAction(int state) const;

  double q(int state, int action) const { return q_[state * MountainCar::kNumActions + action]; }
  int num_states() const { return config_.bins * config_.bins; }
  // The exploration rate the next episode will use.
  double epsilon() const { return epsilon_; }

 private:
  int ChooseAction(int state);
  // The agent as it stands (SaveModel's, unless eval_keep_best keeps an earlier one).
  std::string CurrentModel() const;
  // The state that follows a change of parameters from a run whose epsilon was `epsilon_before`
  // (Mutate, or restoring a checkpoint of other parameters): a new epsilon starts here.
  void Retune(double epsilon_before);

  QLearningConfig config_;
  Rng rng_;
  Rng eval_rng_;
  BestAgent best_;  // eval_keep_best's
  MountainCar env_;
  std::vector<double> q_;
  double epsilon_;
  int64_t episode_ = 0;
  double position_scale_;
  double velocity_scale_;
};

TrainerInfo QLearningTrainerInfo();

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_QLEARNING_H_
