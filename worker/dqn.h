// DQN on MountainCar-v0, as the paper's section 7.1 and table 3 give it: an MLP from (position,
// velocity) to the three actions' Q-values (2-24-48-3, ReLU), Adam, a replay memory sampled
// uniformly into a batch trained on at every step once the memory holds a batch, targets from
// the same network, epsilon decayed per episode. Beyond the paper, off by default: a target
// network, double DQN, the Huber loss, other layer sizes, training every k steps, a warm-up.
//
// Arithmetic is float, single-threaded; see trainer.h for the determinism contract.
#ifndef MCSWEEP_WORKER_DQN_H_
#define MCSWEEP_WORKER_DQN_H_

#include <memory>
#include <vector>

#include "common/params.h"
#include "common/rng.h"
#include "worker/evaluation.h"
#include "worker/exploration.h"
#include "worker/mlp.h"
#include "worker/mountain_car.h"
#include "worker/replay_buffer.h"
#include "worker/trainer.h"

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
  int64_t max_steps = 1000;
  EvaluationSchedule eval;

  // Precondition: `params` was resolved against DqnTrainerInfo().params.
  static DqnConfig FromParams(const ParamSet& params);
};

class Dqn : public Trainer {
 public:
  using Matrix = Mlp<float>::Matrix;

  Dqn(const DqnConfig& config, uint64_t seed);

  EpisodeResult TrainEpisode() override;
  std::string SaveCheckpoint() const override;
  Status RestoreCheckpoint(std::string_view checkpoint) override;

  // One gradient step on a batch drawn from the replay memory. Precondition: the memory holds
  // at least one transition. Returns the batch's mean loss.
  float TrainStep();

  // The greedy action in `s`.
  int GreedyAction(const CarState& s);

  ReplayBuffer& replay() { return replay_; }
  Mlp<float>& network() { return q_; }

 private:
  void SyncTarget();

  DqnConfig config_;
  Rng rng_;
  Rng eval_rng_;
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
};

TrainerInfo DqnTrainerInfo();

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_DQN_H_
