#include "client/query/score_bounds.h"

#include <algorithm>

#include "common/params.h"
#include "common/text.h"
#include "worker/mountain_car.h"
#include "worker/trainer.h"

namespace mcsweep {

ScoreBounds ScoreBoundsOf(const std::string& algorithm, const std::vector<JobResult>& jobs,
                          const Objective& metric) {
  ScoreBounds bounds;
  auto trainer = FindTrainer(algorithm);
  if (!trainer.ok() || metric.kind == Objective::Kind::kMetric ||
      metric.kind == Objective::Kind::kEnvSteps) {
    return bounds;
  }
  const std::string& environment = (*trainer)->environment;
  if (environment == MountainCar::kName) {
    int64_t longest = 0;
    for (const JobResult& j : jobs) {
      if (const auto steps = ParseInt(ParamText(j.params_json, "max_steps"))) {
        longest = std::max(longest, *steps);
      }
    }
    if (metric.kind == Objective::Kind::kEval) longest = MountainCar::kGymTimeLimit;
    if (longest > 0) bounds = {-static_cast<double>(longest), -1};
    if (longest > 0 && metric.kind == Objective::Kind::kSteps) {
      bounds = {1, static_cast<double>(longest)};
    }
  } else if (metric.kind == Objective::Kind::kSteps) {
    bounds.low = 1;
  } else if (environment == MountainCarContinuous::kName) {
    bounds.high = MountainCarContinuous::kGoalReward;
  }
  return bounds;
}

}  // namespace mcsweep
