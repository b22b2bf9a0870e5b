// One run of a user's program for a job (docs/programs.md): the program started in the job's
// own directory (worker/child_process.h), told the job (worker/program_protocol.h), and its
// episodes taken in order while it keeps to the contract. Whatever it does wrong ends the run
// with the reason, the tail of its stderr, and its process group killed: a nonzero exit, an
// exit short of its episodes, a line that is not one of the protocol's (its number and first
// bytes in the reason), an episode out of order or past the job's, a line over the size limit,
// output faster than the rate limit, silence past the timeout, a checkpoint announced and not
// there, an artifact (its agent's file) named and not there or over its bound. One thread runs
// a program.
#ifndef MCSWEEP_WORKER_PROGRAM_RUN_H_
#define MCSWEEP_WORKER_PROGRAM_RUN_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/status.h"
#include "common/steady_seconds.h"
#include "worker/program_protocol.h"

namespace mcsweep {

struct ProgramRunOptions {
  std::string command;      // what the worker's operator declared for the program's name
  std::string working_dir;  // the job's own directory (it must exist)
  ProgramJob job;
  int64_t first_episode = 0;       // where this run starts (a resume: the checkpoint's next)
  int64_t stop_after = 0;          // a scheduler's rung: end after this many episodes; 0: all
  double timeout_seconds = 600;    // the longest silence
  double exit_grace_seconds = 10;  // after its last episode, how long it has to exit
  size_t max_line_bytes = 1 << 20;
  int64_t max_bytes_per_second = int64_t{64} << 20;  // of stdout, over any whole second
  int64_t max_checkpoint_bytes = int64_t{8} << 20;
  int64_t max_artifact_bytes = int64_t{8} << 20;  // of a file its artifact line names
  // How often to ask for a checkpoint ({"checkpoint": true}); 0: never. A program that never
  // answers is not failed for it.
  double checkpoint_every_seconds = 0;
  int64_t max_processes = 0;  // the program and all it starts, at once (ChildLimits); 0: no bound
  // What its job holds (ChildLimits): the cores it is pinned to (empty: none), its memory bound
  // in bytes (0: none), and the variables that tell it so (CUDA_VISIBLE_DEVICES, ...).
  std::vector<int> cpu_ids;
  int64_t memory_bytes = 0;
  std::vector<std::string> env;
  // What the silence, the grace after the last episode, the checkpoint cadence and the byte rate
  // are timed by: the worker's injected clock (seconds). Each wait for a line is at most 0.1 s of
  // real time, after which the clock is read again.
  std::function<double()> clock = SteadySeconds;
};

// Whose a failed run is.
enum class RunFault {
  kNone,
  kCannotStart,  // the command cannot run here: it did not start, or the shell found no such
                 // command (exit 126 or 127 before a line)
  kProgram,      // the program failed: an exit code, silence past the timeout, no exit
  kContract,     // it broke the protocol: a bad or too long line, an episode out of order, a
                 // checkpoint that is not one, too much output, too few episodes
};

struct ProgramRunResult {
  Status status;         // OK: it ran to its end (or to stop_after)
  RunFault fault = RunFault::kNone;  // not OK: whose it is
  int64_t episodes = 0;  // the episodes it produced in all (first_episode included)
  std::optional<ProgramCheckpoint> checkpoint;  // the last one it announced, checked
  std::optional<ProgramArtifactFile> artifact;  // the last agent it named, checked, its bytes read
  std::string stderr_tail;
};

// Runs the program until it ends, `stop` is set, or it breaks the contract. `on_episode` sees
// each episode in order (return false to stop the run, as for a trainer); `on_checkpoint` each
// checkpoint announced once the file was found complete (an error from it fails the run).
ProgramRunResult RunProgram(const ProgramRunOptions& options,
                            const std::function<bool(const ProgramEpisode&)>& on_episode,
                            const std::function<Status(const ProgramCheckpoint&)>& on_checkpoint,
                            const std::atomic<bool>* stop = nullptr);

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_PROGRAM_RUN_H_
