// A greedy evaluation's schedule, as a trainer's parameters declare it (eval_every,
// eval_episodes, eval_keep_best); what it runs is worker/evaluation.h's. Header-only.
#ifndef MCSWEEP_COMMON_ALGORITHMS_EVALUATION_PARAMS_H_
#define MCSWEEP_COMMON_ALGORITHMS_EVALUATION_PARAMS_H_

#include <cstdint>

#include "common/algorithms/param_binding.h"

namespace mcsweep {

struct EvaluationSchedule {
  int64_t every = 0;
  int64_t episodes = 10;
  bool keep_best = false;  // the job keeps the agent of its best evaluation, not its last

  // Whether an evaluation follows training episode `episode` (0-based).
  bool DueAfter(int64_t episode) const { return every > 0 && (episode + 1) % every == 0; }
};

// Its parameters, for a trainer's binding to Include.
inline ParamBinding<EvaluationSchedule> EvaluationBinding() {
  ParamBinding<EvaluationSchedule> b;
  b.Int("eval_every", &EvaluationSchedule::every, 0, 100000000,
        "greedy evaluation every this many episodes; 0 = never")
      .Int("eval_episodes", &EvaluationSchedule::episodes, 1, 100000,
           "episodes per greedy evaluation")
      .Bool("eval_keep_best", &EvaluationSchedule::keep_best,
            "the job's model is the agent of its best evaluation (the first of equals), not its "
            "last");
  return b;
}

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_ALGORITHMS_EVALUATION_PARAMS_H_
