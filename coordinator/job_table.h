// JobTable: the lifecycle of every unfinished job, in memory and in the store together. It is the
// only code that changes a job's state.
//
//   queued ──Start──▶ running ──JobFinished before its last episodes──▶ finishing
//     ▲                │  │                                                │
//     │   lost worker, │  └───────────── all episodes stored ──────────────┴──▶ done | cancelled
//     │  failed with   │
//     └─ attempts left ┘──── failed with none left ────▶ failed
//   queued ── sweep cancelled ──▶ cancelled
//
// With a scheduler, a job runs to its next rung and pauses there (its checkpoint kept):
//
//   running ──JobFinished paused──▶ finishing ──stored──▶ paused ──Promote──▶ queued
//                                                           └──────Stop──────▶ stopped
//   paused ── sweep cancelled ──▶ cancelled
//
// After a restart, a job the store says was running is held for a lease: its worker may take it
// back (Adopt) with the attempt the store recorded; when the lease ends it is queued again.
//
// A running job is held to what its worker says. A worker's heartbeats list what it holds; a job
// its worker has never listed (its assignment lost on the way: ZeroMQ drops a message to a full
// queue; or a peer that takes jobs and runs nothing) goes back to the queue with its start undone
// (Unstart: no attempt spent). One that was listed and no longer is, or that sends nothing for
// far longer than its own pace (TakeStalled), is retried as a failure.
//
// Every transition is decided in memory at once and written to the store by Flush(), all of a
// round's in one transaction. A write that fails stays pending and is written again by the next
// Flush(), so memory and store disagree only while the store is unavailable. A job with a pending
// write is not dispatched, and a job in a final state leaves the table once its write committed.
// Start() is the exception: a job is running only once the store says so, so a restarted
// coordinator knows whom to wait for.
//
// A sweep's new jobs are held by id alone until Start reaches them in the queue (then read back
// from the store): a million queued jobs cost the table 16 bytes each, not a Job each.
//
// A JobTable belongs to the coordinator's thread.
#ifndef MCSWEEP_COORDINATOR_JOB_TABLE_H_
#define MCSWEEP_COORDINATOR_JOB_TABLE_H_

#include <climits>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/eta.h"
#include "common/resources.h"
#include "common/status.h"
#include "coordinator/store.h"
#include "proto/mcsweep.pb.h"

namespace mcsweep {

enum class JobState {
  kQueued,
  kRunning,
  kFinishing,
  kPaused,  // at a scheduler's rung, waiting for its decision
  kDone,
  kFailed,
  kCancelled,
  kStopped,  // by its scheduler
};

// The status the store keeps for the state ("finishing" is stored as running).
JobStatus StoredStatus(JobState state);
// The state's own name: "queued", "running", "finishing", ...
std::string_view JobStateName(JobState state);
bool IsFinal(JobState state);
// Neither queued nor final: running (leased too), finishing or paused.
bool IsActive(JobState state);

struct Job {
  JobDefinition def;
  int64_t max_steps = INT64_MAX;  // its step limit (from def.params_json), for checking claims
  int64_t episodes_stored = 0;
  // Its cost as this coordinator saw it stored (common/eta.h): episodes and their steps, and the
  // steps per episode lately.
  int64_t steps_seen_episodes = 0, steps_seen = 0;
  double recent_steps = NAN;

  JobState state = JobState::kQueued;
  int attempt = 0;     // attempts started (the current one while running)
  int resumes = 0;     // of those, starts after a scheduler promoted it (no failure)
  int retry_base = 0;  // of those, the ones before it was last retried (mcsweep retry)
  // The episodes of the last rung its scheduler let it go on from, in this coordinator's life:
  // a job that starts again below it (no checkpoint there) does not pause there again.
  int64_t promoted_at = 0;
  std::string peer;               // running or finishing: the worker's routing id; "" while leased
  std::string worker;             // that worker's readable name
  double lease_end = 0;           // leased (running, no peer yet): when it is queued again
  int64_t claimed_episodes = 0;   // finishing: what its JobFinished said it produced
  bool stopped = false;           // finishing: the worker stopped it early (a cancel)
  int rung = 0;                   // finishing to pause, paused or stopped: the rung (1-based)
  std::string reason;             // stopped: the scheduler's reason
  bool cancel_requested = false;  // its sweep was cancelled while it ran
  std::string model;              // finishing to done or paused: its agent, until stored
  // Running, what its worker has shown of it: listed in a heartbeat (or sent something for it)
  // at least once; when heartbeats began to leave it out (0: they list it); when the last batch,
  // checkpoint arrived (or it started), and the longest gap between two batches or checkpoints.
  double started_at = 0;
  bool listed = false;
  double unlisted_since = 0;
  double last_heard = 0;
  double longest_gap = 0;
  // Running: the cores and devices its worker says it holds (its heartbeat's); none said yet.
  wire::JobResources held;
  // Asked for (mcsweep ask): running on no worker, held by this ticket until its lease ends.
  std::string ask_ticket;
  std::string error;  // failed: why
  // The last reported failure and the worker it came from: the same failure from a second
  // worker ends the job (a poison job is not handed to a third).
  std::string last_failure, last_failure_worker;
  bool synced = true;  // the store holds this state
  // What it asks of its worker (its sweep's resources:), worked out once (JobTable::Demand).
  mutable std::optional<Resources> demand;

  bool leased() const { return state == JobState::kRunning && peer.empty(); }
};

// A job handed to a worker: whom to send which assignment.
struct Assignment {
  std::string peer;
  wire::JobAssignment message;
};

class JobTable {
 public:
  JobTable(Store& store, int max_attempts) : store_(store), max_attempts_(max_attempts) {}

  // Loads the unfinished jobs from the store: queued ones queued, running ones leased until
  // `lease_end` (now, for no lease).
  Status Load(double lease_end);
  // Adds jobs just queued in the store at the back of the queue: a sweep's new ones, held by id
  // until they start, or ones queued again (resumed, retried) as the store has them.
  void AddQueued(const QueuedJobs& jobs);
  void AddQueued(const std::vector<JobRecord>& jobs);

  // queued -> running, for each (peer, worker name) in `slots` in order, taking the oldest queued
  // jobs with no pending write that a free slot `fits` (every one, when it is empty: a job of a
  // user's program goes only to a worker that has it); a job that failed goes to a slot of
  // another worker than the one it failed on where there is one. Written to the store in one
  // transaction before anything changes here: on failure no job starts and the error is
  // returned. On success returns what to send.
  using Fits = std::function<bool(const Job& job, const std::string& peer)>;
  StatusOr<std::vector<Assignment>> Start(
      const std::vector<std::pair<std::string, std::string>>& slots, double now,
      const Fits& fits = nullptr);
  // The same over what each worker has free: each job, oldest first, to the first offer (round
  // robin from where the last one went) that has what the job asks (Demand) free and `fits` it,
  // which then has that much less; a job that fits none waits.
  StatusOr<std::vector<Assignment>> Start(std::vector<Offer> offers, double now, const Fits& fits);
  // What jobs ask of their workers: `demand` of a job (its sweep's resources:), worked out once
  // a job; without one, every job asks one CPU. `varies` says whether a sweep's jobs may ask
  // different things (a parameter gives an amount); without it, any may. Where they cannot, a
  // job that fits no offer stops Start from reading the rest of its sweep's queue.
  void SetDemand(std::function<Resources(const Job&)> demand,
                 std::function<bool(int64_t sweep_id)> varies = nullptr) {
    demand_ = std::move(demand);
    varies_ = std::move(varies);
  }
  const Resources& Demand(const Job& job) const;
  // A job of a sweep whose jobs are short (at least kShortJobsSeen ended, none of them after more
  // than kShortJobSeconds), that asks one CPU, may go to an offer's `ahead` and wait on its
  // worker for a core: the worker starts it the moment one frees, not a round trip later.
  static constexpr int kShortJobsSeen = 4;
  static constexpr double kShortJobSeconds = 1.0;
  bool MayWaitOnItsWorker(const Job& job) const;
  // Whether the sweep's jobs are known to be short, as above.
  bool ShortJobs(int64_t sweep_id) const;
  // Whether a queued sweep's jobs are short (a few sweeps looked at, not their jobs).
  bool AnyShortQueued() const;
  // What our jobs on `peer` hold there, in all.
  Resources HeldOn(const std::string& peer) const;
  // What `peer` says running `job_id` holds (its heartbeat's listing), bounded; ignored for a job
  // that is not its.
  // Returns whether what it holds changed.
  bool SetHeld(int64_t job_id, const std::string& peer, const wire::JobResources& held);
  // The running jobs (of `sweep_id`, or all when 0) whose worker pins them or hands them GPUs,
  // in id order.
  std::vector<const Job*> RunningHeld(int64_t sweep_id) const;
  // What the first `most` queued jobs of `sweep_id` ask, in queue order (those held by id are
  // read from the store, and not kept); empty when the store cannot be read.
  std::vector<Resources> QueuedDemands(int64_t sweep_id, size_t most) const;
  // The first queued job of `sweep_id` with no pending write, started for an asker (mcsweep ask):
  // running on no worker, held by `ticket` until `lease_end` (each tell extends it), and no
  // worker takes it back. Written to the store first, as Start(). nullopt when none is queued.
  StatusOr<std::optional<Assignment>> StartAsked(int64_t sweep_id, const std::string& ticket,
                                                 double now, double lease_end);
  // The job asked for at `attempt` and held by `ticket` (compared in constant time), or nullptr.
  const Job* Asked(int64_t job_id, int attempt, const std::string& ticket) const;
  // A tell of the asked job: its lease extended to `lease_end`, and, when `finished` (all its
  // episodes are stored), it is done.
  void Told(int64_t job_id, double lease_end, bool finished);
  // A leased job taken back by `peer` running `attempt`; false when it is not leased (or was
  // asked for) or the attempt differs.
  bool Adopt(int64_t job_id, int attempt, const std::string& peer, const std::string& worker,
             double now);
  // The running jobs on `peer`, in id order.
  std::vector<int64_t> RunningOn(const std::string& peer) const;
  // A heartbeat of the job's worker at `now` listed it (`listed`) or left it out. Left out by
  // heartbeats for `interval` seconds or more, `grace` after its start or later: a job never
  // listed is unstarted (queued again first in line, its attempt given back) and Unlisted
  // returns kUnstarted; one that was listed is retried as a failure (kDropped). Else kHeld.
  enum class Listing { kHeld, kUnstarted, kDropped };
  Listing Unlisted(int64_t job_id, bool listed, double now, double grace, double interval);
  // Something arrived for the running job at `now` (a batch or a checkpoint): its pace.
  void Heard(int64_t job_id, double now);
  // Running jobs silent past max(`floor`, `factor` x their longest gap) at `now`: retried as
  // failures. Returns (job id, peer, reason) of each. `floor` <= 0: none.
  struct Stall {
    int64_t job_id;
    std::string peer;
    std::string reason;
  };
  std::vector<Stall> TakeStalled(double now, double floor, double factor);
  // We were not listening until `now`: running jobs' silence so far is ours, not theirs.
  void ExcuseSilence(double now);
  // Leases that ended by `now`: queued again. Returns the ids.
  std::vector<int64_t> ExpireLeases(double now);

  // Episodes of `job_id` committed to the store. A finishing job that now has all it claimed
  // becomes done (or cancelled).
  void EpisodesStored(int64_t job_id, int64_t count);
  // The steps of `rows`' last `inserted` episodes (those the store took as new), for the ETA.
  void SawSteps(int64_t job_id, const std::vector<EpisodeResult>& rows, int64_t inserted);
  // The cost of each unfinished job of `sweep_id`, and the steps of its jobs that ran whole
  // (seen here from their first episode to their last; at most the last 100), for the ETA.
  std::vector<JobSteps> Costs(int64_t sweep_id) const;
  const std::vector<int64_t>& WholeJobSteps(int64_t sweep_id) const;
  // The worker reported the job over: done (or cancelled when `stopped`, paused at `pause_rung`
  // when that is not 0) once `episodes` are stored, finishing until then. `model`, the trained
  // agent of a job done or paused (empty: none to keep), is stored with that state.
  void Finished(int64_t job_id, int64_t episodes, bool stopped, int pause_rung = 0,
                std::string model = {});
  // The worker reported the job failed with `error`: queued again when `may_retry`, attempts are
  // left, its sweep was not cancelled and it did not fail the same way on another worker before;
  // failed (cancelled) otherwise.
  void Failed(int64_t job_id, const std::string& error, bool may_retry = true);
  // Its scheduler's decisions on a paused job: promoted (queued, first in line) or stopped at
  // `rung` for `reason`. False when the job is not paused.
  // `past_rung` false: not a decision, the job runs to its rung again (to regain its state).
  bool Promote(int64_t job_id, bool past_rung = true);
  bool Stop(int64_t job_id, int rung, const std::string& reason);
  // A paused job's parameters from now on, as the store already holds them (a PBT member that
  // took another's state and parameters). False when the job is not paused.
  bool Redefine(int64_t job_id, const std::string& params_json);
  // The paused jobs of a sweep.
  std::vector<int64_t> PausedIn(int64_t sweep_id) const;
  // Sweeps where a job paused or ended since the last call: their schedulers may decide.
  std::set<int64_t> TakeTouchedSweeps() { return std::exchange(touched_, {}); }
  // Workers a job of ours left since the last call (it ended, failed, was lost or given back):
  // they may have room again.
  std::set<std::string> TakeFreedPeers() { return std::exchange(freed_peers_, {}); }
  // The running (or finishing) job's attempt is void, as a failure with `reason`: what its worker
  // claimed could not be true.
  void Fail(int64_t job_id, const std::string& reason);
  // The worker is gone: each of its jobs as a failure with `reason`.
  void LoseWorker(const std::string& peer, const std::string& reason);
  // The worker left, saying so: each job it was running queued again at once (first, to resume
  // from its checkpoint) with no attempt spent, a cancelled one ended; one finishing (its
  // episodes not all stored) as LoseWorker. Returns how many were queued again.
  int64_t GiveBack(const std::string& peer);
  // The sweep is cancelled: its queued and leased jobs become cancelled, its running ones are
  // marked; returns those (job id, peer) the caller must tell to stop. `queued_cancelled` gets
  // the number of queued jobs cancelled.
  std::vector<std::pair<int64_t, std::string>> CancelSweep(int64_t sweep_id,
                                                           int64_t* queued_cancelled);

  // Writes every pending transition in one transaction. On failure everything stays pending
  // and the store's error is returned.
  Status Flush(double now);

  // The job, or nullptr when the table does not hold it (never known, final and written, or
  // queued and held by id only: not started since it was stored).
  const Job* Find(int64_t job_id) const;
  // Accepting episodes from `peer` for `attempt`: running or finishing there.
  bool RunsOn(int64_t job_id, const std::string& peer, int attempt) const;
  size_t JobsOn(const std::string& peer) const;
  // The sweep's jobs the table holds: not final, or final and not written yet.
  size_t JobsIn(int64_t sweep_id) const;
  size_t queued() const { return queue_.size(); }
  // At most `limit` of the sweep's jobs running at once (leased and finishing ones too: what the
  // store and status count as running) from the next Start on; 0: no limit. Those running over
  // a lowered limit run on.
  void SetMaxConcurrent(int64_t sweep_id, int64_t limit);
  // The sweep's jobs running now (leased and finishing ones too).
  int64_t RunningIn(int64_t sweep_id) const;
  // Transitions decided and not yet written (a sweep's cancel counts as one).
  size_t pending() const { return pending_.size() + cancelled_sweeps_.size(); }
  // Nothing queued, running, leased or waiting to be written.
  bool Idle() const { return jobs_.empty() && queue_.empty(); }
  // Queued jobs held by id only (never started since they were stored).
  size_t held_by_id() const { return by_id_only_; }

 private:
  struct Queued {
    int64_t id;
    int64_t sweep_id;
  };
  // Jobs of one sweep held by id only: how many, and the episodes each runs.
  struct ById {
    int64_t jobs = 0;
    int64_t episodes = 0;
  };
  Job* Get(int64_t job_id);
  // queue_[i]'s job, read from the store with up to 63 more of its sweep held by id behind it
  // when the table holds it by id only; the store's error when it cannot be read.
  StatusOr<Job*> Materialize(size_t i);
  // Whether a job of `sweep_id` may ask other than another (SetDemand's `varies`).
  bool Varies(int64_t sweep_id) const { return !varies_ || varies_(sweep_id); }
  // Into the queue, first or last in line.
  void QueueFront(const Job& job);
  void QueueBack(int64_t job_id, int64_t sweep_id);
  // What to send to start `job` (its peer, definition and attempt).
  static Assignment AssignmentOf(const Job& job);
  // queue_[i] leaves the queue (it started).
  void Unqueue(size_t i);
  // Takes a job into the table (replacing one of the same id), and lets one go: the only
  // changes of jobs_, so held_in_sweep_ counts what it holds.
  void Hold(Job job);
  void Release(int64_t job_id);
  // running_in_sweep_ changed by `delta` when `job` is running (or finishing).
  void CountRunning(const Job& job, int64_t delta);
  // The one place a state changes. A change the store does not hold yet becomes pending, unless
  // the caller has just `written` it.
  void Transition(Job& job, JobState to, bool written = false);
  // Failed or lost: queued again while attempts are left, failed (cancelled) otherwise.
  void Retry(Job& job, const std::string& reason);
  void Complete(Job& job);
  void Detach(Job& job);
  Status Write(const Job& job, double now);

  Store& store_;
  int max_attempts_;
  std::map<int64_t, Job> jobs_;
  std::map<int64_t, std::vector<int64_t>> whole_job_steps_;  // by sweep
  // Of each sweep's jobs done: how many, and the longest one took from its start to its end.
  struct Lengths {
    int64_t ended = 0;
    double longest = 0;
  };
  std::map<int64_t, Lengths> lengths_;
  std::deque<Queued> queue_;                    // queued jobs in dispatch order
  std::map<int64_t, int64_t> queued_in_sweep_;  // queue_'s jobs by sweep
  std::map<int64_t, ById> by_id_in_sweep_;      // queue_'s jobs held by id only
  size_t by_id_only_ = 0;
  std::map<std::string, std::set<int64_t>> by_peer_;
  std::function<Resources(const Job&)> demand_;
  std::function<bool(int64_t)> varies_;
  std::optional<Resources> uniform_demand_;  // Start over slots: every job asks this
  std::set<int64_t> pending_;                // jobs whose state the store does not hold yet
  std::set<int64_t> cancelled_sweeps_;       // sweeps whose cancel the store does not hold yet
  std::set<int64_t> touched_;
  std::set<std::string> freed_peers_;
  std::map<int64_t, size_t> held_in_sweep_;      // jobs_'s jobs by sweep, for JobsIn
  std::map<int64_t, int64_t> running_in_sweep_;  // running or finishing, by sweep: max_concurrent_
  std::map<int64_t, int64_t> max_concurrent_;    // by sweep, those with a limit
  // The jobs IsActive: what the checks of every round walk, so a round costs what runs, not
  // what waits (100,000 queued jobs).
  std::set<int64_t> active_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_JOB_TABLE_H_
