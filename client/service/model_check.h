// The check a coordinator holds a worker's model to before it stores it.
#ifndef MCSWEEP_CLIENT_SERVICE_MODEL_CHECK_H_
#define MCSWEEP_CLIENT_SERVICE_MODEL_CHECK_H_

#include <functional>
#include <string>
#include <string_view>

#include "common/status.h"

namespace mcsweep {

// Whether a model's bytes are an agent of the registered trainer `algorithm` (worker/model.h's
// checks: its header, its trainer, every claimed size against the bytes): what a coordinator
// checks a worker's model with before storing it.
std::function<Status(const std::string& algorithm, std::string_view model)> RegisteredModelCheck();

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_SERVICE_MODEL_CHECK_H_
