// The lines a user's program and its worker exchange (docs/programs.md), version 1, parsed and
// written here and nowhere else. In, the first line of the program's stdin: the job (its ids,
// seed, episodes, parameters, where to resume from and where to put checkpoints); then control
// lines. Out, one JSON object a line on its stdout: an episode, a checkpoint written, or its
// trained agent's file (an artifact) written. Every
// line is checked before anything of it is used: a known shape, finite numbers, bounded names
// and counts; the reason says what is wrong. Pure functions, safe from any thread.
#ifndef MCSWEEP_WORKER_PROGRAM_PROTOCOL_H_
#define MCSWEEP_WORKER_PROGRAM_PROTOCOL_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "common/records.h"
#include "common/status.h"

namespace mcsweep {

// 2: the job line has `resources` (its cores, GPUs and memory bound); a version-1 program reads
// nothing it did not have.
inline constexpr int kProgramProtocolVersion = 2;
// Bounds on what a line may carry.
inline constexpr size_t kMaxCheckpointPathBytes = 4096;

// What the worker tells the program first.
struct ProgramJob {
  int64_t job_id = 0;
  int64_t sweep_id = 0;
  uint64_t seed = 0;
  int64_t episodes = 0;
  std::string params_json;            // the job's parameters, a JSON object
  std::optional<std::string> resume;  // a checkpoint to resume from
  std::string checkpoint_dir;
  // What it holds on its worker: the cores it is pinned to (empty: not pinned), their count,
  // its GPUs (as CUDA_VISIBLE_DEVICES numbers them on the worker) and its memory bound (0: none).
  std::vector<int> cpu_ids;
  int64_t cpus = 1;
  std::vector<int> gpu_ids;
  int64_t memory_mib = 0;
};

// A job's parameters (ParamSet::ToJson() text) as a program gets them: all but the episodes,
// which come as a field of their own; and the episodes. InvalidArgument without an episode
// count.
StatusOr<std::pair<std::string, int64_t>> ProgramParamsAndEpisodes(const std::string& json);

// The job as the first line of the program's stdin (no newline).
std::string ProgramJobLine(const ProgramJob& job);
// A job asked for (mcsweep ask): the job's line as a program gets it (no resume, no checkpoint
// directory), with what a tell of it must show: its attempt, its ticket, and how long the
// coordinator waits between two tells.
struct AskedJob {
  ProgramJob job;
  int attempt = 0;
  std::string ticket;
  double timeout_seconds = 0;
};
std::string AskedJobLine(const AskedJob& asked);
// An AskedJobLine read back; InvalidArgument saying what is missing or wrong.
StatusOr<AskedJob> ParseAskedJobLine(std::string_view line);

// Control lines: write a checkpoint at the next episode boundary; end after episode `k` (with a
// checkpoint), a scheduler's rung.
std::string CheckpointRequestLine();
std::string StopAfterLine(int64_t episodes);

// An episode the program reports: {"episode": i, "reward": r, "steps": s, "metrics": {...}}.
struct ProgramEpisode {
  int64_t episode = 0;
  double reward = 0;
  int64_t steps = 0;
  std::vector<std::pair<std::string, double>> metrics;  // in the line's order
};
// A checkpoint the program has written, complete: {"checkpoint": PATH, "episode": i}, the state
// after episodes [0, i].
struct ProgramCheckpoint {
  std::string path;
  int64_t episode = 0;
  std::string bytes;  // the file's contents, read once when RunProgram checked it
};
// Its trained agent, a file of its own making, complete: {"artifact": PATH, "episode": i}, the
// agent after episodes [0, i]; the latest one named is what the sweep keeps of the job.
struct ProgramArtifactFile {
  std::string path;
  int64_t episode = 0;
  std::string bytes;  // the file's contents, read once when RunProgram checked it
};
using ProgramLine = std::variant<ProgramEpisode, ProgramCheckpoint, ProgramArtifactFile>;

// The episode as every part of mcsweep keeps one (no goal flag, epsilon or evaluation; the
// wall time left at 0 for the caller).
EpisodeResult AsEpisodeResult(const ProgramEpisode& e);

// One line of the program's stdout; InvalidArgument saying what is wrong with it.
StatusOr<ProgramLine> ParseProgramLine(std::string_view line);

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_PROGRAM_PROTOCOL_H_
