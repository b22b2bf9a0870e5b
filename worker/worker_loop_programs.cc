// The Worker's methods (worker/worker_loop.h) that run a user's program's job (docs/programs.md):
// the program its operator declared for the sweep's name, started in a directory of the job's
// own, given the job and its resume point, its episodes and checkpoints handed to the I/O thread
// as a trainer's are.
#include <spdlog/spdlog.h>
#include <stdlib.h>

#include <filesystem>

#include "common/file_system.h"
#include "common/program_params.h"
#include "common/resources.h"
#include "common/steady_seconds.h"
#include "common/text.h"
#include "worker/models/program_artifact.h"
#include "worker/program_run.h"
#include "worker/worker_loop.h"

namespace mcsweep {
namespace {

namespace fs = std::filesystem;

// A failure's reason with the end of the program's stderr, on one line.
std::string WithStderr(const std::string& reason, const std::string& tail) {
  if (tail.empty()) return reason;
  std::string flat = tail.size() > 1000 ? "..." + Utf8Tail(tail, 1000) : ValidUtf8(tail);
  while (!flat.empty() && (flat.back() == '\n' || flat.back() == '\r')) flat.pop_back();
  std::string out;
  for (const char c : flat) {
    if (c == '\n') {
      out += " | ";
    } else {
      out += (static_cast<unsigned char>(c) < 0x20 && c != '\t') ? '?' : c;
    }
  }
  return reason + "; its stderr ends: " + out;
}

// Why a run failed, with the end of its stderr and what most often explains it.
std::string FailureReason(const ProgramRunResult& result, const ProgramRunOptions& o) {
  std::string error = WithStderr(result.status.message(), result.stderr_tail);
  // Held to a memory bound, a program that runs out of it fails as it can (an exit code, a
  // signal): say what it was held to.
  if (o.memory_bytes > 0) {
    error += " (it was held to " + std::to_string(o.memory_bytes >> 20) +
             " MiB of address space: its resources.memory_mib)";
  }
  // Most often a file named relative to where the worker was started.
  if (result.episodes == 0 && result.status.message().rfind("it exited with code", 0) == 0) {
    error += " (the command runs in the job's own directory: name its files by absolute paths)";
  }
  return error;
}

// What the program holds, in its options: its cores (pinned where the worker pins), its GPUs
// (CUDA_VISIBLE_DEVICES), its thread pools' sizes and its memory bound, in its environment and
// its job line.
void HoldResources(const WorkerOptions& options, const wire::JobAssignment& a,
                   const std::vector<int>& cpus_held, const std::vector<int>& gpus_held,
                   ProgramRunOptions* o) {
  const int64_t cpus = std::max<int64_t>(1, static_cast<int64_t>(cpus_held.size()));
  if (!options.cpu_ids.empty()) {
    for (const int c : cpus_held) o->cpu_ids.push_back(options.cpu_ids[static_cast<size_t>(c)]);
  }
  o->env = {"CUDA_VISIBLE_DEVICES=" + IdList(gpus_held), "MCSWEEP_CPUS=" + std::to_string(cpus),
            "MCSWEEP_CPU_IDS=" + IdList(o->cpu_ids), "OMP_NUM_THREADS=" + std::to_string(cpus),
            "MKL_NUM_THREADS=" + std::to_string(cpus)};
  const int64_t memory_mib = a.resources().memory_mib();
  if (memory_mib > 0) o->memory_bytes = memory_mib << 20;
  o->job.cpus = cpus;
  o->job.cpu_ids = o->cpu_ids;
  o->job.gpu_ids = gpus_held;
  o->job.memory_mib = memory_mib;
}

// The run of `command` for assignment `a` in `dir` (made afresh, with the checkpoint it resumes
// from written there), as this worker's options say.
StatusOr<ProgramRunOptions> PrepareRun(const WorkerOptions& options, const wire::JobAssignment& a,
                                       const std::string& command, const fs::path& dir) {
  auto params = ProgramParamsAndEpisodes(a.params_json());
  if (!params.ok()) return params.status();
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir / "checkpoints", ec);
  if (ec)
    return Status::IoError("cannot make the job's directory " + dir.string() + ": " + ec.message());
  ProgramRunOptions o;
  o.command = command;
  o.working_dir = dir.string();
  o.job.job_id = a.job_id();
  o.job.seed = a.seed();
  o.job.episodes = params->second;
  o.job.params_json = params->first;
  o.job.checkpoint_dir = (dir / "checkpoints").string();
  o.stop_after = a.pause_after();
  o.timeout_seconds = a.timeout_seconds() > 0 ? a.timeout_seconds() : 600;
  o.checkpoint_every_seconds = options.checkpoint_seconds;
  o.max_processes = options.program_max_processes;
  o.max_bytes_per_second = options.program_max_bytes_per_second;
  o.max_checkpoint_bytes = static_cast<int64_t>(kMaxCheckpointBytes);
  if (!a.checkpoint().empty()) {
    const fs::path resume = dir / "resume.checkpoint";
    MCSWEEP_RETURN_IF_ERROR(options.files->WriteFile(resume.string(), a.checkpoint()));
    o.job.resume = resume.string();
    o.first_episode = a.checkpoint_episodes();
    spdlog::info("job {}: resumed from its checkpoint after episode {}", a.job_id(),
                 o.first_episode);
  }
  return o;
}

}  // namespace

void Worker::KeepArtifact(Job& job, const ProgramRunResult& result, ProgramArtifact fallback) {
  ProgramArtifact artifact;
  if (result.artifact) {
    artifact.file_name = result.artifact->path;
    artifact.episodes = result.artifact->episode + 1;
    artifact.bytes = result.artifact->bytes;
  } else if (fallback.episodes > 0) {
    artifact = std::move(fallback);
  } else {
    return;  // it named no artifact and wrote no checkpoint: nothing to keep
  }
  if (static_cast<int64_t>(artifact.bytes.size()) > kMaxArtifactBytes) {
    models_too_big_.fetch_add(1);
    spdlog::warn(
        "job {}: its last checkpoint ({} bytes, its agent as it named no artifact) is "
        "over the {} bytes a job keeps; none is kept",
        job.id(), artifact.bytes.size(), kMaxArtifactBytes);
    return;
  }
  std::string model = SaveProgramArtifact(artifact);
  std::lock_guard<std::mutex> lock(mu_);
  job.model = std::move(model);
}

StatusOr<std::string> Worker::WorkRoot() {
  std::lock_guard<std::mutex> lock(work_root_mu_);
  if (!work_root_.empty()) return work_root_;
  std::error_code ec;
  if (!options_.work_dir.empty()) {
    fs::create_directories(options_.work_dir, ec);
    if (ec) return Status::IoError("cannot make " + options_.work_dir + ": " + ec.message());
    work_root_ = options_.work_dir;
    return work_root_;
  }
  const char* tmp = getenv("TMPDIR");
  std::string pattern =
      std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/mcsweep-worker-XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) {
    return Status::IoError("cannot make a directory for program jobs like " + pattern);
  }
  work_root_ = pattern;
  own_work_root_ = true;
  return work_root_;
}

int64_t Worker::RunProgramJob(Job& job, std::string* error, wire::JobFinished::Fault* fault) {
  *fault = wire::JobFinished::FAULT_WORKER;  // until the program runs
  const wire::JobAssignment& a = job.assignment;
  const auto command = options_.programs.find(a.program());
  if (command == options_.programs.end()) {
    *error = "this worker has no program '" + Utf8Head(a.program(), kMaxProgramNameBytes) +
             "' (its operator declares one with --program NAME=COMMAND)";
    return 0;
  }
  auto root = WorkRoot();
  if (!root.ok()) {
    *error = root.status().message();
    return 0;
  }
  const fs::path dir =
      fs::path(*root) / ("job-" + std::to_string(job.id()) + "-" + std::to_string(job.attempt()));
  auto prepared = PrepareRun(options_, a, command->second, dir);
  if (!prepared.ok()) {
    *error = prepared.status().message();
    return 0;
  }
  ProgramRunOptions& o = *prepared;
  {
    std::lock_guard<std::mutex> lock(mu_);
    HoldResources(options_, a, job.cpus_held, job.gpus_held, &o);
  }
  o.clock = options_.clock;
  o.max_artifact_bytes = kMaxArtifactBytes;
  double last = o.clock();
  // Its last checkpoint, the one after its last episode too: its agent when it names none.
  ProgramArtifact fallback;
  fallback.from_checkpoint = true;
  const ProgramRunResult result = RunProgram(
      o,
      [&](const ProgramEpisode& e) {
        EpisodeResult r = AsEpisodeResult(e);
        const double now = o.clock();
        r.seconds = now - last;
        last = now;
        std::lock_guard<std::mutex> lock(mu_);
        job.outbox.push_back(std::move(r));
        return true;
      },
      [&](const ProgramCheckpoint& c) {
        fallback.file_name = c.path;
        fallback.episodes = c.episode + 1;
        fallback.bytes = c.bytes;
        // After its last episode nothing resumes from it (a request that reached the program
        // during that episode): kept, the coordinator would refuse it as no state of a job it
        // still runs, and fail the attempt.
        if (c.episode + 1 >= o.job.episodes) return Status::Ok();
        checkpoints_taken_.fetch_add(1);
        std::lock_guard<std::mutex> lock(mu_);
        job.checkpoint = c.bytes;
        job.checkpoint_episodes = c.episode + 1;
        return Status::Ok();
      },
      &job.stop);
  std::error_code ec;
  fs::remove_all(dir, ec);
  // Stopped by the coordinator or by our own shutdown: what it ran stands, as for a trainer.
  if (job.stop.load()) return result.episodes;
  if (!result.status.ok()) {
    *error = FailureReason(result, o);
    *fault = result.fault == RunFault::kCannotStart ? wire::JobFinished::FAULT_WORKER
             : result.fault == RunFault::kContract  ? wire::JobFinished::FAULT_CONTRACT
                                                    : wire::JobFinished::FAULT_JOB;
    return result.episodes;
  }
  const int64_t pause = a.pause_after();
  if (pause > 0 && pause < o.job.episodes && result.episodes == pause) {
    std::lock_guard<std::mutex> lock(mu_);
    job.paused = true;
  }
  if (!a.skip_model()) KeepArtifact(job, result, std::move(fallback));
  return result.episodes;
}

}  // namespace mcsweep
