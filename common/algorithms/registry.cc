#include "common/algorithms/registry.h"

#include "common/algorithms/a2c_params.h"
#include "common/algorithms/dqn_params.h"
#include "common/algorithms/qlearning_params.h"

namespace mcsweep {

const std::vector<AlgorithmSpec>& Algorithms() {
  static const std::vector<AlgorithmSpec> kAlgorithms = {
      QLearningAlgorithm(),
      DqnAlgorithm(),
      A2cAlgorithm(),
  };
  return kAlgorithms;
}

StatusOr<const AlgorithmSpec*> FindAlgorithm(std::string_view name) {
  std::string known;
  for (const AlgorithmSpec& a : Algorithms()) {
    if (a.name == name) return &a;
    known += (known.empty() ? "" : ", ") + a.name;
  }
  return Status::InvalidArgument("unknown algorithm '" + std::string(name) + "'; expected one of " +
                                 known);
}

AlgorithmParams RegisteredAlgorithms() {
  AlgorithmParams out;
  for (const AlgorithmSpec& a : Algorithms()) out[a.name] = a.params;
  return out;
}

}  // namespace mcsweep
