// What the agent commands (evaluate, play, export-model) share: the database they read, and a
// job's stored model (client/agent_view/job_model.h). Internal to client/agents/.
#ifndef MCSWEEP_CLIENT_AGENTS_AGENT_SOURCE_H_
#define MCSWEEP_CLIENT_AGENTS_AGENT_SOURCE_H_

#include <cstdint>
#include <memory>
#include <string>

#include "client/agent_view/job_model.h"
#include "common/database/results_reader.h"
#include "common/status.h"

namespace mcsweep {

// `db`, or ./mcsweep.db when empty (where `mcsweep run` writes); the path opened in `path`.
StatusOr<std::unique_ptr<ResultsReader>> OpenAgentDatabase(const std::string& db,
                                                           std::string* path);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_AGENTS_AGENT_SOURCE_H_
