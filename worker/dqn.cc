#include "worker/dqn.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "worker/model.h"
#include "worker/models/qnetwork.h"

namespace mcsweep {
namespace {

constexpr int kActions = MountainCar::kNumActions;

std::vector<int> LayerSizes(const std::vector<int>& hidden) {
  std::vector<int> sizes = {2};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(kActions);
  return sizes;
}

}  // namespace

Dqn::Dqn(const DqnConfig& config, uint64_t seed)
    : config_(config),
      rng_(seed),
      eval_rng_(EvaluationSeed(seed)),
      q_(LayerSizes(config.hidden), Activation::kRelu, Activation::kIdentity, rng_),
      adam_(q_.num_params(), static_cast<float>(config.lr)),
      replay_(config.replay_size, 2, kActions),
      epsilon_(config.epsilon),
      states_(2, config.batch_size),
      next_states_(2, config.batch_size),
      both_(2, 2 * config.batch_size),
      grad_(kActions, config.batch_size),
      next_q_(kActions, config.batch_size),
      state1_(2, 1),
      actions_(config.batch_size),
      rewards_(config.batch_size),
      dones_(config.batch_size),
      targets_(config.batch_size) {
  if (config.target_update > 0) {
    target_ = std::make_unique<Mlp<float>>(q_);
  }
}

void Dqn::SyncTarget() { target_->params() = q_.params(); }

void Dqn::Observe(const CarState& s, float out[2]) const {
  QNetworkInput(s, config_.scale_inputs, out);
}

int Dqn::GreedyAction(const CarState& s) {
  float in[2];
  Observe(s, in);
  state1_(0, 0) = in[0];
  state1_(1, 0) = in[1];
  return QArgMax(q_.Forward(state1_).col(0));
}

double GradNormScale(const Eigen::Ref<const Mlp<float>::Vector>& g, double max_norm) {
  // A sequential sum in double: the same bits whatever SIMD width Eigen would reduce with.
  double sum = 0.0;
  for (int64_t i = 0; i < g.size(); ++i) sum += static_cast<double>(g[i]) * g[i];
  return std::min(1.0, max_norm / (std::sqrt(sum) + 1e-6));
}

const Mlp<float>::Vector& Dqn::ClippedGrads() {
  const Mlp<float>::Vector& g = q_.grads();
  if (config_.max_grad_norm <= 0) return g;
  const double scale = GradNormScale(g, config_.max_grad_norm);
  if (scale >= 1.0) return g;
  clipped_ = g * static_cast<float>(scale);
  return clipped_;
}

float Dqn::TrainStep() {
  const int n = config_.batch_size;
  replay_.Sample(n, rng_, &states_, &next_states_, actions_.data(), rewards_.data(), dones_.data());
  const float gamma = static_cast<float>(config_.gamma);

  // Q(s', .) for the targets. Without a target network s and s' go through the online network
  // as one 2n-column batch: one GEMM per layer instead of two.
  const bool online_next = target_ == nullptr || config_.double_dqn;
  if (target_ != nullptr) {
    const auto qt = target_->Forward(next_states_);
    for (int b = 0; b < n; ++b) targets_[b] = qt.col(b).maxCoeff();
    // Double DQN: keep the target network's value of every action; the online one picks.
    if (config_.double_dqn) next_q_ = qt;
  }
  if (online_next) {
    both_.leftCols(n) = states_;
    both_.rightCols(n) = next_states_;
  }
  const auto q = online_next ? q_.Forward(both_) : q_.Forward(states_);
  if (online_next) {
    for (int b = 0; b < n; ++b) {
      const auto next = q.col(n + b);
      targets_[b] = target_ == nullptr ? next.maxCoeff() : next_q_(QArgMax(next), b);
    }
  }

  // d(loss)/dQ(s, a) for the action taken; zero for the others.
  grad_.setZero();
  float loss = 0.0f;
  const float scale = 1.0f / static_cast<float>(n);
  for (int b = 0; b < n; ++b) {
    const float y = rewards_[b] + gamma * (1.0f - dones_[b]) * targets_[b];
    const float err = q(actions_[b], b) - y;
    if (config_.huber) {
      const float abs_err = std::fabs(err);
      loss += abs_err <= 1.0f ? 0.5f * err * err : abs_err - 0.5f;
      grad_(actions_[b], b) = std::clamp(err, -1.0f, 1.0f) * scale;
    } else {
      loss += err * err;
      grad_(actions_[b], b) = 2.0f * err * scale;
    }
  }
  q_.Backward(grad_);
  adam_.Step(q_.params(), ClippedGrads());
  return loss * scale;
}

EpisodeResult Dqn::TrainEpisode() {
  EpisodeResult result;
  result.episode = episode_++;
  result.epsilon = epsilon_;
  if (config_.lr_linear) {
    adam_.set_lr(
        static_cast<float>(config_.lr * LinearScheduleFactor(result.episode, config_.episodes)));
  }
  env_.Reset(rng_);
  const int64_t warmup = std::max<int64_t>(config_.batch_size, config_.learning_starts);
  int64_t steps = 0;
  bool terminated = false;
  while (steps < config_.max_steps && !terminated) {
    const CarState s = env_.state();
    const int action = rng_.NextDouble() < epsilon_ ? static_cast<int>(rng_.UniformInt(kActions))
                                                    : GreedyAction(s);
    const StepResult step = env_.Step(action);
    float from[2], to[2];
    Observe(s, from);
    Observe(env_.state(), to);
    replay_.Add(from, action, static_cast<float>(step.reward), to, step.terminated);
    ++env_steps_;
    if (replay_.size() >= config_.batch_size && env_steps_ >= warmup &&
        env_steps_ % config_.train_every == 0) {
      for (int g = 0; g < config_.gradient_steps; ++g) TrainStep();
    }
    if (config_.exploration_steps > 0) epsilon_ = LinearEpsilon();
    if (target_ != nullptr && env_steps_ % config_.target_update == 0) SyncTarget();
    result.total_reward += step.reward;
    ++steps;
    terminated = step.terminated;
  }
  result.steps = steps;
  result.reached_goal = terminated;
  if (config_.exploration_steps == 0) {
    epsilon_ = DecayEpsilon(epsilon_, config_.epsilon_decay, config_.epsilon_min);
  }
  if (config_.eval.DueAfter(result.episode)) {
    result.eval_reward = EvaluatePolicy<MountainCar>(
        [this](const CarState& s) { return GreedyAction(s); }, config_.eval.episodes, eval_rng_);
    if (config_.eval.keep_best)
      best_.Consider(result.eval_reward, [this] { return CurrentModel(); });
  }
  return result;
}

std::string Dqn::SaveModel() const {
  return config_.eval.keep_best && best_.kept() ? best_.model() : CurrentModel();
}

std::string Dqn::CurrentModel() const {
  ModelWriter w("dqn");
  SaveNetwork(w.body(), q_);
  w.body().Put<uint8_t>(config_.scale_inputs ? 1 : 0);
  return w.Finish();
}

std::string Dqn::SaveCheckpoint() const {
  CheckpointWriter w;
  SaveRng(w, rng_);
  SaveRng(w, eval_rng_);
  q_.Save(w);
  w.Put<uint8_t>(target_ ? 1 : 0);
  if (target_) target_->Save(w);
  adam_.Save(w);
  replay_.Save(w);
  w.Put(epsilon_);
  w.Put(episode_);
  w.Put(env_steps_);
  w.Put(config_.epsilon);  // what Retune() compares a restoring trainer's with
  w.Put(config_.epsilon_min);
  if (config_.eval.keep_best) best_.Save(w);
  return w.Finish("dqn");
}

Status Dqn::RestoreCheckpoint(std::string_view checkpoint) {
  auto r = CheckpointReader::Open(checkpoint, "dqn");
  if (!r.ok()) return r.status();
  uint8_t has_target = 0;
  const bool ok = LoadRng(*r, &rng_) && LoadRng(*r, &eval_rng_) && q_.Load(*r) &&
                  r->Get(&has_target) && has_target == (target_ ? 1 : 0) &&
                  (!target_ || target_->Load(*r)) && adam_.Load(*r) && replay_.Load(*r) &&
                  r->Get(&epsilon_) && r->Get(&episode_) && r->Get(&env_steps_);
  // Checkpoints from before runs could change their parameters end here: the same epsilon.
  double saved_epsilon = config_.epsilon, saved_min = config_.epsilon_min;
  // And those from before eval_keep_best, or of a run without it, with no best agent.
  if (!ok || (!r->AtEnd() && !(r->Get(&saved_epsilon) && r->Get(&saved_min))) ||
      (config_.eval.keep_best && !r->AtEnd() && !best_.Load(*r)) || !r->AtEnd()) {
    return Status::InvalidArgument("checkpoint: not of a DQN run with these parameters");
  }
  Retune(saved_epsilon, saved_min);
  return Status::Ok();
}

Status Dqn::Mutate(const ParamSet& params) {
  const double epsilon_before = config_.epsilon, min_before = config_.epsilon_min;
  config_ = DqnConfig::FromParams(params);
  Retune(epsilon_before, min_before);
  return Status::Ok();
}

double Dqn::LinearEpsilon() const {
  const double done =
      static_cast<double>(env_steps_) / static_cast<double>(config_.exploration_steps);
  return done >= 1.0 ? config_.epsilon_min
                     : config_.epsilon + done * (config_.epsilon_min - config_.epsilon);
}

void Dqn::Retune(double epsilon_before, double min_before) {
  adam_.set_lr(static_cast<float>(config_.lr));
  if (config_.exploration_steps > 0) {
    if (config_.epsilon != epsilon_before || config_.epsilon_min != min_before) {
      epsilon_ = LinearEpsilon();
    }
  } else if (config_.epsilon != epsilon_before) {
    epsilon_ = config_.epsilon;
  }
}

TrainerInfo DqnTrainerInfo() {
  TrainerInfo info;
  static_cast<AlgorithmSpec&>(info) = DqnAlgorithm();
  info.create = [](const ParamSet& params, uint64_t seed) -> std::unique_ptr<Trainer> {
    return std::make_unique<Dqn>(DqnConfig::FromParams(params), seed);
  };
  return info;
}

}  // namespace mcsweep
