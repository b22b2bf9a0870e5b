#include "client/agents/agent_source.h"

#include "client/command_util.h"

namespace mcsweep {

StatusOr<std::unique_ptr<ResultsReader>> OpenAgentDatabase(const std::string& db,
                                                           std::string* path) {
  auto given = DatabaseOrDefault(db, "--db FILE");
  if (!given.ok()) return given.status();
  *path = *given;
  auto reader = ResultsReader::Open(*path);
  if (!reader.ok()) return Status::InvalidArgument(reader.status().message());
  return reader;
}

}  // namespace mcsweep
