// The built-in algorithms as data: each one's name, environment, parameters (names, types,
// ranges, defaults, which may change during a run) and what a job of it costs, declared once in
// common/algorithms/ (qlearning_params.h, dqn_params.h, a2c_params.h). Parsing a sweep file,
// ranking and drawing a sweep, and validating its jobs need no more than this; the trainers that
// run them (worker/trainer.h) register against these declarations by name.
#ifndef MCSWEEP_COMMON_ALGORITHMS_REGISTRY_H_
#define MCSWEEP_COMMON_ALGORITHMS_REGISTRY_H_

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "common/algorithms/job_cost.h"
#include "common/params.h"
#include "common/status.h"

namespace mcsweep {

// Parameters every algorithm has.
inline constexpr std::string_view kEpisodesParam = "episodes";
inline constexpr std::string_view kMaxStepsParam = "max_steps";

struct AlgorithmSpec {
  std::string name;               // "qlearning"
  std::string environment;        // "MountainCar-v0" (common/algorithms/environments.h)
  std::string summary;            // one line for --help
  std::vector<ParamSpec> params;  // episodes and max_steps included
  // Reports also plot steps per episode: where the reward does not show how long an episode
  // took (the continuous car's reward is about the goal bonus, not the steps).
  bool plots_steps = false;
  // Precondition: `params` was resolved against `this->params`.
  std::function<JobCost(const ParamSet& params)> cost;
};

// All built-in algorithms, in a fixed order.
const std::vector<AlgorithmSpec>& Algorithms();

// The algorithm named `name`, or an InvalidArgument status listing the known names.
StatusOr<const AlgorithmSpec*> FindAlgorithm(std::string_view name);

// Every built-in algorithm's parameters, by name: what a sweep file is parsed against.
AlgorithmParams RegisteredAlgorithms();

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_ALGORITHMS_REGISTRY_H_
