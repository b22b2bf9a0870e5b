#include "coordinator/coordinator.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <tuple>

#include "common/model_retention.h"
#include "common/program_params.h"
#include "common/sweep_expansion.h"
#include "common/text.h"
#include "common/tpe.h"
#include "common/wire_records.h"

namespace mcsweep {
namespace {

// At most this many messages are taken per round, so a flood cannot starve commits and acks.
constexpr int kMessagesPerRound = 2000;

// Who may send each message: workers their heartbeats, batches and JobFinished; clients the rest.
PeerRole SenderRole(wire::Envelope::BodyCase body) {
  switch (body) {
    case wire::Envelope::kHeartbeat:
    case wire::Envelope::kBatch:
    case wire::Envelope::kCheckpoint:
    case wire::Envelope::kFinished:
    case wire::Envelope::kGoodbye:
      return PeerRole::kWorker;
    default:
      return PeerRole::kClient;
  }
}

}  // namespace

double WallClock() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

google::protobuf::ArenaOptions Coordinator::RoundArenaOptions(char* block) {
  google::protobuf::ArenaOptions options;
  options.initial_block = block;
  options.initial_block_size = kRoundBlockBytes;
  return options;
}

Coordinator::Coordinator(TransportContext& ctx, Store& store, AlgorithmParams algorithms,
                         CoordinatorOptions options, std::function<double()> clock)
    : store_(store),
      algorithms_(std::move(algorithms)),
      options_(options),
      clock_(std::move(clock)),
      zap_(options_.security.enabled()
               ? std::make_unique<ZapAuthenticator>(
                     ctx, options_.security.allowed,
                     [](const std::string& key, const std::string& address) {
                       spdlog::warn("refused a peer at {} with unknown key {}", address, key);
                     })
               : nullptr),
      socket_(ctx, options_.security),
      jobs_(store, options_.max_attempts),
      fleet_(
          options_.flap_failures, [this](const std::string& peer) { return jobs_.JobsOn(peer); },
          [this](const std::string& peer) { return jobs_.HeldOn(peer); }),
      pace_(options_.heartbeat_interval, options_.max_heartbeats_per_second, options_.liveness),
      planner_(store, jobs_, algorithms_, {options_.check_job, options_.schedule_share}, clock_),
      queries_(store) {
  fleet_.SetJobsAhead(options_.jobs_ahead);
  // What a job asks of its worker: its sweep's resources:, with its own parameters (checked at
  // expansion; a file that no longer parses asks one CPU).
  jobs_.SetDemand(
      [this](const Job& job) {
        const SweepPlan& plan = planner_.PlanOf(job.def.sweep_id);
        if (!plan.resources.given) return Resources{};
        auto asked = JobResources(plan.resources, job.def.params_json);
        if (!asked.ok()) {
          spdlog::warn("job {}: {}; it asks one CPU", job.def.id, asked.status().message());
          return Resources{};
        }
        return *asked;
      },
      [this](int64_t sweep_id) {
        const ResourcesSpec& r = planner_.PlanOf(sweep_id).resources;
        return !r.cpus.param.empty() || !r.gpus.param.empty() || !r.memory_mib.param.empty();
      });
}

StatusOr<std::string> Coordinator::Bind(const std::string& endpoint) {
  return socket_.Bind(endpoint);
}

Status Coordinator::Recover() {
  const double lease =
      options_.adopt_running ? 2.0 * options_.heartbeat_interval * options_.liveness : 0.0;
  MCSWEEP_RETURN_IF_ERROR(jobs_.Load(clock_() + lease));
  MCSWEEP_RETURN_IF_ERROR(planner_.Recover());
  if (!jobs_.Idle()) {
    spdlog::info("recovered unfinished jobs; those that were running wait for their workers");
  }
  return Status::Ok();
}

Status Coordinator::Run(const std::atomic<bool>& stop) {
  while (!stop.load()) {
    MCSWEEP_RETURN_IF_ERROR(RunOnce(50));
  }
  return Status::Ok();
}

Status Coordinator::RunOnce(int poll_ms) {
  // A deleted database file takes everything written after with it: stop instead.
  if (const double now = clock_(); now - last_file_check_ >= 1.0) {
    last_file_check_ = now;
    MCSWEEP_RETURN_IF_ERROR(store_.CheckFileStillThere());
  }
  round_arena_.Reset();  // the last round's messages
  std::vector<Message> batches, others;
  Receive(poll_ms, &batches, &others);
  if (!batches.empty()) StoreBatches(batches);
  // After the batches: a JobFinished then sees every episode its worker sent before it.
  for (const auto& [m, e] : others) Handle(m, *e);
  CheckLiveness();
  // With transitions still unwritten the store is unavailable: starting jobs would fail too.
  if (!FlushTransitions()) return Status::Ok();
  SendFinishedAcks();
  // Decisions read the store, which now holds every transition; they are written at once.
  planner_.Round();
  if (FlushTransitions()) Dispatch();
  return Status::Ok();
}

void Coordinator::Receive(int poll_ms, std::vector<Message>* batches,
                          std::vector<Message>* others) {
  if (!socket_.Poll(poll_ms)) return;
  for (int i = 0; i < kMessagesPerRound; ++i) {
    auto m = socket_.Receive();
    if (!m) break;
    wire::Envelope& e = *google::protobuf::Arena::CreateMessage<wire::Envelope>(&round_arena_);
    if (!m->well_framed || !DecodeEnvelope(m->payload, &e)) {
      ++dropped_;
      AnswerUnparsed(*m);
      continue;
    }
    if (e.version() != wire::VERSION_CURRENT) {
      ++dropped_;
      spdlog::warn("dropped a message of protocol version {}", e.version());
      ReplyError(*m, wire::Error::VERSION,
                 "protocol version " + std::to_string(e.version()) + " is not spoken here");
      continue;
    }
    // Under CURVE every connection has a role (its key's); without, the transport cannot tell.
    const PeerRole may = SenderRole(e.body_case());
    if (options_.security.enabled() && m->role != may) {
      ++dropped_;
      spdlog::warn("dropped a message only a {} may send, from a {} key", PeerRoleName(may),
                   PeerRoleName(m->role));
      ReplyError(
          *m, wire::Error::BAD_REQUEST,
          "this key may not send that: it is not a " + std::string(PeerRoleName(may)) + " key");
      continue;
    }
    (e.has_batch() ? batches : others)->emplace_back(std::move(*m), &e);
  }
}

void Coordinator::Acknowledge(const RouterMessage& m, int64_t job_id, uint64_t seq) {
  wire::Envelope ack;
  ack.mutable_ack()->set_job_id(job_id);
  ack.mutable_ack()->set_batch_seq(seq);
  Reply(m, ack);
}

void Coordinator::SendFinishedAcks() {
  for (const HeldAck& a : finished_acks_) Acknowledge(a.to, a.job_id, a.seq);
  finished_acks_.clear();
}

void Coordinator::TellToStop(const std::string& peer, int64_t job_id) {
  wire::Envelope stop;
  stop.mutable_stop_job()->set_job_id(job_id);
  socket_.Send(peer, false, EncodeEnvelope(stop));
}

void Coordinator::Reply(const RouterMessage& m, wire::Envelope& e) {
  socket_.Send(m.peer, m.req_style, EncodeEnvelope(e));
}

void Coordinator::ReplyError(const RouterMessage& m, wire::Error::Code code,
                             const std::string& msg) {
  wire::Envelope e = ErrorReply(code, msg);
  Reply(m, e);
}

void Coordinator::Handle(const RouterMessage& m, const wire::Envelope& e) {
  if (std::optional<wire::Envelope> answer = queries_.Answer(e)) return Reply(m, *answer);
  switch (e.body_case()) {
    case wire::Envelope::kSubmit:
      return OnSubmit(m, e.submit());
    case wire::Envelope::kStatusQuery:
      return OnStatus(m, e.status_query());
    case wire::Envelope::kCancel:
      return OnCancel(m, e.cancel());
    case wire::Envelope::kExtend:
      return OnExtend(m, e.extend());
    case wire::Envelope::kUpdate:
      return OnUpdate(m, e.update());
    case wire::Envelope::kRetry:
      return OnRetry(m, e.retry());
    case wire::Envelope::kAsk:
      return OnAsk(m, e.ask());
    case wire::Envelope::kTell:
      return OnTell(m, e.tell());
    case wire::Envelope::kHeartbeat:
      return OnHeartbeat(m, e.heartbeat());
    case wire::Envelope::kFinished:
      return OnFinished(m, e.finished());
    case wire::Envelope::kCheckpoint:
      return OnCheckpoint(m, e.checkpoint());
    case wire::Envelope::kGoodbye:
      return OnGoodbye(m, e.goodbye());
    default:
      ++dropped_;
      spdlog::warn("dropped an unexpected message (field {})", static_cast<int>(e.body_case()));
      ReplyError(m, wire::Error::BAD_REQUEST, "unexpected message");
  }
}

void Coordinator::OnSubmit(const RouterMessage& m, const wire::SubmitSweep& s) {
  const std::string file = s.file_name().empty() ? "sweep" : s.file_name();
  auto submitted = planner_.Submit(s.spec_yaml(), file, s.force_new(), options_.max_jobs);
  if (!submitted.ok()) {
    const bool bad = submitted.status().code() == Status::Code::kInvalidArgument;
    return ReplyError(m, bad ? wire::Error::BAD_REQUEST : wire::Error::INTERNAL,
                      submitted.status().message());
  }
  wire::Envelope reply;
  wire::SubmitReply* r = reply.mutable_submit_reply();
  r->set_sweep_id(submitted->sweep_id);
  r->set_jobs(submitted->jobs);
  r->set_warm_trials(submitted->warm_trials);
  r->set_warm_skipped(submitted->warm_skipped);
  r->set_skip_note(submitted->skip_note);
  if (submitted->existing) {
    auto requeued = ResumeIfCancelled(submitted->sweep_id);
    if (!requeued.ok()) return ReplyError(m, wire::Error::INTERNAL, requeued.status().message());
    r->set_existing(true);
    r->set_requeued(*requeued);
  }
  Reply(m, reply);
}

StatusOr<int64_t> Coordinator::ResumeIfCancelled(int64_t sweep_id) {
  auto counts = store_.Counts(sweep_id);
  if (!counts.ok()) return counts.status();
  if (counts->empty() || counts->front().cancelled == 0) return int64_t{0};
  // The cancel itself must be in the store before it is undone.
  if (!FlushTransitions()) {
    return Status::Unavailable("the database is busy; submit again in a moment");
  }
  if (const size_t stopping = jobs_.JobsIn(sweep_id); stopping > 0) {
    return Status::Unavailable(fmt::format(
        "sweep {} was cancelled and {} of its jobs are still stopping; submit again once they "
        "have (mcsweep status {})",
        sweep_id, stopping, sweep_id));
  }
  auto requeued = store_.ResumeCancelled(sweep_id);
  if (!requeued.ok()) return requeued.status();
  jobs_.AddQueued(*requeued);
  planner_.Resumed(sweep_id);
  spdlog::info("sweep {} resumed: {} cancelled jobs queued again", sweep_id, requeued->size());
  return static_cast<int64_t>(requeued->size());
}

double Coordinator::EtaSeconds(const SweepCounts& c, double steps_per_second) const {
  if (c.queued + c.running + c.paused + c.to_propose == 0 || steps_per_second <= 0) return -1;
  std::vector<JobSteps> costs = jobs_.Costs(c.sweep_id);
  // A search's jobs still to be proposed cost what the others do.
  const int64_t planned = costs.empty() ? 0 : costs.front().planned;
  if (c.to_propose > 0) costs.push_back({planned, 0, 0, 0, NAN, c.to_propose});
  const std::optional<double> left = RemainingSteps(costs, jobs_.WholeJobSteps(c.sweep_id));
  return left ? *left / steps_per_second : -1;
}

std::string Coordinator::WaitingFor(int64_t sweep_id) {
  if (!planner_.PlanOf(sweep_id).resources.given || fleet_.size() == 0) return "";
  // Of its first 10,000 queued jobs (a status query stays cheap), those no live worker could
  // ever run, and the largest of what they ask.
  int64_t waiting = 0;
  Resources most{0, 0, 0};
  for (const Resources& asks : jobs_.QueuedDemands(sweep_id, 10000)) {
    if (fleet_.SomeWorkerOffers(asks)) continue;
    ++waiting;
    most = {std::max(most.cpus, asks.cpus), std::max(most.gpus, asks.gpus),
            std::max(most.memory_mib, asks.memory_mib)};
  }
  if (waiting == 0) return "";
  return fmt::format("{} {} up to {}; the most a live worker offers: {}",
                     Plural(waiting, "queued job"), waiting == 1 ? "asks" : "ask",
                     ResourcesText(most), ResourcesText(fleet_.LargestOffer()));
}

void Coordinator::OnStatus(const RouterMessage& m, const wire::StatusQuery& q) {
  auto counts = store_.Counts(q.sweep_id());
  if (!counts.ok()) {
    wire::Envelope error = QueryErrorReply(counts.status());
    return Reply(m, error);
  }
  // What was stored over the last few seconds: the rates, and what the ETA divides by.
  const double now = clock_();
  while (!stored_.empty() && stored_.front().time < now - kRateWindow) stored_.pop_front();
  double recent_episodes = 0, recent_steps = 0;
  for (const StoredRound& round : stored_) {
    recent_episodes += static_cast<double>(round.episodes);
    recent_steps += static_cast<double>(round.steps);
  }
  wire::Envelope reply;
  wire::StatusReply* r = reply.mutable_status_reply();
  for (SweepCounts c : *counts) {
    c.eta_seconds = EtaSeconds(c, recent_steps / kRateWindow);
    // A program's sweep: whether its queued jobs wait for a worker that has the program.
    if (c.algorithm == kProgramAlgorithm && (c.queued > 0 || c.running > 0 || c.paused > 0)) {
      const SweepPlan& plan = planner_.PlanOf(c.sweep_id);
      c.program = plan.program;
      c.waiting_for_program = c.queued > 0 && !fleet_.SomeWorkerHas(plan.program);
      c.replayed = plan.replayed;
    }
    if (c.queued > 0) c.waiting_for = WaitingFor(c.sweep_id);
    ToWire(c, r->add_sweeps());
  }
  r->set_workers(static_cast<int64_t>(fleet_.size()));
  r->set_free_slots(fleet_.FreeSlots());
  r->set_episodes_per_second(recent_episodes / kRateWindow);
  r->set_dropped_messages(dropped_);
  r->set_store_failures(store_failures_);
  r->set_pending_transitions(static_cast<int64_t>(jobs_.pending()));
  r->set_missed_assignments(missed_assignments_);
  r->set_stalled_jobs(stalled_jobs_);
  for (const auto& [peer, w] : fleet_.workers()) {
    if (w.missed_assignments == 0 && w.busy_elsewhere == 0) continue;
    wire::WorkerNote* note = r->add_worker_notes();
    note->set_worker(w.name);
    note->set_missed_assignments(w.missed_assignments);
    note->set_busy_elsewhere(w.busy_elsewhere);
    if (r->worker_notes_size() >= 20) break;  // the status of a fleet stays short
  }
  r->set_invalid_claims(invalid_claims_);
  // Where the running jobs that hold cores or GPUs run.
  const std::vector<const Job*> held = jobs_.RunningHeld(q.sweep_id());
  for (const Job* job : held) {
    if (r->running_jobs_size() >= 50) break;
    wire::RunningJobRow* row = r->add_running_jobs();
    row->set_job_id(job->def.id);
    row->set_sweep_id(job->def.sweep_id);
    row->set_worker(job->worker);
    *row->mutable_resources() = job->held;
  }
  r->set_running_jobs_left(static_cast<int64_t>(held.size()) - r->running_jobs_size());
  Reply(m, reply);
}

wire::Error::Code WireCode(const Status& s) {
  return s.code() == Status::Code::kInvalidArgument ? wire::Error::BAD_REQUEST
         : s.code() == Status::Code::kNotFound      ? wire::Error::NOT_FOUND
                                                    : wire::Error::INTERNAL;
}

void Coordinator::OnExtend(const RouterMessage& m, const wire::ExtendSweep& x) {
  auto extended = planner_.Extend(x.sweep_id(), x.count(), options_.max_jobs);
  if (!extended.ok()) {
    return ReplyError(m, WireCode(extended.status()), extended.status().message());
  }
  wire::Envelope reply;
  reply.mutable_extend_reply()->set_sweep_id(x.sweep_id());
  reply.mutable_extend_reply()->set_jobs(extended->jobs);
  reply.mutable_extend_reply()->set_added(extended->added);
  Reply(m, reply);
}

void Coordinator::OnUpdate(const RouterMessage& m, const wire::UpdateSweep& u) {
  if (!u.has_max_concurrent() && !u.has_count()) {
    return ReplyError(m, wire::Error::BAD_REQUEST,
                      "nothing to update: give max_concurrent or count");
  }
  auto updated = planner_.Update(
      u.sweep_id(),
      u.has_max_concurrent() ? std::optional<int64_t>(u.max_concurrent()) : std::nullopt,
      u.has_count() ? std::optional<int64_t>(u.count()) : std::nullopt, options_.max_jobs);
  if (!updated.ok()) return ReplyError(m, WireCode(updated.status()), updated.status().message());
  wire::Envelope reply;
  wire::UpdateReply* r = reply.mutable_update_reply();
  r->set_sweep_id(u.sweep_id());
  r->set_jobs(updated->jobs);
  for (const std::string& change : updated->changes) r->add_changes(change);
  Reply(m, reply);
}

StatusOr<std::vector<JobRecord>> Coordinator::RetryFailed(const wire::RetrySweep& r) {
  constexpr int kMostJobs = 100000;
  if (r.job_ids_size() > kMostJobs) {
    return Status::InvalidArgument(
        fmt::format("{} jobs named; at most {} in one retry", r.job_ids_size(), kMostJobs));
  }
  MCSWEEP_RETURN_IF_ERROR(store_.CheckSweep(r.sweep_id()));
  if (planner_.PlanOf(r.sweep_id()).pbt) {
    return Status::InvalidArgument(fmt::format(
        "sweep {} is population-based training: a member's generations are one run, so a failed "
        "member is not run again alone; submit the sweep again with --new",
        r.sweep_id()));
  }
  // A job's failure must be in the store before it is undone.
  if (!FlushTransitions()) {
    return Status::Unavailable("the database is busy; retry again in a moment");
  }
  const std::vector<int64_t> asked(r.job_ids().begin(), r.job_ids().end());
  auto requeued = store_.RetryFailed(r.sweep_id(), asked, clock_());
  if (!requeued.ok()) return requeued.status();
  jobs_.AddQueued(*requeued);
  planner_.Resumed(r.sweep_id());
  spdlog::info("sweep {}: {} failed jobs queued again from episode 0", r.sweep_id(),
               requeued->size());
  return requeued;
}

void Coordinator::OnRetry(const RouterMessage& m, const wire::RetrySweep& r) {
  auto requeued = RetryFailed(r);
  if (!requeued.ok())
    return ReplyError(m, WireCode(requeued.status()), requeued.status().message());
  auto counts = store_.Counts(r.sweep_id());
  if (!counts.ok()) return ReplyError(m, wire::Error::INTERNAL, counts.status().message());
  wire::Envelope reply;
  wire::RetryReply* out = reply.mutable_retry_reply();
  out->set_sweep_id(r.sweep_id());
  for (const JobRecord& job : *requeued) out->add_requeued(job.job.id);
  out->set_failed_left(counts->empty() ? 0 : counts->front().failed);
  Reply(m, reply);
}

void Coordinator::OnCancel(const RouterMessage& m, const wire::CancelSweep& c) {
  if (const Status known = store_.CheckSweep(c.sweep_id()); !known.ok()) {
    wire::Envelope error = QueryErrorReply(known);
    return Reply(m, error);
  }
  int64_t cancelled = 0;
  const auto to_stop = jobs_.CancelSweep(c.sweep_id(), &cancelled);
  for (const auto& [id, peer] : to_stop) TellToStop(peer, id);
  spdlog::info("sweep {} cancelled: {} queued jobs dropped, {} running told to stop", c.sweep_id(),
               cancelled, to_stop.size());
  wire::Envelope reply;
  reply.mutable_cancel_reply()->set_cancelled(cancelled);
  reply.mutable_cancel_reply()->set_stopping(static_cast<int64_t>(to_stop.size()));
  Reply(m, reply);
}

bool Coordinator::FlushTransitions() {
  const size_t pending = jobs_.pending();
  if (pending == 0) return true;
  const Status s = jobs_.Flush(clock_());
  if (!s.ok()) {
    if (!flush_failing_) {
      spdlog::warn("{} job state changes wait for the database ({}); retrying every round", pending,
                   s.message());
    }
    flush_failing_ = true;
    return false;
  }
  if (flush_failing_) spdlog::info("the database took the {} waiting job state changes", pending);
  flush_failing_ = false;
  return true;
}

void Coordinator::Dispatch() {
  // Workers our jobs left may have room again (a busy one's heartbeat says so too).
  for (const std::string& peer : jobs_.TakeFreedPeers()) fleet_.Touch(peer);
  const size_t queued = jobs_.queued();
  if (queued == 0) return;
  // What each worker has free (its offer less what our jobs there hold); jobs go round robin
  // over them, so a sweep spreads over all, each only where what it asks is free.
  std::vector<Offer> offers =
      fleet_.Offers(clock_(), options_.jobs_ahead > 0 && jobs_.AnyShortQueued());
  if (offers.empty()) return;
  // A job of a user's program goes only to a worker that declared the program.
  const JobTable::Fits fits = [this](const Job& job, const std::string& peer) {
    if (job.def.algorithm != kProgramAlgorithm) return true;
    const WorkerInfo* w = fleet_.Find(peer);
    return w != nullptr && w->programs.count(planner_.PlanOf(job.def.sweep_id).program) > 0;
  };
  auto started = jobs_.Start(std::move(offers), clock_(), fits);
  if (!started.ok()) {
    spdlog::warn("starting jobs failed ({}); they stay queued", started.status().message());
    return;
  }
  for (const Assignment& a : *started) {
    wire::Envelope e;
    *e.mutable_assignment() = a.message;
    const Job* job = jobs_.Find(a.message.job_id());
    if (job == nullptr) continue;
    SweepPlan& plan = planner_.PlanOf(job->def.sweep_id);
    if (plan.models.keep == ModelsRule::Keep::kNone) e.mutable_assignment()->set_skip_model(true);
    if (job->def.algorithm == kProgramAlgorithm) {
      e.mutable_assignment()->set_program(plan.program);
      e.mutable_assignment()->set_timeout_seconds(plan.timeout_seconds);
    }
    planner_.AddParamChanges(*job, e.mutable_assignment());
    // A job that ran before resumes from its last checkpoint (its episodes are all stored);
    // one with no episodes stored has none to resume from, and costs no query.
    int64_t resume_at = 0;
    if (job->episodes_stored > 0) {
      auto checkpoint = store_.GetCheckpoint(a.message.job_id());
      if (checkpoint.ok() && checkpoint->has_value() &&
          (*checkpoint)->first <= job->episodes_stored) {
        resume_at = (*checkpoint)->first;
        e.mutable_assignment()->set_checkpoint_episodes((*checkpoint)->first);
        e.mutable_assignment()->set_checkpoint(std::move((*checkpoint)->second));
      } else {
        // No state to resume from: it runs again from episode 0, and every episode stored must
        // come again, equal (CheckReplay).
        ++plan.replayed;
        spdlog::info(
            "job {}: no checkpoint to resume from; runs again from episode 0, and its "
            "{} stored episodes must come again, equal",
            job->def.id, job->episodes_stored);
      }
    }
    // It pauses at its first rung after where it starts, not after what is stored: a rung it
    // passed before a crash lost its pause there (and its state) is reached again, and decided
    // with it, as it would have been without the crash. A rung it was promoted from is behind it.
    if (const PausePolicy* s = plan.pauses.get(); s != nullptr) {
      e.mutable_assignment()->set_pause_after(
          s->NextPause(job->def.params_json, std::max(resume_at, job->promoted_at)));
    }
    socket_.Send(a.peer, false, EncodeEnvelope(e));
  }
}

}  // namespace mcsweep
