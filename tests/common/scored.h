// Hand-made job results scored as the database scores them (common/database/objective_sql.h)
// under the two objectives a sweep defaults to: reward over 100 episodes reads final_ma100 to
// the bit, eval the last evaluation.
#ifndef MCSWEEP_TESTS_COMMON_SCORED_H_
#define MCSWEEP_TESTS_COMMON_SCORED_H_

#include <vector>

#include "common/objective.h"
#include "common/records.h"

namespace mcsweep::test {

inline std::vector<JobResult> Scored(std::vector<JobResult> jobs,
                                     Objective::Kind kind = Objective::Kind::kReward) {
  for (JobResult& j : jobs) {
    j.scores = {kind == Objective::Kind::kEval ? j.last_eval : j.final_moving_average};
  }
  return jobs;
}

}  // namespace mcsweep::test

#endif  // MCSWEEP_TESTS_COMMON_SCORED_H_
