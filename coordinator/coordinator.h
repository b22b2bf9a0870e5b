// Coordinator: the sweep service's centre. It owns the results Store (the only writer), expands
// submitted sweeps into queued jobs, hands jobs to free worker slots, stores the episode batches
// workers stream back (one transaction per poll round, acknowledged only once committed), tracks
// worker liveness from heartbeats, and answers client queries. See proto/mcsweep.proto for the
// message flow.
//
// Everything runs on the thread that calls Run() (or RunOnce()); the store, the socket and all
// state belong to it. Job states live in one JobTable (coordinator/job_table.h). The clock is
// injected: tests drive RunOnce() and expire heartbeats and leases by advancing it, in steps
// shorter than half the liveness deadline (a longer gap between rounds reads as the coordinator
// itself having stalled, and forgives the workers' silence).
#ifndef MCSWEEP_COORDINATOR_COORDINATOR_H_
#define MCSWEEP_COORDINATOR_COORDINATOR_H_

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "common/score.h"
#include "common/status.h"
#include "common/sweep_expansion.h"
#include "common/sweep_spec.h"
#include "common/transport.h"
#include "coordinator/episode_validation.h"
#include "coordinator/job_table.h"
#include "coordinator/pbt.h"
#include "coordinator/scheduler.h"
#include "coordinator/store.h"

namespace mcsweep {

struct CoordinatorOptions {
  int64_t max_jobs = 100000;        // largest sweep accepted
  double heartbeat_interval = 1.0;  // seconds
  int liveness = 3;                 // missed heartbeats before a worker is declared dead
  int max_attempts = 3;             // attempts before a job is failed
  int flap_failures = 3;            // jobs failing in a row before a worker gets no more
  // A running job that sends nothing (no batch, no checkpoint) for longer than the larger of
  // this and kStallFactor x the longest gap between its batches so far is a stall: retried as
  // a failure. 0: never.
  double stall_seconds = 600;
  // The most of the coordinator's time that its schedulers' decisions may take: after a decision
  // that took over 1 ms the next waits (in real time) until this share holds. 0: no limit (tests
  // that drive rounds by hand, whose next decision must come in the next round).
  double schedule_share = 0.1;
  bool adopt_running = true;        // after a restart, wait for workers to take their jobs back
  ServerSecurity security;          // CURVE: the coordinator's keys and the allowed peers
  // Each algorithm's environment, whose rules episode claims are checked against (an algorithm
  // not named here gets the checks every environment shares).
  std::map<std::string, std::string> environments;
  // Refuses configurations a worker could not run (their memory), at submit.
  JobCheck check_job;
  // Refuses a trained model a worker sent that is not an agent of its job's `algorithm` (its
  // header, its trainer, every size it claims against the bytes there), before it is stored: a
  // false claim. Empty: models are stored as sent.
  std::function<Status(const std::string& algorithm, std::string_view model)> check_model;
};

// How many times its own longest gap a job may be silent before it is a stall.
inline constexpr double kStallFactor = 10;

// Seconds since the Unix epoch.
double WallClock();

// What a TPE search learns from: the configurations of its `jobs` scored as common/score.h
// scores them everywhere (a failed job left out, a stopped one where it stopped), by the
// sweep's objective at `position` (0: its first), read from `store`; in the order tried.
StatusOr<std::vector<ConfigScore>> ScoreSearch(ResultsReader& store,
                                               const std::vector<SweepJob>& jobs,
                                               const SweepSpec& spec, size_t position = 0);

class Coordinator {
 public:
  Coordinator(TransportContext& ctx, Store& store, AlgorithmParams algorithms,
              CoordinatorOptions options, std::function<double()> clock = WallClock);

  // Binds `endpoint` (may be called for several); returns the endpoint actually bound.
  StatusOr<std::string> Bind(const std::string& endpoint);

  // Loads the unfinished jobs of earlier runs from the store: what was queued stays queued. What
  // was running is held for a lease (liveness x interval x 2): a worker whose heartbeat says it
  // still runs that attempt takes it back and carries on; the rest are queued again when the
  // lease ends (episodes already stored are kept; a rerun reproduces the rest exactly).
  Status Recover();

  // Serves until `stop` becomes true. Returns non-OK only when the store fails for good (its
  // file deleted or moved, checked every second).
  Status Run(const std::atomic<bool>& stop);
  // One round: waits up to `poll_ms` for input, stores the episode batches (one transaction,
  // acknowledged once committed), handles the other messages, checks liveness and leases,
  // writes the round's job transitions (one transaction; retried next round on failure) and
  // dispatches queued jobs to free slots.
  Status RunOnce(int poll_ms);

  // Nothing queued, running, leased or waiting to be written.
  bool Idle() const { return jobs_.Idle(); }
  const JobTable& jobs() const { return jobs_; }
  int64_t dropped_messages() const { return dropped_; }
  // Rounds whose episode batches could not be stored (and were not acknowledged).
  int64_t store_failures() const { return store_failures_; }
  int64_t invalid_claims() const { return invalid_claims_; }
  // Assignments taken back from workers that never listed them; jobs taken back as stalls.
  int64_t missed_assignments() const { return missed_assignments_; }
  int64_t stalled_jobs() const { return stalled_jobs_; }
  size_t live_workers() const { return workers_.size(); }

 private:
  struct WorkerInfo {
    std::string name;
    int slots = 0;
    double last_seen = 0;
    int failures_in_a_row = 0;
    int invalid_claims = 0;
    bool flapping = false;  // its jobs keep failing, or its claims are false: no more work
    // Slots its last heartbeat said were busy with jobs that are not ours on it (a peer that
    // says it is full gets nothing), and assignments of ours it never listed.
    int busy_elsewhere = 0;
    int64_t missed_assignments = 0;
    int misses_in_a_row = 0;  // since it last listed a job of ours
    double held_back_until = 0;  // after a miss: no new job before then
    std::set<std::string> programs;  // the user's programs it declared (its heartbeat's)
    std::string last_start_failure;  // its last job's error, when that job failed at episode 0
  };
  using Message = std::pair<RouterMessage, wire::Envelope>;

  // Takes up to a round's worth of messages, sorting the episode batches from the rest.
  void Receive(int poll_ms, std::vector<Message>* batches, std::vector<Message>* others);
  void Handle(const RouterMessage& m, const wire::Envelope& e);
  void Reply(const RouterMessage& m, wire::Envelope& e);
  void ReplyError(const RouterMessage& m, wire::Error::Code code, const std::string& msg);
  // A failed query of the store: NOT_FOUND for NotFound, INTERNAL for anything else.
  void ReplyQueryError(const RouterMessage& m, const Status& status);
  void OnSubmit(const RouterMessage& m, const wire::SubmitSweep& s);
  // A cancelled sweep submitted again: its cancelled jobs queued again; how many (0 when it was
  // not cancelled). Unavailable while its cancel is not written or jobs are still stopping.
  StatusOr<int64_t> ResumeIfCancelled(int64_t sweep_id);
  void OnStatus(const RouterMessage& m, const wire::StatusQuery& q);
  void OnResults(const RouterMessage& m, const wire::ResultsQuery& q);
  void OnCancel(const RouterMessage& m, const wire::CancelSweep& c);
  void OnEpisodes(const RouterMessage& m, const wire::EpisodesQuery& q);
  void OnHeartbeat(const RouterMessage& m, const wire::Heartbeat& h);
  // Takes back the leased jobs the worker's heartbeat lists (after a restart), and holds its
  // running jobs to what it lists (see JobTable::Unlisted).
  void Reconcile(const std::string& peer, WorkerInfo& w, const wire::Heartbeat& h);
  // Slots of the worker free for a job of ours.
  int FreeSlots(const std::string& peer, const WorkerInfo& w) const;
  // A paused PBT job whose generation is not decided and whose state there is not stored (a
  // crash lost the checkpoint its pause came with) would give none there, so the decision would
  // hang on what a crash kept: it is queued to run again from its last state and pause there
  // with it (once a job and generation). True when one was.
  bool RegainStates(const Pbt& pbt, const std::vector<Pbt::Job>& members,
                    const std::map<int64_t, int64_t>& reached);
  // A frame protobuf refuses as an Envelope: a job's message is acknowledged (so that its
  // worker stops sending it) and fails its attempt; anything else is answered with an error.
  void AnswerUnparsed(const RouterMessage& m);
  void OnFinished(const RouterMessage& m, const wire::JobFinished& f);
  // Whether the failure `f` of `job` counts toward setting `worker` aside (docs/reliability.md).
  static bool AgainstTheWorker(const wire::JobFinished& f, const Job& job, WorkerInfo* worker);
  void OnLineage(const RouterMessage& m, const wire::LineageQuery& q);
  void OnCheckpoint(const RouterMessage& m, const wire::JobCheckpoint& c);
  void OnGoodbye(const RouterMessage& m, const wire::Goodbye& g);
  // Seconds until sweep `c` ends at `steps_per_second` (common/eta.h); -1 when unknown.
  double EtaSeconds(const SweepCounts& c, double steps_per_second) const;
  // Stores the batches of this round in one transaction; acknowledges them once committed.
  void StoreBatches(const std::vector<Message>& batches);
  // Workers silent past their liveness lose their jobs; leases that ended are queued again;
  // our own heartbeat goes out.
  void CheckLiveness();
  // What a worker sent cannot be true: dropped and counted, the job's attempt failed and stopped,
  // the worker flapping once it happens flap_failures times.
  void RejectClaim(const RouterMessage& m, int64_t job_id, const Status& why);
  // A BatchAck echoing `seq` (of a batch, a JobFinished or a checkpoint): the worker may forget it.
  void Acknowledge(const RouterMessage& m, int64_t job_id, uint64_t seq);
  // The acks of JobFinished messages handled this round, sent once their jobs' transitions are
  // in the store: a worker forgets an acknowledged end, so one acknowledged and then lost with
  // the coordinator (a pause among them) would never come again.
  void SendFinishedAcks();
  void TellToStop(const std::string& peer, int64_t job_id);
  EpisodeBounds BoundsOf(const Job& job) const;
  // Writes the round's transitions; true when nothing is left pending.
  bool FlushTransitions();
  // What a sweep's file says beyond its jobs: its scheduler, and for a TPE search the parsed
  // file its later batches come from. Kept from its submit, or read back from the store after a
  // restart.
  struct SweepPlan {
    // Where its jobs pause: a scheduler's rungs, or a PBT sweep's generations (then decided by
    // `pbt`, not the scheduler).
    std::unique_ptr<Scheduler> scheduler;
    std::unique_ptr<Pbt> pbt;
    std::vector<ParamScheduleSpec> schedules;  // parameters given a schedule
    std::optional<SweepSpec> search;  // method: tpe
    std::string file;                 // its name, for messages
    ModelsRule models;                // which trained agents it keeps
    Objective objective;              // what ranks its jobs, everywhere
    std::string program;              // algorithm: program: the program its jobs run
    double timeout_seconds = 0;       // and the longest silence of its output
    int64_t replayed = 0;  // jobs started again from episode 0 with episodes stored, since now
  };
  const SweepPlan& PlanOf(int64_t sweep_id);
  const Scheduler* SchedulerOf(int64_t sweep_id) { return PlanOf(sweep_id).scheduler.get(); }
  void SetPlan(int64_t sweep_id, const SweepSpec& spec, const std::string& file, int64_t episodes);
  // TPE searches whose every job has ended get their next batch, proposed from the scores.
  void ProposeBatches();
  // The scored configurations of a search's jobs (every one ended), as its next batch learns
  // from them; an error when the store could not be read.
  StatusOr<std::vector<TpeTrial>> SearchHistory(const std::vector<SweepJob>& jobs,
                                                const SweepSpec& spec);
  // The schedulers' decisions on the paused jobs of the sweeps where something changed.
  void Schedule();
  // A scheduler's decisions on a sweep's paused jobs (all of `jobs`); false when a metric could
  // not be read (decided again later).
  bool DecideRungs(int64_t sweep_id, const Scheduler& scheduler, const std::vector<SweepJob>& jobs);
  // A PBT sweep's generation, decided once every job waits at it (coordinator/pbt.h) and stored
  // with what it hands from job to job before its jobs go on; false when the store could not be
  // read or written (decided again later).
  bool DecidePbt(int64_t sweep_id, const Pbt& pbt, const std::vector<SweepJob>& jobs);
  // The schedule's changes of a job's parameters, for its assignment.
  void AddParamChanges(const Job& job, const SweepPlan& plan, wire::JobAssignment* a);
  // Drops the models the sweeps' `models:` rules no longer keep (coordinator/model_retention.h):
  // for a sweep with nothing left running, and for one that stored kPruneEvery models (or
  // kPruneEveryBytes of them) since.
  void PruneModels();
  // After decisions taken from `started` to `now` (the injected clock's seconds): when the next
  // may be taken (CoordinatorOptions::schedule_share).
  void ThrottleSchedule(double started, double now);
  // A job's metric at a rung of its scheduler, cached (the episodes before a rung never change).
  StatusOr<std::optional<double>> Metric(const Scheduler& scheduler, int64_t job_id,
                                         int64_t episode, size_t k = 0);
  void Dispatch();
  // Whether a live worker that takes jobs declared the program (status: jobs wait for one).
  bool SomeWorkerHas(const std::string& program) const;
  // The episodes of `rows` the store already holds for the job (a rerun from episode 0, or a
  // batch sent again) must be the stored ones: OK, or why the first that differs does not match.
  Status CheckReplay(const Job& job, const std::vector<EpisodeResult>& rows);

  Store& store_;
  AlgorithmParams algorithms_;
  CoordinatorOptions options_;
  std::function<double()> clock_;
  std::unique_ptr<ZapAuthenticator> zap_;  // before socket_: it must exist first
  RouterSocket socket_;

  JobTable jobs_;
  std::map<std::string, WorkerInfo> workers_;  // by routing id
  int64_t dropped_ = 0;
  int64_t store_failures_ = 0;
  int64_t invalid_claims_ = 0;
  int64_t missed_assignments_ = 0;
  int64_t stalled_jobs_ = 0;
  bool flush_failing_ = false;
  double last_heartbeat_sent_ = 0;
  double last_liveness_check_ = 0;
  double last_file_check_ = 0;
  // The episodes and steps of each recent commit, over the last kRateWindow seconds.
  struct StoredRound {
    double time = 0;
    int64_t episodes = 0, steps = 0;
  };
  static constexpr double kRateWindow = 5.0;
  std::deque<StoredRound> stored_;
  std::map<int64_t, SweepPlan> plans_;                   // by sweep
  std::set<int64_t> to_schedule_;                        // sweeps to decide on
  struct HeldAck {
    RouterMessage to;  // without its payload
    int64_t job_id = 0;
    uint64_t seq = 0;
  };
  std::vector<HeldAck> finished_acks_;
  std::set<int64_t> to_propose_;                         // TPE searches to look at
  std::set<std::pair<int64_t, int64_t>> regained_;       // (job, episodes) sent to regain a state
  // Sweeps' models stored since their last pruning: how many, and their bytes.
  std::map<int64_t, std::pair<int64_t, int64_t>> models_added_;
  // Their ended jobs' scores by the first objective, what ModelsToDrop ranks by
  // (ResultsReader::FinalScores), read once: an ended job's never change. By sweep, then job;
  // a sweep's go when it has nothing left running.
  std::map<int64_t, std::map<int64_t, std::vector<double>>> ended_scores_;
  // The sweep's jobs as ModelsToDrop ranks them: every job, the ended ones with their scores.
  StatusOr<std::vector<JobResult>> EndedScores(int64_t sweep_id);
  double next_schedule_ = 0;  // clock_() seconds; not before (see Schedule)
  // (job, episode, objective)
  std::map<std::tuple<int64_t, int64_t, size_t>, std::optional<double>> metrics_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_COORDINATOR_H_
