#include "client/query/score_bounds.h"

#include <algorithm>

#include "common/algorithms/environments.h"
#include "common/algorithms/registry.h"
#include "common/params.h"
#include "common/text.h"

namespace mcsweep {

ScoreBounds ScoreBoundsOf(const std::string& algorithm, const std::vector<JobResult>& jobs,
                          const Objective& metric) {
  ScoreBounds bounds;
  auto spec = FindAlgorithm(algorithm);
  if (!spec.ok() || metric.kind == Objective::Kind::kMetric ||
      metric.kind == Objective::Kind::kEnvSteps) {
    return bounds;
  }
  const EnvironmentSpec* env = FindEnvironment((*spec)->environment);
  if (env == nullptr) return bounds;
  if (env->reward_is_minus_steps) {
    int64_t longest = 0;
    for (const JobResult& j : jobs) {
      if (const auto steps = ParseInt(ParamText(j.params_json, "max_steps"))) {
        longest = std::max(longest, *steps);
      }
    }
    if (metric.kind == Objective::Kind::kEval) longest = env->gym_time_limit;
    if (longest > 0) bounds = {-static_cast<double>(longest), -1};
    if (longest > 0 && metric.kind == Objective::Kind::kSteps) {
      bounds = {1, static_cast<double>(longest)};
    }
  } else if (metric.kind == Objective::Kind::kSteps) {
    bounds.low = 1;
  } else {
    bounds.high = env->max_reward;
  }
  return bounds;
}

}  // namespace mcsweep
