#include "worker/qlearning.h"

#include <fmt/format.h>

#include <algorithm>

#include "worker/checkpoint.h"
#include "worker/model.h"

namespace mcsweep {
namespace {

constexpr int kActions = MountainCar::kNumActions;

int Bin(double x, double lo, double scale, int bins) {
  const int b = static_cast<int>((x - lo) * scale);
  return std::clamp(b, 0, bins - 1);
}

// The bins' scales for `bins` per dimension.
double PositionScale(int bins) {
  return bins / (MountainCarBounds::kMaxPosition - MountainCarBounds::kMinPosition);
}
double VelocityScale(int bins) { return bins / (2 * MountainCarBounds::kMaxSpeed); }

// The first action with the largest value (ties to the lowest, as numpy's argmax).
int ArgMax(const double* q) {
  int best = 0;
  for (int a = 1; a < kActions; ++a) {
    if (q[a] > q[best]) best = a;
  }
  return best;
}

// A Q-table and its bins: the state's bins as in training, then the greedy action.
class QTableModel : public AgentModel {
 public:
  QTableModel(int bins, std::vector<double> q) : bins_(bins), q_(std::move(q)) {}
  std::string_view algorithm() const override { return "qlearning"; }
  std::string_view environment() const override { return MountainCar::kName; }
  double Act(const CarState& s) override { return ArgMax(Row(s)); }
  double Value(const CarState& s) override { return Row(s)[ArgMax(Row(s))]; }
  ModelParts Parts() const override {
    ModelParts p;
    p.bins = bins_;
    p.position_scale = PositionScale(bins_);
    p.velocity_scale = VelocityScale(bins_);
    p.q = q_;
    p.action = "argmax";
    return p;
  }

 private:
  const double* Row(const CarState& s) const {
    const int p = Bin(s.position, MountainCarBounds::kMinPosition, PositionScale(bins_), bins_);
    const int v = Bin(s.velocity, -MountainCarBounds::kMaxSpeed, VelocityScale(bins_), bins_);
    return q_.data() + static_cast<size_t>(p * bins_ + v) * kActions;
  }

  int bins_;
  std::vector<double> q_;
};

}  // namespace

const ParamBinding<QLearningConfig>& QLearningParams() {
  static const ParamBinding<QLearningConfig> binding = [] {
    using C = QLearningConfig;
    ParamBinding<C> b;
    b.Real("alpha", &C::alpha, Interval::OpenClosed(0, 1), "learning rate")
        .Real("gamma", &C::gamma, Interval::Closed(0, 1), "discount rate")
        .Int("bins", &C::bins, 2, 1000, "bins per state dimension (position, velocity)")
        .Choice("policy", &C::policy,
                {{"epsilon_greedy", QPolicy::kEpsilonGreedy},
                 {"greedy", QPolicy::kGreedy},
                 {"random", QPolicy::kRandom}},
                "behaviour policy");
    AddEpsilonParams(b);
    b.Include(&C::eval, EvaluationBinding())
        .Declare(IntParam(std::string(kEpisodesParam), 5000, 1, 100000000, "training episodes"))
        .Int(std::string(kMaxStepsParam), &C::max_steps, 1, 100000000, "step limit per episode")
        .Changeable({"alpha", "gamma", "epsilon", "epsilon_decay", "epsilon_min"});
    return b;
  }();
  return binding;
}

QLearningConfig QLearningConfig::FromParams(const ParamSet& params) {
  return QLearningParams().Read(params);
}

QLearning::QLearning(const QLearningConfig& config, uint64_t seed)
    : config_(config),
      rng_(seed),
      eval_rng_(EvaluationSeed(seed)),
      q_(static_cast<size_t>(config.bins) * config.bins * kActions, 0.0),
      epsilon_(config.epsilon),
      position_scale_(PositionScale(config.bins)),
      velocity_scale_(VelocityScale(config.bins)) {}

int QLearning::StateIndex(const CarState& s) const {
  const int p = Bin(s.position, MountainCarBounds::kMinPosition, position_scale_, config_.bins);
  const int v = Bin(s.velocity, -MountainCarBounds::kMaxSpeed, velocity_scale_, config_.bins);
  return p * config_.bins + v;
}

int QLearning::GreedyAction(int state) const {
  return ArgMax(&q_[static_cast<size_t>(state) * kActions]);
}

void QLearning::Update(int state, int action, double reward, int next_state, bool terminal) {
  double target = reward;
  if (!terminal) {
    const double* next = &q_[static_cast<size_t>(next_state) * kActions];
    target += config_.gamma * std::max({next[0], next[1], next[2]});
  }
  double& q = q_[static_cast<size_t>(state) * kActions + action];
  q = q + config_.alpha * (target - q);
}

int QLearning::ChooseAction(int state) {
  switch (config_.policy) {
    case QPolicy::kRandom:
      return static_cast<int>(rng_.UniformInt(kActions));
    case QPolicy::kGreedy:
      return GreedyAction(state);
    case QPolicy::kEpsilonGreedy:
      if (rng_.NextDouble() < epsilon_) return static_cast<int>(rng_.UniformInt(kActions));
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
  }
  return result;
}

std::string QLearning::SaveModel() const {
  ModelWriter w("qlearning");
  w.body().Put<int32_t>(config_.bins);
  w.body().PutVector(q_);
  return w.Finish();
}

StatusOr<std::unique_ptr<AgentModel>> LoadQLearningModel(CheckpointReader& r) {
  int32_t bins = 0;
  std::vector<double> q;
  if (!r.Get(&bins) || bins < 2 || bins > 1000 ||
      !r.GetVector(&q, static_cast<size_t>(bins) * bins * kActions) ||
      q.size() != static_cast<size_t>(bins) * bins * kActions || !r.AtEnd()) {
    return Status::InvalidArgument("model: not a Q-table of 2 to 1,000 bins a dimension");
  }
  return std::unique_ptr<AgentModel>(std::make_unique<QTableModel>(bins, std::move(q)));
}

std::string QLearning::SaveCheckpoint() const {
  CheckpointWriter w;
  SaveRng(w, rng_);
  SaveRng(w, eval_rng_);
  w.PutVector(q_);
  w.Put(epsilon_);
  w.Put(episode_);
  w.Put(config_.epsilon);  // what Retune() compares a restoring trainer's with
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
  if ((!r->AtEnd() && !r->Get(&saved_epsilon)) || !r->AtEnd()) {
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
  info.name = "qlearning";
  info.environment = std::string(MountainCar::kName);
  info.summary = "tabular Q-learning over a bins x bins grid (paper sections 3-6)";
  info.params = QLearningParams().specs();
  info.cost = [](const ParamSet& p) {
    const int64_t bins = p.Int("bins");
    return JobCost{bins * bins * MountainCar::kNumActions * int64_t{sizeof(double)},
                   fmt::format("bins {}: a {} x {} x 3 Q table", bins, bins, bins)};
  };
  info.create = [](const ParamSet& params, uint64_t seed) -> std::unique_ptr<Trainer> {
    return std::make_unique<QLearning>(QLearningConfig::FromParams(params), seed);
  };
  return info;
}

}  // namespace mcsweep
