#include "worker/a2c.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "worker/model.h"
#include "worker/models/actor_critic.h"

namespace mcsweep {
namespace {

constexpr double kLogSqrt2Pi = 0.91893853320467274178;  // log(sqrt(2 pi))

std::vector<int> LayerSizes(const std::vector<int>& hidden, int outputs) {
  std::vector<int> sizes = {2};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(outputs);
  return sizes;
}

double Softplus(double x) { return x > 30 ? x : std::log1p(std::exp(x)); }
double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace

double GaussianHead::Std(double raw) { return Softplus(raw) + kMinStd; }

double GaussianHead::LogProb(double action, double mean, double std) {
  const double z = (action - mean) / std;
  return -0.5 * z * z - std::log(std) - kLogSqrt2Pi;
}

void GaussianHead::LossGrad(double action, double mean, double raw_std, double advantage,
                            double entropy_coef, double* d_mean, double* d_raw_std) {
  const double std = Std(raw_std);
  const double diff = action - mean;
  const double dlogp_dmean = diff / (std * std);
  const double dlogp_dstd = diff * diff / (std * std * std) - 1.0 / std;
  const double dentropy_dstd = 1.0 / std;  // H = log(std) + const
  *d_mean = -advantage * dlogp_dmean;
  *d_raw_std = (-advantage * dlogp_dstd - entropy_coef * dentropy_dstd) * Sigmoid(raw_std);
}

A2c::A2c(const A2cConfig& config, uint64_t seed)
    : config_(config),
      rng_(seed),
      eval_rng_(EvaluationSeed(seed)),
      actor_(LayerSizes(config.actor_hidden, 2), Activation::kElu, Activation::kIdentity, rng_),
      critic_(LayerSizes(config.critic_hidden, 1), Activation::kElu, Activation::kIdentity, rng_),
      actor_adam_(actor_.num_params(), static_cast<float>(config.actor_lr)),
      critic_adam_(critic_.num_params(), static_cast<float>(config.critic_lr)),
      state1_(2, 1),
      both_(2, 2),
      actor_grad_(2, 1),
      critic_grad_(1, 1) {}

void A2c::LoadState(const CarState& s, int col, Matrix* m) const {
  if (config_.scale_inputs) {
    (*m)(0, col) = static_cast<float>(ScaledPosition(s.position));
    (*m)(1, col) = static_cast<float>(ScaledVelocity(s.velocity));
  } else {
    (*m)(0, col) = static_cast<float>(s.position);
    (*m)(1, col) = static_cast<float>(s.velocity);
  }
}

double A2c::Applied(double action) const {
  return Apply(config_.tanh_actions   ? ApplyAction::kTanh
               : config_.clip_actions ? ApplyAction::kClip
                                      : ApplyAction::kRaw,
               action);
}

double A2c::MeanAction(const CarState& s) {
  LoadState(s, 0, &state1_);
  return Applied(actor_.Forward(state1_)(0, 0));
}

StepResult A2c::TrainStep() {
  const CarState s = env_.state();
  LoadState(s, 0, &state1_);
  // The actor's activations for s stay in place for its Backward below.
  const auto head = actor_.Forward(state1_);
  const double mean = head(0, 0);
  const double raw_std = head(1, 0);
  const double action = mean + GaussianHead::Std(raw_std) * rng_.Normal();

  const StepResult step = env_.Step(Applied(action));

  // V(s) and V(s') in one two-column pass; only column 0 is trained.
  LoadState(s, 0, &both_);
  LoadState(env_.state(), 1, &both_);
  const auto v = critic_.Forward(both_);
  const double target =
      step.reward + (step.terminated ? 0.0 : config_.gamma * static_cast<double>(v(0, 1)));
  const double advantage = target - v(0, 0);

  critic_grad_(0, 0) = static_cast<float>(-2.0 * advantage);  // d/dV of (target - V)^2
  critic_.BackwardAdam(critic_grad_, critic_adam_);

  double d_mean, d_raw_std;
  GaussianHead::LossGrad(action, mean, raw_std, advantage, config_.entropy, &d_mean, &d_raw_std);
  if (config_.max_std > 0 && GaussianHead::Std(raw_std) >= config_.max_std && d_raw_std < 0) {
    d_raw_std = 0;  // descent would widen it further
  }
  actor_grad_(0, 0) = static_cast<float>(d_mean);
  actor_grad_(1, 0) = static_cast<float>(d_raw_std);
  actor_.BackwardAdam(actor_grad_, actor_adam_);
  return step;
}

EpisodeResult A2c::TrainEpisode() {
  EpisodeResult result;
  result.episode = episode_++;
  if (config_.lr_linear) {
    const double f = LinearScheduleFactor(result.episode, config_.episodes);
    actor_adam_.set_lr(static_cast<float>(config_.actor_lr * f));
    critic_adam_.set_lr(static_cast<float>(config_.critic_lr * f));
  }
  env_.Reset(rng_);
  int64_t steps = 0;
  bool terminated = false;
  while (steps < config_.max_steps && !terminated) {
    const StepResult step = TrainStep();
    result.total_reward += step.reward;
    ++steps;
    terminated = step.terminated;
  }
  result.steps = steps;
  result.reached_goal = terminated;
  if (config_.eval.DueAfter(result.episode)) {
    result.eval_reward = EvaluatePolicy<MountainCarContinuous>(
        [this](const CarState& s) { return MeanAction(s); }, config_.eval.episodes, eval_rng_);
    if (config_.eval.keep_best)
      best_.Consider(result.eval_reward, [this] { return CurrentModel(); });
  }
  return result;
}

std::string A2c::SaveModel() const {
  return config_.eval.keep_best && best_.kept() ? best_.model() : CurrentModel();
}

std::string A2c::CurrentModel() const {
  ModelWriter w("a2c");
  SaveNetwork(w.body(), actor_);
  SaveNetwork(w.body(), critic_);
  w.body().Put<uint8_t>(config_.scale_inputs ? 1 : 0);
  w.body().Put<uint8_t>(static_cast<uint8_t>(config_.tanh_actions   ? ApplyAction::kTanh
                                             : config_.clip_actions ? ApplyAction::kClip
                                                                    : ApplyAction::kRaw));
  return w.Finish();
}

std::string A2c::SaveCheckpoint() const {
  CheckpointWriter w;
  SaveRng(w, rng_);
  SaveRng(w, eval_rng_);
  actor_.Save(w);
  critic_.Save(w);
  actor_adam_.Save(w);
  critic_adam_.Save(w);
  w.Put(episode_);
  if (config_.eval.keep_best) best_.Save(w);
  return w.Finish("a2c");
}

Status A2c::RestoreCheckpoint(std::string_view checkpoint) {
  auto r = CheckpointReader::Open(checkpoint, "a2c");
  if (!r.ok()) return r.status();
  const bool ok = LoadRng(*r, &rng_) && LoadRng(*r, &eval_rng_) && actor_.Load(*r) &&
                  critic_.Load(*r) && actor_adam_.Load(*r) && critic_adam_.Load(*r) &&
                  r->Get(&episode_) &&
                  // A run without eval_keep_best, or from before it, has no best agent.
                  (!config_.eval.keep_best || r->AtEnd() || best_.Load(*r)) && r->AtEnd();
  if (!ok) return Status::InvalidArgument("checkpoint: not of an A2C run with these parameters");
  return Status::Ok();
}

Status A2c::Mutate(const ParamSet& params) {
  config_ = A2cConfig::FromParams(params);
  actor_adam_.set_lr(static_cast<float>(config_.actor_lr));
  critic_adam_.set_lr(static_cast<float>(config_.critic_lr));
  return Status::Ok();
}

TrainerInfo A2cTrainerInfo() {
  TrainerInfo info;
  static_cast<AlgorithmSpec&>(info) = A2cAlgorithm();
  info.create = [](const ParamSet& params, uint64_t seed) -> std::unique_ptr<Trainer> {
    return std::make_unique<A2c>(A2cConfig::FromParams(params), seed);
  };
  return info;
}

}  // namespace mcsweep
