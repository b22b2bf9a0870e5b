// ParamSchedule: the parameters a job trains with over its episodes: its assignment's own, then
// each of its schedule's changes (JobAssignment.changes) from the episode it names. Built from
// what the coordinator sent, so every claim in it is checked: changes ascend, each after episode
// 0 and before the job's last, at most kMaxParamChanges, each a whole parameter set of the
// trainer that differs from the one before only where a parameter can change. Plain value.
#ifndef MCSWEEP_WORKER_PARAM_SCHEDULE_H_
#define MCSWEEP_WORKER_PARAM_SCHEDULE_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "common/params.h"
#include "common/status.h"
#include "proto/mcsweep.pb.h"
#include "worker/trainer.h"

namespace mcsweep {

inline constexpr int kMaxParamChanges = 1000;

class ParamSchedule {
 public:
  // InvalidArgument saying which change is wrong, and how.
  static StatusOr<ParamSchedule> FromAssignment(const TrainerInfo& info,
                                                const wire::JobAssignment& assignment);

  // The parameters of 0-based episode `episode`.
  const ParamSet& At(int64_t episode) const;
  // The first change after `episode` (its episode, or 0 when none is left).
  int64_t NextChangeAfter(int64_t episode) const;
  // The job's episodes (the assignment's `episodes`).
  int64_t episodes() const { return episodes_; }

 private:
  std::vector<std::pair<int64_t, ParamSet>> steps_;  // (from episode, parameters), from 0
  int64_t episodes_ = 0;
};

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_PARAM_SCHEDULE_H_
