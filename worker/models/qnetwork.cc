// DQN's model: its online network and input scaling, acting greedily on its Q-values.
#include "worker/models/qnetwork.h"

#include <memory>
#include <string>
#include <utility>

#include "worker/mlp.h"
#include "worker/model.h"

namespace mcsweep {
namespace {

// The online network and its input scaling: the greedy action of its Q-values.
class QNetworkModel : public AgentModel {
 public:
  QNetworkModel(std::unique_ptr<Mlp<float>> q, bool scaled)
      : q_(std::move(q)), scaled_(scaled), input_(2, 1) {}
  std::string_view algorithm() const override { return "dqn"; }
  std::string_view environment() const override { return MountainCar::kName; }
  double Act(const CarState& s) override { return QArgMax(Forward(s).col(0)); }
  double Value(const CarState& s) override { return Forward(s).col(0).maxCoeff(); }
  ModelParts Parts() const override {
    ModelParts p;
    p.scaled_inputs = scaled_;
    p.networks.emplace_back("q", q_->Dense());
    p.action = "argmax";
    return p;
  }

 private:
  Eigen::Map<const Mlp<float>::Matrix> Forward(const CarState& s) {
    float in[2];
    QNetworkInput(s, scaled_, in);
    input_(0, 0) = in[0];
    input_(1, 0) = in[1];
    return q_->Forward(input_);
  }

  std::unique_ptr<Mlp<float>> q_;
  bool scaled_;
  Mlp<float>::Matrix input_;
};

}  // namespace

StatusOr<std::unique_ptr<AgentModel>> LoadDqnModel(CheckpointReader& r) {
  std::unique_ptr<Mlp<float>> q = LoadNetwork(r);
  uint8_t scaled = 0;
  if (q == nullptr || q->inputs() != 2 || q->outputs() != MountainCar::kNumActions ||
      !r.Get(&scaled) || scaled > 1 || !r.AtEnd()) {
    return Status::InvalidArgument("model: not a Q-network of Mountain Car's 2 inputs and " +
                                   std::to_string(MountainCar::kNumActions) + " actions");
  }
  return std::unique_ptr<AgentModel>(std::make_unique<QNetworkModel>(std::move(q), scaled == 1));
}

}  // namespace mcsweep
