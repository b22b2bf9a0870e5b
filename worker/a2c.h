// A2C on MountainCarContinuous-v0, as the paper's section 7.2 and table 4 give it: an actor
// (2-40-40 ELU) whose head gives the mean and standard deviation of a Gaussian policy, a critic
// (2-400-400-1 ELU), one Adam for each, the one-step TD error as the advantage, and an update of
// both after every step. Sampled actions go to the environment unclipped (it clips the force and
// charges the energy penalty on the raw action) unless clip_actions, beyond the paper, is set.
//
// The standard deviation is softplus(head) + 1e-3, positive and bounded away from zero. Arithmetic
// is float, single-threaded; see trainer.h for the determinism contract.
#ifndef MCSWEEP_WORKER_A2C_H_
#define MCSWEEP_WORKER_A2C_H_

#include <vector>

#include "common/algorithms/a2c_params.h"
#include "common/params.h"
#include "common/rng.h"
#include "worker/evaluation.h"
#include "worker/mlp.h"
#include "worker/mountain_car.h"
#include "worker/trainer.h"

namespace mcsweep {

// The Gaussian policy head and its gradients, apart so the tests can check them.
struct GaussianHead {
  static constexpr double kMinStd = 1e-3;

  // std = softplus(raw) + kMinStd.
  static double Std(double raw);
  // log N(action; mean, std).
  static double LogProb(double action, double mean, double std);
  // Gradient of  -advantage * log pi(action) - entropy_coef * H(pi)  with respect to the head's
  // raw outputs (mean, raw std).
  static void LossGrad(double action, double mean, double raw_std, double advantage,
                       double entropy_coef, double* d_mean, double* d_raw_std);
};

class A2c : public Trainer {
 public:
  using Matrix = Mlp<float>::Matrix;

  A2c(const A2cConfig& config, uint64_t seed);

  EpisodeResult TrainEpisode() override;
  std::string SaveCheckpoint() const override;
  Status RestoreCheckpoint(std::string_view checkpoint) override;
  std::string SaveModel() const override;
  // actor_lr, critic_lr, gamma, entropy and max_std apply from the next episode.
  Status Mutate(const ParamSet& params) override;

  // One environment step with its actor and critic updates; returns the step's result.
  StepResult TrainStep();

  // The policy's mean action in `s` (clipped or squashed as the sampled ones): the greedy action.
  double MeanAction(const CarState& s);

  // The actor's and the critic's learning rates of the last episode.
  double actor_lr() const { return actor_adam_.lr(); }
  double critic_lr() const { return critic_adam_.lr(); }

  Mlp<float>& actor() { return actor_; }
  Mlp<float>& critic() { return critic_; }

 private:
  void LoadState(const CarState& s, int col, Matrix* m) const;
  // The agent as it stands (SaveModel's, unless eval_keep_best keeps an earlier one).
  std::string CurrentModel() const;
  // What goes to the environment for a sampled `action`.
  double Applied(double action) const;

  A2cConfig config_;
  Rng rng_;
  Rng eval_rng_;
  BestAgent best_;  // eval_keep_best's
  MountainCarContinuous env_;
  Mlp<float> actor_;
  Mlp<float> critic_;
  Adam<float> actor_adam_;
  Adam<float> critic_adam_;
  int64_t episode_ = 0;

  Matrix state1_, both_, actor_grad_, critic_grad_;
};

TrainerInfo A2cTrainerInfo();

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_A2C_H_
