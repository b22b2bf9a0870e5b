#include "worker/models/program_artifact.h"

#include <vector>

#include "worker/checkpoint.h"
#include "worker/model.h"

namespace mcsweep {
namespace {

// The reader past the model header, when it is a program's artifact's.
StatusOr<CheckpointReader> ArtifactBody(std::string_view model) {
  auto r = CheckpointReader::Open(model, "model");
  if (!r.ok()) return Status::InvalidArgument("model: " + r.status().message());
  uint32_t version = 0;
  std::vector<char> name;
  if (!r->Get(&version) || version != kModelVersion || !r->GetVector(&name, 64)) {
    return Status::InvalidArgument("model: no header of version " + std::to_string(kModelVersion));
  }
  if (std::string_view(name.data(), name.size()) != kProgramArtifactAlgorithm) {
    return Status::InvalidArgument("model: a " + std::string(name.begin(), name.end()) +
                                   " agent, not a program's artifact");
  }
  return r;
}

}  // namespace

std::string SaveProgramArtifact(const ProgramArtifact& artifact) {
  std::string name = artifact.file_name;
  if (const size_t slash = name.rfind('/'); slash != std::string::npos) name.erase(0, slash + 1);
  if (name.size() > kMaxArtifactNameBytes) name.resize(kMaxArtifactNameBytes);
  ModelWriter w(kProgramArtifactAlgorithm);
  w.body().PutArray(name.data(), name.size());
  w.body().Put<uint8_t>(artifact.from_checkpoint ? 1 : 0);
  w.body().Put<int64_t>(artifact.episodes);
  w.body().PutArray(artifact.bytes.data(), artifact.bytes.size());
  return w.Finish();
}

bool IsProgramArtifact(std::string_view model) { return ArtifactBody(model).ok(); }

StatusOr<ProgramArtifact> LoadProgramArtifact(std::string_view model) {
  auto r = ArtifactBody(model);
  if (!r.ok()) return r.status();
  std::vector<char> name, bytes;
  uint8_t checkpoint = 0;
  ProgramArtifact out;
  if (!r->GetVector(&name, kMaxArtifactNameBytes) || !r->Get(&checkpoint) || checkpoint > 1 ||
      !r->Get(&out.episodes) || out.episodes < 0 || !r->GetVector(&bytes, kMaxModelBytes) ||
      !r->AtEnd()) {
    return Status::InvalidArgument("model: a program's artifact, truncated or corrupt");
  }
  out.file_name.assign(name.begin(), name.end());
  out.from_checkpoint = checkpoint == 1;
  out.bytes.assign(bytes.begin(), bytes.end());
  return out;
}

}  // namespace mcsweep
