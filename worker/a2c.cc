#include "worker/a2c.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "worker/model.h"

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

// How a policy's action reaches the environment (A2cConfig::clip_actions, tanh_actions).
enum class ApplyAction : uint8_t { kRaw, kClip, kTanh };

double Apply(ApplyAction how, double action) {
  if (how == ApplyAction::kTanh) return std::tanh(action);
  return how == ApplyAction::kClip ? std::clamp(action, -1.0, 1.0) : action;
}

// The actor's mean action as the environment receives it, and the critic's value.
class ActorCriticModel : public AgentModel {
 public:
  ActorCriticModel(std::unique_ptr<Mlp<float>> actor, std::unique_ptr<Mlp<float>> critic,
                   bool scaled, ApplyAction apply)
      : actor_(std::move(actor)),
        critic_(std::move(critic)),
        scaled_(scaled),
        apply_(apply),
        input_(2, 1) {}
  std::string_view algorithm() const override { return "a2c"; }
  std::string_view environment() const override { return MountainCarContinuous::kName; }
  double Act(const CarState& s) override { return Apply(apply_, actor_->Forward(In(s))(0, 0)); }
  double Value(const CarState& s) override { return critic_->Forward(In(s))(0, 0); }
  ModelParts Parts() const override {
    ModelParts p;
    p.scaled_inputs = scaled_;
    p.networks.emplace_back("actor", actor_->Dense());
    p.networks.emplace_back("critic", critic_->Dense());
    p.action = apply_ == ApplyAction::kTanh   ? "tanh"
               : apply_ == ApplyAction::kClip ? "clip"
                                              : "identity";
    return p;
  }

 private:
  const Mlp<float>::Matrix& In(const CarState& s) {
    input_(0, 0) = static_cast<float>(scaled_ ? ScaledPosition(s.position) : s.position);
    input_(1, 0) = static_cast<float>(scaled_ ? ScaledVelocity(s.velocity) : s.velocity);
    return input_;
  }

  std::unique_ptr<Mlp<float>> actor_, critic_;
  bool scaled_;
  ApplyAction apply_;
  Mlp<float>::Matrix input_;
};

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

const ParamBinding<A2cConfig>& A2cParams() {
  static const ParamBinding<A2cConfig> binding = [] {
    using C = A2cConfig;
    ParamBinding<C> b;
    b.Real("actor_lr", &C::actor_lr, Interval::OpenClosed(0, 1), "actor Adam learning rate")
        .Real("critic_lr", &C::critic_lr, Interval::OpenClosed(0, 1), "critic Adam learning rate")
        .Real("gamma", &C::gamma, Interval::Closed(0, 1), "discount rate")
        .IntList("actor_hidden", &C::actor_hidden, 1, 4096, "actor hidden layer sizes (ELU)")
        .IntList("critic_hidden", &C::critic_hidden, 1, 4096, "critic hidden layer sizes (ELU)")
        .Real("entropy", &C::entropy, Interval::Closed(0, 100), "entropy bonus coefficient")
        .Bool("scale_inputs", &C::scale_inputs,
              "feed the networks position and velocity scaled to about [-1, 1]")
        .Bool("clip_actions", &C::clip_actions,
              "clip sampled actions to [-1, 1] before the environment charges energy for them")
        .Bool("tanh_actions", &C::tanh_actions,
              "the environment gets tanh of the sampled action, the greedy policy tanh of the "
              "mean (SAC's squashing)")
        .Choice("lr_schedule", &C::lr_linear, {{"constant", false}, {"linear", true}},
                "linear: both learning rates fall towards 0 over the run's episodes")
        .Real("max_std", &C::max_std, Interval::Closed(0, 100),
              "> 0: the actor's loss stops widening the standard deviation at this (soft)")
        .Include(&C::eval, EvaluationBinding())
        .Declare(IntParam(std::string(kEpisodesParam), 1000, 1, 100000000, "training episodes"))
        .Int(std::string(kMaxStepsParam), &C::max_steps, 1, 100000000, "step limit per episode")
        .Changeable({"actor_lr", "critic_lr", "gamma", "entropy", "max_std"});
    return b;
  }();
  return binding;
}

A2cConfig A2cConfig::FromParams(const ParamSet& params) {
  A2cConfig c = A2cParams().Read(params);
  c.episodes = params.Int(std::string(kEpisodesParam));
  return c;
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
  }
  return result;
}

std::string A2c::SaveModel() const {
  ModelWriter w("a2c");
  SaveNetwork(w.body(), actor_);
  SaveNetwork(w.body(), critic_);
  w.body().Put<uint8_t>(config_.scale_inputs ? 1 : 0);
  w.body().Put<uint8_t>(static_cast<uint8_t>(config_.tanh_actions   ? ApplyAction::kTanh
                                             : config_.clip_actions ? ApplyAction::kClip
                                                                    : ApplyAction::kRaw));
  return w.Finish();
}

StatusOr<std::unique_ptr<AgentModel>> LoadA2cModel(CheckpointReader& r) {
  std::unique_ptr<Mlp<float>> actor = LoadNetwork(r);
  std::unique_ptr<Mlp<float>> critic = actor ? LoadNetwork(r) : nullptr;
  uint8_t scaled = 0, apply = 0;
  if (actor == nullptr || critic == nullptr || actor->inputs() != 2 || actor->outputs() != 2 ||
      critic->inputs() != 2 || critic->outputs() != 1 || !r.Get(&scaled) || scaled > 1 ||
      !r.Get(&apply) || apply > static_cast<uint8_t>(ApplyAction::kTanh) || !r.AtEnd()) {
    return Status::InvalidArgument(
        "model: not an actor (2 inputs, a mean and a deviation) and a critic (2 inputs, a value)");
  }
  return std::unique_ptr<AgentModel>(std::make_unique<ActorCriticModel>(
      std::move(actor), std::move(critic), scaled == 1, static_cast<ApplyAction>(apply)));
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
  return w.Finish("a2c");
}

Status A2c::RestoreCheckpoint(std::string_view checkpoint) {
  auto r = CheckpointReader::Open(checkpoint, "a2c");
  if (!r.ok()) return r.status();
  const bool ok = LoadRng(*r, &rng_) && LoadRng(*r, &eval_rng_) && actor_.Load(*r) &&
                  critic_.Load(*r) && actor_adam_.Load(*r) && critic_adam_.Load(*r) &&
                  r->Get(&episode_) && r->AtEnd();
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
  info.name = "a2c";
  info.environment = std::string(MountainCarContinuous::kName);
  info.summary = "advantage actor-critic with a Gaussian policy (paper section 7.2)";
  info.params = A2cParams().specs();
  info.cost = [](const ParamSet& p) {
    auto sizes = [](const std::vector<int64_t>& hidden, int64_t outputs) {
      std::vector<int64_t> s = {2};
      s.insert(s.end(), hidden.begin(), hidden.end());
      s.push_back(outputs);
      return s;
    };
    const int64_t actor = DenseParameters(sizes(p.IntList("actor_hidden"), 2));
    const int64_t critic = DenseParameters(sizes(p.IntList("critic_hidden"), 1));
    // Weights, gradients and two Adam moments of each network.
    const std::string what = critic >= actor
                                 ? fmt::format("critic_hidden [{}]: {} weights",
                                               LayersText(p.IntList("critic_hidden")), critic)
                                 : fmt::format("actor_hidden [{}]: {} weights",
                                               LayersText(p.IntList("actor_hidden")), actor);
    return JobCost{4 * (actor + critic) * int64_t{sizeof(float)}, what};
  };
  info.plots_steps = true;
  info.create = [](const ParamSet& params, uint64_t seed) -> std::unique_ptr<Trainer> {
    return std::make_unique<A2c>(A2cConfig::FromParams(params), seed);
  };
  return info;
}

}  // namespace mcsweep
