// Coordinator: the sweep service's centre, which routes. It owns the results Store, expands
// submitted sweeps into queued jobs, hands jobs to free worker slots, stores the episode batches
// workers stream back (one transaction per poll round, acknowledged only once committed) and
// tracks worker liveness from heartbeats (coordinator/fleet.h). Beside it, and driven by it: the
// SweepPlanner (coordinator/sweep_planner.h) decides what each sweep's file says beyond its
// jobs (search batches, pauses, kept models), and the QueryService (coordinator/query_service.h)
// answers the read-only queries. See proto/mcsweep.proto for the message flow. Its handlers of
// workers' messages are in coordinator/worker_messages.cc, the rest in coordinator.cc.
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
#include <string>
#include <vector>

#include "common/status.h"
#include "common/sweep_expansion.h"
#include "common/sweep_spec.h"
#include "common/transport.h"
#include "coordinator/episode_validation.h"
#include "coordinator/fleet.h"
#include "coordinator/job_table.h"
#include "coordinator/query_service.h"
#include "coordinator/store.h"
#include "coordinator/sweep_planner.h"

namespace mcsweep {

struct CoordinatorOptions {
  int64_t max_jobs = 100000;        // largest sweep accepted
  double heartbeat_interval = 1.0;  // seconds
  int liveness = 3;                 // missed heartbeats before a worker is declared dead
  // The most heartbeats a second the whole fleet sends: a larger fleet is asked to beat less
  // often than heartbeat_interval (HeartbeatPace). 0: no bound.
  double max_heartbeats_per_second = 1000;
  // Short jobs each worker may hold beyond its slots, waiting there for a core (a sweep's jobs
  // are short once JobTable::kShortJobsSeen ended within kShortJobSeconds each): with 1, the
  // next job starts the moment one ends, not a round trip later (1.2 ms jobs went from 0.48 to
  // 0.71-0.73 of the bare loop). The binary's coordinators take 1; 0 (the default here): none.
  int jobs_ahead = 0;
  int max_attempts = 3;   // attempts before a job is failed
  int flap_failures = 3;  // jobs failing in a row before a worker gets no more
  // A running job that sends nothing (no batch, no checkpoint) for longer than the larger of
  // this and kStallFactor x the longest gap between its batches so far is a stall: retried as
  // a failure. 0: never.
  double stall_seconds = 600;
  // The most of the coordinator's time that its schedulers' decisions may take: after a decision
  // that took over 1 ms the next waits (in real time) until this share holds. 0: no limit (tests
  // that drive rounds by hand, whose next decision must come in the next round).
  double schedule_share = 0.1;
  bool adopt_running = true;  // after a restart, wait for workers to take their jobs back
  ServerSecurity security;    // CURVE: the coordinator's keys and the allowed peers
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

// A refusal as the protocol says it: InvalidArgument is BAD_REQUEST, NotFound NOT_FOUND, the rest
// INTERNAL.
wire::Error::Code WireCode(const Status& s);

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
  size_t live_workers() const { return fleet_.size(); }

 private:
  // A round's messages are decoded onto round_arena_, freed at once when the next round begins:
  // a batch's hundred episodes cost no allocation each (most of a batch's decoding, before).
  using Message = std::pair<RouterMessage, wire::Envelope*>;

  // Takes up to a round's worth of messages, sorting the episode batches from the rest.
  void Receive(int poll_ms, std::vector<Message>* batches, std::vector<Message>* others);
  void Handle(const RouterMessage& m, const wire::Envelope& e);
  void Reply(const RouterMessage& m, wire::Envelope& e);
  void ReplyError(const RouterMessage& m, wire::Error::Code code, const std::string& msg);
  void OnSubmit(const RouterMessage& m, const wire::SubmitSweep& s);
  // A cancelled sweep submitted again: its cancelled jobs queued again; how many (0 when it was
  // not cancelled). Unavailable while its cancel is not written or jobs are still stopping.
  StatusOr<int64_t> ResumeIfCancelled(int64_t sweep_id);
  void OnStatus(const RouterMessage& m, const wire::StatusQuery& q);
  void OnCancel(const RouterMessage& m, const wire::CancelSweep& c);
  void OnExtend(const RouterMessage& m, const wire::ExtendSweep& x);
  void OnUpdate(const RouterMessage& m, const wire::UpdateSweep& u);
  void OnRetry(const RouterMessage& m, const wire::RetrySweep& r);
  // What `peer` says running `job_id` holds (a heartbeat's listing, its JobFinished): kept in
  // memory, and stored when it changes.
  void StoreDevices(int64_t job_id, const std::string& peer, const wire::JobResources& held);
  // What a JobFinished claims, held to what we know (its rung, its episodes, a stop, its
  // model): InvalidArgument saying what is false. Sets `rung` for a pause at one.
  Status CheckFinished(const Job& job, const wire::JobFinished& f, int* rung);
  // Its queued jobs that ask more than any live worker offers, in words ("" when none).
  std::string WaitingFor(int64_t sweep_id);
  // Failed jobs of a sweep queued again (RetrySweep): returns them, or why not.
  StatusOr<std::vector<JobRecord>> RetryFailed(const wire::RetrySweep& r);
  // Ask and tell (coordinator/ask_tell.cc).
  void OnAsk(const RouterMessage& m, const wire::AskJob& a);
  void OnTell(const RouterMessage& m, const wire::TellEpisodes& t);
  void OnHeartbeat(const RouterMessage& m, const wire::Heartbeat& h);
  // Our heartbeat to the workers, with the period we ask when the fleet is paced.
  std::string HeartbeatFrame() const;
  // Takes back the leased jobs the worker's heartbeat lists (after a restart), and holds its
  // running jobs to what it lists (see JobTable::Unlisted).
  void Reconcile(const std::string& peer, WorkerInfo& w, const wire::Heartbeat& h);
  // A frame protobuf refuses as an Envelope: a job's message is acknowledged (so that its
  // worker stops sending it) and fails its attempt; anything else is answered with an error.
  void AnswerUnparsed(const RouterMessage& m);
  void OnFinished(const RouterMessage& m, const wire::JobFinished& f);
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
  void Dispatch();

  Store& store_;
  AlgorithmParams algorithms_;
  CoordinatorOptions options_;
  std::function<double()> clock_;
  std::unique_ptr<ZapAuthenticator> zap_;  // before socket_: it must exist first
  RouterSocket socket_;

  JobTable jobs_;
  Fleet fleet_;
  HeartbeatPace pace_;
  SweepPlanner planner_;
  QueryService queries_;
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
  // round_arena_'s first block, which its resets keep: a round's batches decode into memory
  // already there (before, every round grew the heap again).
  static constexpr size_t kRoundBlockBytes = 4 << 20;
  static google::protobuf::ArenaOptions RoundArenaOptions(char* block);
  std::unique_ptr<char[]> round_block_{new char[kRoundBlockBytes]};
  google::protobuf::Arena round_arena_{RoundArenaOptions(round_block_.get())};
  struct HeldAck {
    RouterMessage to;  // without its payload
    int64_t job_id = 0;
    uint64_t seq = 0;
  };
  std::vector<HeldAck> finished_acks_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_COORDINATOR_H_
