#include "client/service/model_check.h"

#include "worker/model.h"

namespace mcsweep {

std::function<Status(const std::string& algorithm, std::string_view model)> RegisteredModelCheck() {
  return [](const std::string& algorithm, std::string_view bytes) -> Status {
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
