// Q-learning's model: its Q-table and bins, acting greedily.
#include "worker/models/qtable.h"

#include <memory>
#include <utility>
#include <vector>

#include "worker/model.h"

namespace mcsweep {
namespace {

// A Q-table and its bins: the state's bins as in training, then the greedy action.
class QTableModel : public AgentModel {
 public:
  QTableModel(int bins, std::vector<double> q) : bins_(bins), q_(std::move(q)) {}
  std::string_view algorithm() const override { return "qlearning"; }
  std::string_view environment() const override { return MountainCar::kName; }
  double Act(const CarState& s) override { return QTableArgMax(Row(s)); }
  double Value(const CarState& s) override { return Row(s)[QTableArgMax(Row(s))]; }
  // The table starts at zero, and every update of a visited bin moves one of its values (each
  // step's reward is -1): a bin of three zeros was never visited.
  bool Learnt(const CarState& s) override {
    const double* q = Row(s);
    return !(q[0] == 0.0 && q[1] == 0.0 && q[2] == 0.0);
  }
  ModelParts Parts() const override {
    ModelParts p;
    p.bins = bins_;
    p.position_scale = QTablePositionScale(bins_);
    p.velocity_scale = QTableVelocityScale(bins_);
    p.q = q_;
    p.action = "argmax";
    return p;
  }

 private:
  const double* Row(const CarState& s) const {
    const int p =
        QTableBin(s.position, MountainCarBounds::kMinPosition, QTablePositionScale(bins_), bins_);
    const int v =
        QTableBin(s.velocity, -MountainCarBounds::kMaxSpeed, QTableVelocityScale(bins_), bins_);
    return q_.data() + static_cast<size_t>(p * bins_ + v) * MountainCar::kNumActions;
  }

  int bins_;
  std::vector<double> q_;
};

}  // namespace

StatusOr<std::unique_ptr<AgentModel>> LoadQLearningModel(CheckpointReader& r) {
  int32_t bins = 0;
  std::vector<double> q;
  if (!r.Get(&bins) || bins < 2 || bins > 1000 ||
      !r.GetVector(&q, static_cast<size_t>(bins) * bins * MountainCar::kNumActions) ||
      q.size() != static_cast<size_t>(bins) * bins * MountainCar::kNumActions || !r.AtEnd()) {
    return Status::InvalidArgument("model: not a Q-table of 2 to 1,000 bins a dimension");
  }
  return std::unique_ptr<AgentModel>(std::make_unique<QTableModel>(bins, std::move(q)));
}

}  // namespace mcsweep
