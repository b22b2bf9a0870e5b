#include "worker/qlearning.h"

#include <fmt/format.h>

#include <algorithm>

#include "worker/checkpoint.h"
#include "worker/model.h"
#include "worker/models/qtable.h"

namespace mcsweep {
namespace {

constexpr int kQActions = MountainCar::kNumActions;

}  // namespace

QLearning::QLearning(const QLearningConfig& config, uint64_t seed)
    : config_(config),
      rng_(seed),
      eval_rng_(EvaluationSeed(seed)),
      q_(static_cast<size_t>(config.bins) * config.bins * kQActions, 0.0),
      epsilon_(config.epsilon),
      position_scale_(QTablePositionScale(config.bins)),
      velocity_scale_(QTableVelocityScale(config.bins)) {}

int QLearning::StateIndex(const CarState& s) const {
  const int p =
      QTableBin(s.position, MountainCarBounds::kMinPosition, position_scale_, config_.bins);
  const int v = QTableBin(s.velocity, -MountainCarBounds::kMaxSpeed, velocity_scale_, config_.bins);
  return p * config_.bins + v;
}

int QLearning::GreedyAction(int state) const {
  return QTableArgMax(&q_[static_cast<size_t>(state) * kQActions]);
}

void QLearning::Update(int state, int action, double reward, int next_state, bool terminal) {
  double target = reward;
  if (!terminal) {
    const double* next = &q_[static_cast<size_t>(next_state) * kQActions];
    target += config_.gamma * std::max({next[0], next[1], next[2]});
  }
  double& q = q_[static_cast<size_t>(state) * kQActions + action];
  q = q + config_.alpha * (target - q);
}

int QLearning::ChooseAction(int state) {
  switch (config_.policy) {
    case QPolicy::kRandom:
      return static_cast<int>(rng_.UniformInt(kQActions));
    case QPolicy::kGreedy:
      return GreedyAction(state);
    case QPolicy::kEpsilonGreedy:
      if (rng_.NextDouble() < epsilon_) return static_cast<int>(rng_.UniformInt(kQActions));
      return GreedyAction(state);
  }
  return 0;
}

EpisodeResult QLearning::TrainEpisode() {
  EpisodeResult result;
  result.episode = episode_++;
  result.epsilon = config_.policy == QPolicy::kEpsilonGreedy ? epsilon_
                   : config_.policy == QPolicy::kGreedy      ? 0.0
                                                             : 1.0;
  env_.Reset(rng_);
  int state = StateIndex(env_.state());
  int64_t steps = 0;
  bool terminated = false;
  while (steps < config_.max_steps && !terminated) {
    const int action = ChooseAction(state);
    const StepResult step = env_.Step(action);
    const int next = StateIndex(env_.state());
    Update(state, action, step.reward, next, step.terminated);
    result.total_reward += step.reward;
    ++steps;
    terminated = step.terminated;
    state = next;
  }
  result.steps = steps;
  result.reached_goal = terminated;
  epsilon_ = DecayEpsilon(epsilon_, config_.epsilon_decay, config_.epsilon_min);
  if (config_.eval.DueAfter(result.episode)) {
    result.eval_reward = EvaluatePolicy<MountainCar>(
        [this](const CarState& s) { return GreedyAction(StateIndex(s)); }, config_.eval.episodes,
        eval_rng_);
    if (config_.eval.keep_best)
      best_.Consider(result.eval_reward, [this] { return CurrentModel(); });
  }
  return result;
}

std::string QLearning::SaveModel() const {
  return config_.eval.keep_best && best_.kept() ? best_.model() : CurrentModel();
}

std::string QLearning::CurrentModel() const {
  ModelWriter w("qlearning");
  w.body().Put<int32_t>(config_.bins);
  w.body().PutVector(q_);
  return w.Finish();
}

std::string QLearning::SaveCheckpoint() const {
  CheckpointWriter w;
  SaveRng(w, rng_);
  SaveRng(w, eval_rng_);
  w.PutVector(q_);
  w.Put(epsilon_);
  w.Put(episode_);
  w.Put(config_.epsilon);  // what Retune() compares a restoring trainer's with
  if (config_.eval.keep_best) best_.Save(w);
  return w.Finish("qlearning");
}

Status QLearning::RestoreCheckpoint(std::string_view checkpoint) {
  auto r = CheckpointReader::Open(checkpoint, "qlearning");
  if (!r.ok()) return r.status();
  if (!LoadRng(*r, &rng_) || !LoadRng(*r, &eval_rng_) || !r->GetArray(q_.data(), q_.size()) ||
      !r->Get(&epsilon_) || !r->Get(&episode_)) {
    return Status::InvalidArgument("checkpoint: not of a Q-learning run with these parameters");
  }
  // Checkpoints from before runs could change their parameters end here: the same epsilon.
  double saved_epsilon = config_.epsilon;
  // And those from before eval_keep_best, or of a run without it, with no best agent.
  if ((!r->AtEnd() && !r->Get(&saved_epsilon)) ||
      (config_.eval.keep_best && !r->AtEnd() && !best_.Load(*r)) || !r->AtEnd()) {
    return Status::InvalidArgument("checkpoint: not of a Q-learning run with these parameters");
  }
  Retune(saved_epsilon);
  return Status::Ok();
}

Status QLearning::Mutate(const ParamSet& params) {
  const double epsilon_before = config_.epsilon;
  config_ = QLearningConfig::FromParams(params);
  Retune(epsilon_before);
  return Status::Ok();
}

void QLearning::Retune(double epsilon_before) {
  if (config_.epsilon != epsilon_before) epsilon_ = config_.epsilon;
}

TrainerInfo QLearningTrainerInfo() {
  TrainerInfo info;
  static_cast<AlgorithmSpec&>(info) = QLearningAlgorithm();
  info.create = [](const ParamSet& params, uint64_t seed) -> std::unique_ptr<Trainer> {
    return std::make_unique<QLearning>(QLearningConfig::FromParams(params), seed);
  };
  return info;
}

}  // namespace mcsweep
