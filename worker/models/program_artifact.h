// A user's program's trained agent as a sweep keeps it (docs/programs.md): the file the program
// named in an {"artifact": PATH, "episode": i} line, or its last checkpoint when it named none,
// kept byte for byte with its file's name. mcsweep cannot run it (only the program knows what it
// holds): export-model writes it back as it was written, and evaluate and play say they need a
// built-in trainer's agent.
//
// Format: a model (worker/model.h's header, algorithm "program"), whose body is the file's name
// (its last path component), whether it is a checkpoint, the episodes it was written after and
// the file's bytes.
#ifndef MCSWEEP_WORKER_MODELS_PROGRAM_ARTIFACT_H_
#define MCSWEEP_WORKER_MODELS_PROGRAM_ARTIFACT_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "common/status.h"

namespace mcsweep {

// The algorithm name a program's artifact is stored under, as its sweep's jobs are.
inline constexpr std::string_view kProgramArtifactAlgorithm = "program";
// The longest file name kept with it.
inline constexpr size_t kMaxArtifactNameBytes = 255;
// The largest file kept: what a worker sends with a job's end (kMaxModelBytes), less room for
// the header and the name.
inline constexpr int64_t kMaxArtifactBytes = (int64_t{8} << 20) - 4096;

struct ProgramArtifact {
  std::string file_name;         // as the program named it, without its directories
  bool from_checkpoint = false;  // its last checkpoint, the program having named no artifact
  int64_t episodes = 0;          // written after episodes [0, episodes)
  std::string bytes;             // the file, as it was written
};

// The model bytes that keep `artifact` (its name cut to its last component and to
// kMaxArtifactNameBytes).
std::string SaveProgramArtifact(const ProgramArtifact& artifact);
// Whether `model` is a program's artifact (its header says algorithm "program"), whatever else
// it holds.
bool IsProgramArtifact(std::string_view model);
// The artifact `model` holds; InvalidArgument saying what is wrong otherwise.
StatusOr<ProgramArtifact> LoadProgramArtifact(std::string_view model);

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_MODELS_PROGRAM_ARTIFACT_H_
