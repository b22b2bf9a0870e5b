// A2C's model: the actor's mean action as the environment receives it, and the critic's value.
#include "worker/models/actor_critic.h"

#include <memory>
#include <utility>

#include "worker/mlp.h"
#include "worker/model.h"

namespace mcsweep {
namespace {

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

}  // namespace mcsweep
