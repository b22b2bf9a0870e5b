#include "common/algorithms/dqn_params.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <string>

#include "common/algorithms/environments.h"
#include "common/algorithms/exploration_params.h"

namespace mcsweep {

const ParamBinding<DqnConfig>& DqnParams() {
  static const ParamBinding<DqnConfig> binding = [] {
    using C = DqnConfig;
    ParamBinding<C> b;
    b.Real("lr", &C::lr, Interval::OpenClosed(0, 1), "Adam learning rate")
        .Real("gamma", &C::gamma, Interval::Closed(0, 1), "discount rate")
        .IntList("hidden", &C::hidden, 1, 4096, "hidden layer sizes (ReLU)")
        .Int("batch_size", &C::batch_size, 1, 65536, "transitions per gradient step")
        .Int("replay_size", &C::replay_size, 1, 100000000, "replay memory capacity")
        .Int("target_update", &C::target_update, 0, 100000000,
             "env steps between target-network syncs; 0 = targets from the online network")
        .Bool("double_dqn", &C::double_dqn,
              "online network picks the next action, target values it")
        .Choice("loss", &C::huber, {{"mse", false}, {"huber", true}}, "TD-error loss")
        .Int("train_every", &C::train_every, 1, 1000000, "env steps between gradient steps")
        .Int("learning_starts", &C::learning_starts, 0, 100000000,
             "env steps before the first gradient step")
        .Int("gradient_steps", &C::gradient_steps, 1, 10000,
             "gradient steps at each training point")
        .Int("exploration_steps", &C::exploration_steps, 0, 100000000,
             "> 0: epsilon falls linearly to epsilon_min over this many env steps "
             "(instead of epsilon_decay per episode)")
        .Real("max_grad_norm", &C::max_grad_norm, Interval::Closed(0, 1e6),
              "> 0: clip the gradient's L2 norm to this")
        .Bool("scale_inputs", &C::scale_inputs,
              "feed the network position and velocity scaled to [-1, 1]")
        .Choice("lr_schedule", &C::lr_linear, {{"constant", false}, {"linear", true}},
                "linear: lr falls towards 0 over the run's episodes");
    AddEpsilonParams(b);
    b.Include(&C::eval, EvaluationBinding())
        .Declare(IntParam(std::string(kEpisodesParam), 5000, 1, 100000000, "training episodes"))
        .Int(std::string(kMaxStepsParam), &C::max_steps, 1, 100000000, "step limit per episode")
        .Changeable({"lr", "gamma", "epsilon", "epsilon_decay", "epsilon_min", "max_grad_norm"})
        .OnlyWhen({"epsilon_decay"}, "exploration_steps", {int64_t{0}});
    return b;
  }();
  return binding;
}

DqnConfig DqnConfig::FromParams(const ParamSet& params) {
  DqnConfig c = DqnParams().Read(params);
  c.episodes = params.Int(std::string(kEpisodesParam));
  return c;
}

AlgorithmSpec DqnAlgorithm() {
  AlgorithmSpec spec;
  spec.name = "dqn";
  spec.environment = std::string(kMountainCarSpec.name);
  spec.summary = "deep Q-network with experience replay (paper section 7.1)";
  spec.params = DqnParams().specs();
  spec.cost = [](const ParamSet& p) {
    std::vector<int64_t> sizes = {2};
    for (const int64_t h : p.IntList("hidden")) sizes.push_back(h);
    sizes.push_back(kMountainCarSpec.actions);
    int64_t widest = 0;
    for (const int64_t s : sizes) widest = std::max(widest, s);
    // Weights, gradients and two Adam moments, a target copy; a batch of activations both ways.
    const int64_t weights = DenseParameters(sizes);
    const int64_t network = (4 + (p.Int("target_update") > 0 ? 1 : 0)) * weights;
    const int64_t activations =
        4 * p.Int("batch_size") * widest * static_cast<int64_t>(sizes.size());
    const int64_t replay = p.Int("replay_size") * 7;  // state, action, reward, next state, done
    const int64_t floats = network + activations + replay;
    const std::string what =
        replay > network
            ? fmt::format("replay_size {}: {} transitions", p.Int("replay_size"),
                          p.Int("replay_size"))
            : fmt::format("hidden [{}]: {} weights", LayersText(p.IntList("hidden")), weights);
    return JobCost{floats * int64_t{sizeof(float)}, what};
  };
  return spec;
}

}  // namespace mcsweep
