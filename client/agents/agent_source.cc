#include "client/agents/agent_source.h"

#include <filesystem>

#include "client/commands.h"

namespace mcsweep {

StatusOr<std::unique_ptr<ResultsReader>> OpenAgentDatabase(const std::string& db,
                                                           std::string* path) {
  *path = db;
  if (path->empty()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(kDefaultDatabase, ec)) {
      return Status::InvalidArgument(std::string("no ./") + kDefaultDatabase +
                                     " here (where mcsweep run writes): give --db FILE");
    }
    *path = kDefaultDatabase;
  }
  auto reader = ResultsReader::Open(*path);
  if (!reader.ok()) return Status::InvalidArgument(reader.status().message());
  return reader;
}

}  // namespace mcsweep
