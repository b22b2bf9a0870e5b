// DQN on MountainCar-v0, as the paper's section 7.1 and table 3 give it: an MLP from (position,
// velocity) to the three actions' Q-values (2-24-48-3, ReLU), Adam, a replay memory sampled
// uniformly into a batch trained on at every step once the memory holds a batch, targets from
// the same network, epsilon decayed per episode. Beyond the paper, off by default: a target
// network, double DQN, the Huber loss, other layer sizes, training every k steps, a warm-up, and
// what Stable-Baselines3's DQN adds (the rl-baselines3-zoo's MountainCar-v0 setting uses them):
// several gradient steps at each training point, epsilon falling linearly over env steps,
// gradient-norm clipping; and inputs scaled to [-1, 1].
//
// Arithmetic is float, single-threaded; see trainer.h for the determinism contract.
#ifndef MCSWEEP_WORKER_DQN_H_
#define MCSWEEP_WORKER_DQN_H_

#include <memory>
#include <vector>

#include "common/algorithms/dqn_params.h"
#include "common/params.h"
#include "common/rng.h"
#include "worker/evaluation.h"
#include "worker/exploration.h"
#include "worker/mlp.h"
#include "worker/mountain_car.h"
#include "worker/replay_buffer.h"
#include "worker/trainer.h"

namespace mcsweep {

class Dqn : public Trainer {
 public:
  using Matrix = Mlp<float>::Matrix;

  Dqn(const DqnConfig& config, uint64_t seed);

  EpisodeResult TrainEpisode() override;
  std::string SaveCheckpoint() const override;
  Status RestoreCheckpoint(std::string_view checkpoint) override;
  std::string SaveModel() const override;
  // lr, gamma, epsilon_decay, epsilon_min and max_grad_norm apply from the next episode; a new
  // epsilon is the exploration rate from there, decaying as before (with exploration_steps, a
  // new epsilon or epsilon_min moves the line epsilon follows over the env steps).
  Status Mutate(const ParamSet& params) override;

  // One gradient step on a batch drawn from the replay memory. Precondition: the memory holds
  // at least one transition. Returns the batch's mean loss.
  float TrainStep();

  // The greedy action in `s`.
  int GreedyAction(const CarState& s);

  // Epsilon for the next action.
  double epsilon() const { return epsilon_; }
  // The learning rate of the last episode's gradient steps.
  double learning_rate() const { return adam_.lr(); }
  // Gradient steps taken so far.
  int64_t gradient_steps_taken() const { return adam_.steps(); }

  ReplayBuffer& replay() { return replay_; }
  Mlp<float>& network() { return q_; }

 private:
  void SyncTarget();
  // The agent as it stands (SaveModel's, unless eval_keep_best keeps an earlier one).
  std::string CurrentModel() const;
  // exploration_steps > 0: epsilon on its line after env_steps_ steps.
  double LinearEpsilon() const;
  // The state that follows a change of parameters from a run whose epsilon and floor were
  // these (Mutate, or restoring a checkpoint of other parameters).
  void Retune(double epsilon_before, double min_before);
  // The network's input for `s`: raw, or scaled with scale_inputs.
  void Observe(const CarState& s, float out[2]) const;
  // The gradient Adam applies: q_'s, or a copy clipped to max_grad_norm.
  const Mlp<float>::Vector& ClippedGrads();

  DqnConfig config_;
  Rng rng_;
  Rng eval_rng_;
  BestAgent best_;  // eval_keep_best's
  MountainCar env_;
  Mlp<float> q_;
  std::unique_ptr<Mlp<float>> target_;  // null: targets from q_ itself, as in the paper
  Adam<float> adam_;
  ReplayBuffer replay_;
  double epsilon_;
  int64_t episode_ = 0;
  int64_t env_steps_ = 0;

  // Batch buffers, sized once.
  Matrix states_, next_states_, both_, grad_, next_q_, state1_;
  std::vector<int> actions_;
  std::vector<float> rewards_, dones_, targets_;
  Mlp<float>::Vector clipped_;
};

// What max_grad_norm multiplies the gradient `g` by: as torch.nn.utils.clip_grad_norm_ (which
// SB3 calls), max_norm / (|g| + 1e-6) when that is under 1, else 1.
double GradNormScale(const Eigen::Ref<const Mlp<float>::Vector>& g, double max_norm);

TrainerInfo DqnTrainerInfo();

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_DQN_H_
