#include "worker/model.h"

#include <vector>

namespace mcsweep {

ModelWriter::ModelWriter(std::string_view algorithm) {
  w_.Put<uint32_t>(kModelVersion);
  w_.PutArray(algorithm.data(), algorithm.size());
}

StatusOr<std::unique_ptr<AgentModel>> LoadModel(std::string_view bytes) {
  auto r = CheckpointReader::Open(bytes, "model");
  if (!r.ok()) return Status::InvalidArgument("model: " + r.status().message());
  uint32_t version = 0;
  if (!r->Get(&version)) return Status::InvalidArgument("model: no format version");
  if (version != kModelVersion) {
    return Status::InvalidArgument("model: format version " + std::to_string(version) +
                                   "; this mcsweep reads version " + std::to_string(kModelVersion));
  }
  std::vector<char> name;
  if (!r->GetVector(&name, 64)) return Status::InvalidArgument("model: no algorithm name");
  const std::string algorithm(name.begin(), name.end());
  if (algorithm == "qlearning") return LoadQLearningModel(*r);
  if (algorithm == "dqn") return LoadDqnModel(*r);
  if (algorithm == "a2c") return LoadA2cModel(*r);
  if (algorithm == "program") {
    return Status::InvalidArgument(
        "model: a program's own file (its artifact), which only the program can run: this "
        "needs a built-in trainer's agent (qlearning, dqn, a2c)");
  }
  return Status::InvalidArgument("model: of an unknown algorithm '" + algorithm + "'");
}

}  // namespace mcsweep
