#include "worker/param_schedule.h"

#include <fmt/format.h>

namespace mcsweep {

StatusOr<ParamSchedule> ParamSchedule::FromAssignment(const TrainerInfo& info,
                                                      const wire::JobAssignment& assignment) {
  auto base = ParamSetFromJson(info.name, info.params, assignment.params_json());
  if (!base.ok()) return base.status();
  ParamSchedule schedule;
  schedule.episodes_ = base->Int(kEpisodesParam);
  schedule.steps_.emplace_back(0, std::move(base).value());
  if (assignment.changes_size() > kMaxParamChanges) {
    return Status::InvalidArgument(fmt::format("{} parameter changes; at most {}",
                                               assignment.changes_size(), kMaxParamChanges));
  }
  for (const wire::ParamChange& change : assignment.changes()) {
    const int64_t after = schedule.steps_.back().first;
    if (change.episode() <= after || change.episode() >= schedule.episodes_) {
      return Status::InvalidArgument(
          fmt::format("a parameter change at episode {}: changes ascend, each after {} and "
                      "before the job's {} episodes",
                      change.episode(), after, schedule.episodes_));
    }
    auto params = ParamSetFromJson(info.name, info.params, change.params_json());
    if (!params.ok()) {
      return Status::InvalidArgument(fmt::format("the parameter change at episode {}: {}",
                                                 change.episode(), params.status().message()));
    }
    if (const Status s = CheckParamChange(info.params, schedule.steps_.back().second, *params);
        !s.ok()) {
      return Status::InvalidArgument(
          fmt::format("the parameter change at episode {}: {}", change.episode(), s.message()));
    }
    schedule.steps_.emplace_back(change.episode(), std::move(params).value());
  }
  return schedule;
}

const ParamSet& ParamSchedule::At(int64_t episode) const {
  size_t i = 0;
  while (i + 1 < steps_.size() && steps_[i + 1].first <= episode) ++i;
  return steps_[i].second;
}

int64_t ParamSchedule::NextChangeAfter(int64_t episode) const {
  for (const auto& [from, params] : steps_) {
    if (from > episode) return from;
  }
  return 0;
}

}  // namespace mcsweep
