#include "client/service/model_check.h"

#include "common/program_params.h"
#include "worker/model.h"
#include "worker/models/program_artifact.h"

namespace mcsweep {

std::function<Status(const std::string& algorithm, std::string_view model)> RegisteredModelCheck() {
  return [](const std::string& algorithm, std::string_view bytes) -> Status {
    // A program's agent is its own file, kept as it was written: only its container is checked.
    if (algorithm == kProgramAlgorithm) {
      auto artifact = LoadProgramArtifact(bytes);
      if (!artifact.ok()) {
        return Status::InvalidArgument("is not one: " + artifact.status().message());
      }
      return Status::Ok();
    }
    auto model = LoadModel(bytes);
    if (!model.ok()) return Status::InvalidArgument("is not one: " + model.status().message());
    if ((*model)->algorithm() != algorithm) {
      return Status::InvalidArgument("is a " + std::string((*model)->algorithm()) +
                                     " agent; the job is of " + algorithm);
    }
    return Status::Ok();
  };
}

}  // namespace mcsweep
