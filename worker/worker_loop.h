// Worker: connects to a coordinator, runs up to `threads` jobs at once (one trainer per thread)
// and streams every episode back while the job runs.
//
// Threads: Run()'s thread owns the DEALER socket and does all messaging; each trainer thread
// runs one job at a time and hands its episodes over through a mutex-guarded outbox. Episodes go
// out in batches (every `batch_seconds` or `batch_episodes`, whichever comes first); each batch
// is kept until the coordinator acknowledges it was committed and is resent if that takes too
// long, and so is each JobFinished, so a lost connection loses nothing and hangs no job. The socket
// reconnects by itself; a worker started before its coordinator waits for it, sending heartbeats
// that register it once it is up.
#ifndef MCSWEEP_WORKER_WORKER_LOOP_H_
#define MCSWEEP_WORKER_WORKER_LOOP_H_

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/file_system.h"
#include "common/resources.h"
#include "common/status.h"
#include "common/steady_seconds.h"
#include "common/transport.h"
#include "worker/model.h"
#include "worker/param_schedule.h"
#include "worker/trainer.h"

namespace mcsweep {

struct ProgramArtifact;   // worker/models/program_artifact.h
struct ProgramRunResult;  // worker/program_run.h

// The largest checkpoint a worker sends: half a frame, so the batch beside it still fits.
inline constexpr size_t kMaxCheckpointBytes = static_cast<size_t>(kMaxMessageBytes / 2);
// The largest trained model a worker sends in a JobFinished (worker/model.h): half a frame too.
static_assert(kMaxModelBytes == static_cast<size_t>(kMaxMessageBytes / 2));
// The longest reason for a failure a worker sends.
inline constexpr size_t kMaxErrorBytes = 4096;

struct WorkerOptions {
  std::string endpoint;
  int threads = 1;
  std::string name;  // shown by the coordinator; default host:pid
  double heartbeat_interval = 1.0;
  double batch_seconds = 0.5;
  int batch_episodes = 100;
  double resend_after = 5.0;         // seconds without an ack before a batch is sent again
  double leave_grace_seconds = 2.0;  // on stop: how long to wait for the last acks
  // The most memory one job may need here (its trainer's estimate); a job asking for more fails
  // with the reason, and the worker goes on. 0: the memory available when the job starts.
  int64_t max_job_bytes = 0;
  // A running job's trainer state goes to the coordinator this often (seconds of the job's time;
  // 0: never), so a job whose worker is lost resumes from there instead of episode 0.
  double checkpoint_seconds = 30.0;
  // > 0: Run returns once the worker has had no job and nothing unacknowledged for this long
  // (a Slurm job of workers then ends when the sweeps do).
  double exit_when_idle = 0;
  ClientSecurity security;  // CURVE: the coordinator's public key and ours
  // The user's programs this worker runs (docs/programs.md), by the name a sweep gives one: the
  // command its operator declared (`--program NAME=COMMAND`, run under /bin/sh -c). Only sweeps
  // naming one of these send their jobs here; the heartbeat lists the names.
  std::map<std::string, std::string> programs;
  // Where each program job gets a directory of its own, removed when the job ends; "": a fresh
  // directory under $TMPDIR (or /tmp), removed when the worker is.
  std::string work_dir;
  // The most processes one program may be at once, what it starts included (a fork bomb stops
  // there; where this worker may make a pids cgroup). 0: no bound.
  int64_t program_max_processes = 512;
  // The most a program may write to its stdout in any second: more fails its job (a flood).
  int64_t program_max_bytes_per_second = int64_t{64} << 20;
  // Seconds on a monotonic clock: every cadence above is measured on it (heartbeats, batches,
  // resends, checkpoints, idleness). Tests inject one; called from the I/O and trainer threads.
  std::function<double()> clock = SteadySeconds;
  // The files it writes itself (a program job's resume checkpoint); tests inject a failing one.
  FileSystem* files = &RealFileSystem();
  // Whether it logs each failed job: false where the coordinator it serves logs to the same place
  // (mcsweep run's one process), so that a failure is said once.
  bool log_failures = true;
  // What it offers its jobs (mcsweep worker --cpus, --cpu-set, --gpus, --memory-mib): the cores
  // it pins them to (empty: `threads` CPUs counted, none pinned; given, `threads` is their
  // count), the GPU ids it hands out, one job each at a time, and the memory it lets them hold
  // in all (0: no bound). A job runs once what it asks is free here.
  std::vector<int> cpu_ids;
  std::vector<int> gpu_ids;
  int64_t memory_mib = 0;
};

class Worker {
 public:
  Worker(TransportContext& ctx, WorkerOptions options);
  ~Worker();

  // Serves until `stop` becomes true, then stops its trainers and returns.
  Status Run(const std::atomic<bool>& stop);

  int64_t jobs_finished() const { return jobs_finished_.load(); }
  // Checkpoints kept to send, and those not sent because they would not fit a frame.
  int64_t checkpoints_taken() const { return checkpoints_taken_.load(); }
  int64_t checkpoints_too_big() const { return checkpoints_too_big_.load(); }
  // Trained models not sent because they would not fit a frame.
  int64_t models_too_big() const { return models_too_big_.load(); }

 private:
  struct Job {
    wire::JobAssignment assignment;  // what to run, as the coordinator sent it
    int64_t id() const { return assignment.job_id(); }
    int attempt() const { return assignment.attempt(); }
    std::atomic<bool> stop{false};
    bool cancelled = false;  // stopped by the coordinator (not by our own shutdown); mu_
    // Guarded by mu_:
    std::vector<EpisodeResult> outbox;
    std::string checkpoint;           // to send after the outbox: the state after...
    int64_t checkpoint_episodes = 0;  // ...this many episodes
    bool finished = false;
    bool paused = false;  // stopped at the assignment's pause_after, its checkpoint queued
    std::string model;    // done or paused: the trained agent, sent with its JobFinished
    bool ok = true;
    std::string error;
    wire::JobFinished::Fault fault = wire::JobFinished::FAULT_WORKER;  // not ok: whose
    int64_t episodes = 0;
    double last_flush = 0;
    // What it holds while it runs (mu_): indices into the worker's CPUs and its GPU ids; and,
    // from when it starts, the cores and devices it runs on, as heartbeats and its end say.
    std::vector<int> cpus_held, gpus_held;
    wire::JobResources ran_on;
  };
  struct Unacked {
    std::string frame;
    double sent_at;
  };

  // What trains the job: its trainer and the parameters over its episodes; the job's error when
  // it cannot run here (unknown algorithm, bad parameters or changes, more memory than this
  // worker has).
  struct ReadyTrainer {
    const TrainerInfo* info = nullptr;
    ParamSchedule schedule;
  };
  StatusOr<ReadyTrainer> MakeTrainer(const Job& job) const;
  void TrainerThread();
  // Under mu_: what `job` asks (its assignment's resources, at least one CPU); whether it can
  // ever run here; the first pending job whose resources are free now (or that never fits, to
  // fail), taken from pending_ with them; and giving a job's back.
  Resources Asks(const Job& job) const;
  bool EverFits(const Resources& asks) const;
  std::shared_ptr<Job> TakeRunnable();
  void Release(Job& job);
  void RunJob(Job& job);
  // Trains `job` to its episodes, or to its pause_after and a checkpoint there (from its
  // checkpoint, when it has a usable one), each parameter change of its schedule applied before
  // its episode, sending checkpoints as it goes; returns the episodes the job has in all.
  int64_t Train(Job& job, const ReadyTrainer& ready);
  // The job's trainer restored from its checkpoint (`done`: the episodes it follows), or new at
  // episode 0 when it has none or an unusable one.
  std::unique_ptr<Trainer> Resume(const Job& job, const ReadyTrainer& ready, int64_t* done) const;
  // A job of a user's program (worker/worker_loop_programs.cc): run in a directory of its own, its
  // episodes and checkpoints taken as a trainer's are; returns the episodes it has in all, and
  // sets `error` and whose failure it is (`fault`) when it failed.
  int64_t RunProgramJob(Job& job, std::string* error, wire::JobFinished::Fault* fault);
  // The directory program jobs' directories go in, made at the first one.
  StatusOr<std::string> WorkRoot();
  // The trained agent of a job that ran to its end or its rung, kept for its JobFinished.
  void KeepModel(Job& job, const Trainer& trainer);
  // A program's job ended well: its agent's file (the artifact it named, else `fallback`, its
  // last checkpoint) as the job's model.
  void KeepArtifact(Job& job, const ProgramRunResult& result, ProgramArtifact fallback);
  void Flush(DealerSocket& socket, double now, bool final_round);
  // Frames to send, each with its sequence number (kept until acknowledged).
  struct Outgoing {
    std::vector<std::string> frames;
    std::vector<uint64_t> seqs;
    void Add(wire::Envelope& e, uint64_t seq);
  };
  // Flush's steps for one job, under mu_: its stored-up episodes in batches, its checkpoint (once
  // every episode before it is sent), its end.
  void QueueBatches(Job& job, double now, Outgoing* out);
  void QueueCheckpoint(Job& job, Outgoing* out);
  void QueueFinished(Job& job, Outgoing* out);
  void Handle(const wire::Envelope& e);
  // What we hold, as the coordinator checks it: every job assigned (started or not) and those
  // whose JobFinished is not acknowledged yet. I/O thread.
  wire::Envelope HeartbeatMessage();
  // Sends a heartbeat when one is due at `now` (at once after a new connection).
  void BeatIfDue(DealerSocket& socket, double now, double* last_heartbeat);
  // Says on the log whether the coordinator has answered, and whether it still does.
  void NoteContact(double now);

  TransportContext& ctx_;
  WorkerOptions options_;

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Job>> pending_;      // assigned, not started
  std::map<int64_t, std::shared_ptr<Job>> jobs_;  // assigned and not yet reported finished
  bool shutting_down_ = false;

  std::map<uint64_t, Unacked> unacked_;  // I/O thread only
  // What we have heard from the coordinator (its heartbeats), for the log. I/O thread only.
  double started_at_ = 0;
  double coordinator_seen_ = 0;  // 0: never: not registered yet
  double next_silence_note_ = 0;
  bool silent_ = false;  // registered, then no heartbeat for a while
  // The period the coordinator asks (its heartbeat's interval_ms, a large fleet's), 0: none;
  // until it reconnects.
  double asked_period_ = 0;
  // How often we heartbeat: our own period, or the coordinator's when it asks a longer one.
  double HeartbeatPeriod() const { return std::max(options_.heartbeat_interval, asked_period_); }
  double last_busy_ = 0;    // the last time a job or an unacknowledged message was held
  bool idle_said_ = false;  // "waiting for jobs" logged since then

  // Jobs whose JobFinished is not acknowledged yet, by its seq: (job id, attempt). Heartbeats
  // still name them, so a coordinator that restarted meanwhile takes them back. I/O thread only.
  std::map<uint64_t, std::pair<int64_t, int>> finishing_;
  uint64_t next_seq_ = 1;
  std::vector<std::thread> threads_;
  // Which of its CPUs and GPUs jobs hold, and the memory they hold (mu_).
  std::vector<bool> cpu_busy_, gpu_busy_;
  int64_t memory_held_ = 0;
  std::atomic<int64_t> jobs_finished_{0};
  std::atomic<int64_t> checkpoints_taken_{0}, checkpoints_too_big_{0}, models_too_big_{0};
  // Written by a trainer thread when its job ends, so the I/O loop reports it (and gets the
  // slot's next job) at once instead of at its next poll timeout.
  int wake_fd_ = -1;
  std::mutex work_root_mu_;
  std::string work_root_;       // made by WorkRoot()
  bool own_work_root_ = false;  // made under $TMPDIR by us: removed with the worker
};

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_WORKER_LOOP_H_
