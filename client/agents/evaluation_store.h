// Storing what `mcsweep evaluate` measured of a sweep's trained models: one row per evaluation
// in `evaluations` (the job, the model's training episodes, the seeds, the episodes per seed,
// the step limit) and every episode in `evaluation_episodes`. The same evaluation run again
// (the same job, seeds, episodes and limit) replaces the stored one. It writes beside a running
// coordinator (SQLite in WAL mode: one writer at a time; it waits for the lock). The read model
// reads them back (ResultsReader::Evaluations).
#ifndef MCSWEEP_CLIENT_AGENTS_EVALUATION_STORE_H_
#define MCSWEEP_CLIENT_AGENTS_EVALUATION_STORE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/database/results_reader.h"
#include "common/status.h"

namespace mcsweep {

// Stores `evaluations` in the database at `path` (ours, not empty) in one transaction: all of
// them or, on failure, none. IoError when it cannot be written.
Status SaveEvaluations(const std::string& path, const std::vector<StoredEvaluation>& evaluations,
                       double now);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_AGENTS_EVALUATION_STORE_H_
