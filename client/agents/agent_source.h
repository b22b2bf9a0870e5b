// What the agent commands (evaluate, play, export-model) share: the database they read, and a
// job's stored model checked and loaded, refused with the reason a user can act on (no model
// kept by the sweep's rule, a cancelled job, a model of another format version). Internal to
// client/agents/.
#ifndef MCSWEEP_CLIENT_AGENTS_AGENT_SOURCE_H_
#define MCSWEEP_CLIENT_AGENTS_AGENT_SOURCE_H_

#include <cstdint>
#include <memory>
#include <string>

#include "common/database/results_reader.h"
#include "common/status.h"
#include "worker/model.h"

namespace mcsweep {

// `db`, or ./mcsweep.db when empty (where `mcsweep run` writes); the path opened in `path`.
StatusOr<std::unique_ptr<ResultsReader>> OpenAgentDatabase(const std::string& db,
                                                           std::string* path);

// A job's stored model, checked: InvalidArgument (exit 2) for an unknown job, a cancelled one,
// one without a model (saying what its sweep's models: rule keeps) and a model that does not
// load.
struct JobModel {
  JobResult job;
  StoredModel stored;
  std::unique_ptr<AgentModel> model;
};
StatusOr<JobModel> LoadJobModel(ResultsReader& reader, int64_t job_id);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_AGENTS_AGENT_SOURCE_H_
