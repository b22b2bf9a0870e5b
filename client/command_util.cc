#include "client/command_util.h"

#include <fstream>
#include <sstream>
#include <thread>

#include "worker/trainer.h"

namespace mcsweep {

int Fail(std::ostream& err, std::string_view command, const Status& status) {
  err << "mcsweep " << command << ": " << status.message() << "\n";
  return status.ExitCode();
}

StatusOr<std::string> ReadSpec(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::InvalidArgument(path + ": cannot read the sweep file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

AlgorithmParams RegisteredAlgorithms() {
  AlgorithmParams out;
  for (const TrainerInfo& t : Trainers()) out[t.name] = t.params;
  return out;
}

std::map<std::string, std::string> RegisteredEnvironments() {
  std::map<std::string, std::string> out;
  for (const TrainerInfo& t : Trainers()) out[t.name] = t.environment;
  return out;
}

int DefaultThreads(int requested) {
  if (requested > 0) return requested;
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

Status FromWireError(const wire::Error& e) {
  switch (e.code()) {
    case wire::Error::BAD_REQUEST:
      return Status::InvalidArgument(e.message());
    case wire::Error::NOT_FOUND:
      return Status::NotFound(e.message());
    default:
      return Status::Internal(e.message());
  }
}

}  // namespace mcsweep
