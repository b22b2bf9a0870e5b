// Storing what `mcsweep evaluate` measured of a sweep's trained models: one row per evaluation
// in `evaluations` (the job, the model's training episodes, the seeds, the episodes per seed,
// the step limit) and every episode in `evaluation_episodes`. The same evaluation run again
// (the same job, seeds, episodes and limit) replaces the stored one. It writes beside a running
// coordinator (SQLite in WAL mode: one writer at a time; it waits for the lock).
#ifndef MCSWEEP_COMMON_DATABASE_EVALUATION_STORE_H_
#define MCSWEEP_COMMON_DATABASE_EVALUATION_STORE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/records.h"
#include "common/status.h"

namespace mcsweep {

struct StoredEvaluation {
  int64_t job_id = 0;
  int64_t model_episodes = 0;  // the training episodes of the model evaluated
  uint64_t first_seed = 0, last_seed = 0;
  int64_t episodes = 0;  // per seed
  int64_t max_steps = 0;
  std::vector<EvaluationEpisode> rows;  // by seed, then episode
};

// Stores `evaluations` in the database at `path` (ours, not empty) in one transaction: all of
// them or, on failure, none. IoError when it cannot be written.
Status SaveEvaluations(const std::string& path, const std::vector<StoredEvaluation>& evaluations,
                       double now);

// The evaluations stored of `job_id`, the newest last, with their episodes; from the database
// at `path`, read-only.
StatusOr<std::vector<StoredEvaluation>> LoadEvaluations(const std::string& path, int64_t job_id);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_DATABASE_EVALUATION_STORE_H_
