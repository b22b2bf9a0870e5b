#include "common/algorithms/a2c_params.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <string>

#include "common/algorithms/environments.h"
#include "common/algorithms/exploration_params.h"

namespace mcsweep {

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

AlgorithmSpec A2cAlgorithm() {
  AlgorithmSpec spec;
  spec.name = "a2c";
  spec.environment = std::string(kMountainCarContinuousSpec.name);
  spec.summary = "advantage actor-critic with a Gaussian policy (paper section 7.2)";
  spec.params = A2cParams().specs();
  spec.plots_steps = true;
  spec.cost = [](const ParamSet& p) {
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
  return spec;
}

}  // namespace mcsweep
