#include "common/algorithms/qlearning_params.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <string>

#include "common/algorithms/environments.h"
#include "common/algorithms/exploration_params.h"

namespace mcsweep {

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
        .Changeable({"alpha", "gamma", "epsilon", "epsilon_decay", "epsilon_min"})
        .OnlyWhen({"epsilon", "epsilon_decay", "epsilon_min"}, "policy",
                  {std::string("epsilon_greedy")});
    return b;
  }();
  return binding;
}

QLearningConfig QLearningConfig::FromParams(const ParamSet& params) {
  return QLearningParams().Read(params);
}

AlgorithmSpec QLearningAlgorithm() {
  AlgorithmSpec spec;
  spec.name = "qlearning";
  spec.environment = std::string(kMountainCarSpec.name);
  spec.summary = "tabular Q-learning over a bins x bins grid (paper sections 3-6)";
  spec.params = QLearningParams().specs();
  spec.cost = [](const ParamSet& p) {
    const int64_t bins = p.Int("bins");
    return JobCost{bins * bins * kMountainCarSpec.actions * int64_t{sizeof(double)},
                   fmt::format("bins {}: a {} x {} x 3 Q table", bins, bins, bins)};
  };
  return spec;
}

}  // namespace mcsweep
