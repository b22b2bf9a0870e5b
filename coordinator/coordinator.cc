#include "coordinator/coordinator.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <tuple>

#include "common/program_params.h"
#include "common/sweep_expansion.h"
#include "common/sweep_identity.h"
#include "common/text.h"
#include "common/tpe.h"
#include "coordinator/model_retention.h"

namespace mcsweep {
namespace {

// At most this many messages are taken per round, so a flood cannot starve commits and acks.
constexpr int kMessagesPerRound = 2000;

// The most jobs of a heartbeat's list that are read: a worker holds at most its 4,096 slots' jobs
// and those whose end is not acknowledged yet; a frame of a million entries would otherwise cost
// every round it arrives in.
constexpr int kMaxListedJobs = 16384;

// A peer's name for our log and status: at most 100 bytes (as `worker --name` allows), control
// characters shown as '?', so a peer cannot flood or forge log lines.
std::string ReadableName(const std::string& claimed) {
  size_t n = std::min<size_t>(claimed.size(), 100);
  // Cut at a character's first byte: a proto3 string must stay UTF-8.
  while (n < claimed.size() && n > 0 && (static_cast<unsigned char>(claimed[n]) & 0xC0) == 0x80) {
    --n;
  }
  std::string name = claimed.substr(0, n);
  for (char& c : name) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  return name;
}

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
      jobs_(store, options_.max_attempts) {}

void Coordinator::SetPlan(int64_t sweep_id, const SweepSpec& spec, const std::string& file,
                          int64_t episodes) {
  SweepPlan plan;
  if (spec.scheduler) {
    plan.scheduler =
        std::make_unique<Scheduler>(*spec.scheduler, spec.AllObjectives(), spec.name, episodes);
  }
  if (spec.pbt) {
    // Its generations are where its jobs pause: rungs every interval from the first (a median
    // scheduler's layout, with PBT's score), decided by `pbt`.
    SchedulerSpec every;
    every.kind = SchedulerSpec::Kind::kMedian;
    every.grace_episodes = every.interval = spec.pbt->interval;
    every.window = spec.pbt->window;
    plan.scheduler = std::make_unique<Scheduler>(every, spec.objective, spec.name, episodes);
    if (auto params = SpecParams(spec, algorithms_); params.ok()) {
      plan.pbt = std::make_unique<Pbt>(spec, **params, episodes);
    }
  }
  plan.schedules = spec.schedules;
  if (spec.searched()) plan.search = spec;
  plan.file = file;
  plan.models = spec.models;
  plan.objective = spec.objective;
  plan.program = spec.program;
  plan.timeout_seconds = spec.timeout_seconds;
  plans_[sweep_id] = std::move(plan);
}

const Coordinator::SweepPlan& Coordinator::PlanOf(int64_t sweep_id) {
  if (const auto it = plans_.find(sweep_id); it != plans_.end()) return it->second;
  // Read back from the sweep's stored file (a restart): what was valid at submit parses now.
  if (auto sweep = store_.GetSweep(sweep_id); !sweep.ok()) {
    spdlog::warn("sweep {}: cannot read its file ({}); its jobs run to the end", sweep_id,
                 sweep.status().message());
  } else if (auto spec = ParseSweepSpec(sweep->spec_text, sweep->name, algorithms_); !spec.ok()) {
    spdlog::warn("sweep {}: its file no longer parses ({}); its jobs run to the end", sweep_id,
                 spec.status().message());
  } else {
    SetPlan(sweep_id, *spec, sweep->name, sweep->episodes_per_job);
  }
  return plans_[sweep_id];
}

StatusOr<std::string> Coordinator::Bind(const std::string& endpoint) {
  return socket_.Bind(endpoint);
}

Status Coordinator::Recover() {
  const double lease =
      options_.adopt_running ? 2.0 * options_.heartbeat_interval * options_.liveness : 0.0;
  MCSWEEP_RETURN_IF_ERROR(jobs_.Load(clock_() + lease));
  // A TPE search may have ended a batch just before the crash: its next one is still to come.
  auto active = store_.ActiveSweeps();
  if (!active.ok()) return active.status();
  for (const int64_t sweep : *active) {
    if (PlanOf(sweep).search) to_propose_.insert(sweep);
    // Models stored before the restart are ranked again once it has nothing running.
    if (PlanOf(sweep).models.keep == ModelsRule::Keep::kBest)
      models_added_.emplace(sweep, std::make_pair(0, 0));
  }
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
  std::vector<Message> batches, others;
  Receive(poll_ms, &batches, &others);
  if (!batches.empty()) StoreBatches(batches);
  // After the batches: a JobFinished then sees every episode its worker sent before it.
  for (const auto& [m, e] : others) Handle(m, e);
  CheckLiveness();
  // With transitions still unwritten the store is unavailable: starting jobs would fail too.
  if (!FlushTransitions()) return Status::Ok();
  SendFinishedAcks();
  // Decisions read the store, which now holds every transition; they are written at once.
  Schedule();
  ProposeBatches();
  PruneModels();
  if (FlushTransitions()) Dispatch();
  return Status::Ok();
}

void Coordinator::Receive(int poll_ms, std::vector<Message>* batches,
                          std::vector<Message>* others) {
  if (!socket_.Poll(poll_ms)) return;
  for (int i = 0; i < kMessagesPerRound; ++i) {
    auto m = socket_.Receive();
    if (!m) break;
    wire::Envelope e;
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
    (e.has_batch() ? batches : others)->emplace_back(std::move(*m), std::move(e));
  }
}

void Coordinator::AnswerUnparsed(const RouterMessage& m) {
  if (!m.well_framed) {
    spdlog::warn("dropped a malformed message from a peer");
    return;
  }
  wire::EnvelopeHead head;
  int64_t job_id = 0;
  int attempt = 0;
  uint64_t seq = 0;
  if (head.ParseFromString(m.payload) && head.version() == wire::VERSION_CURRENT) {
    switch (head.body_case()) {
      case wire::EnvelopeHead::kBatch:
        std::tie(job_id, attempt, seq) =
            std::tuple(head.batch().job_id(), head.batch().attempt(), head.batch().batch_seq());
        break;
      case wire::EnvelopeHead::kFinished:
        std::tie(job_id, attempt, seq) =
            std::tuple(head.finished().job_id(), head.finished().attempt(), head.finished().seq());
        break;
      case wire::EnvelopeHead::kCheckpoint:
        std::tie(job_id, attempt, seq) = std::tuple(
            head.checkpoint().job_id(), head.checkpoint().attempt(), head.checkpoint().seq());
        break;
      default:
        break;
    }
  }
  if (job_id == 0) {
    spdlog::warn("dropped a malformed message from a peer");
    ReplyError(m, wire::Error::BAD_REQUEST, "not an mcsweep message (protobuf cannot parse it)");
    return;
  }
  // Sent again it would be refused again: acknowledged, and the attempt that sent it is over.
  if (jobs_.RunsOn(job_id, m.peer, attempt)) {
    RejectClaim(m, job_id,
                Status::InvalidArgument("a message protobuf cannot parse (a text in it that is "
                                        "not UTF-8)"));
  } else {
    spdlog::warn("dropped a message protobuf cannot parse, of job {} (attempt {})", job_id,
                 attempt);
  }
  Acknowledge(m, job_id, seq);
}

EpisodeBounds Coordinator::BoundsOf(const Job& job) const {
  // A user's program: no environment whose rules we know, only what every episode obeys.
  if (job.def.algorithm == kProgramAlgorithm) {
    return {std::string(kProgramEnvironment), job.def.episodes, job.max_steps};
  }
  const auto env = options_.environments.find(job.def.algorithm);
  return {env == options_.environments.end() ? "" : env->second, job.def.episodes, job.max_steps};
}

void Coordinator::RejectClaim(const RouterMessage& m, int64_t job_id, const Status& why) {
  ++invalid_claims_;
  ++dropped_;
  WorkerInfo& w = workers_[m.peer];
  spdlog::warn("worker {}: job {}: {}; dropped, and the attempt failed", w.name, job_id,
               why.message());
  if (++w.invalid_claims >= options_.flap_failures && !w.flapping) {
    w.flapping = true;
    spdlog::warn("worker {}: {} false claims; sending it no more work", w.name, w.invalid_claims);
  }
  jobs_.Fail(job_id, "invalid results from worker " + w.name + ": " + why.message());
  TellToStop(m.peer, job_id);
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

void Coordinator::StoreBatches(const std::vector<Message>& batches) {
  std::vector<std::pair<int64_t, std::vector<EpisodeResult>>> accepted;  // (job, rows)
  for (const auto& [m, e] : batches) {
    const wire::EpisodeBatch& b = e.batch();
    if (auto w = workers_.find(m.peer); w != workers_.end()) w->second.last_seen = clock_();
    if (!jobs_.RunsOn(b.job_id(), m.peer, b.attempt())) {
      // From an attempt that is over (or never was): nothing is stored, but the ack lets the
      // worker forget it.
      ++dropped_;
      continue;
    }
    std::vector<EpisodeResult> rows;
    rows.reserve(static_cast<size_t>(b.episodes_size()));
    for (const wire::Episode& ep : b.episodes()) rows.push_back(FromWire(ep));
    const Job& job = *jobs_.Find(b.job_id());
    const Status claim = CheckBatchClaim(BoundsOf(job), rows);
    if (!claim.ok()) {
      RejectClaim(m, b.job_id(), claim);
      continue;
    }
    // A rerun that differs from what is stored is the job's fault (its program is not
    // deterministic, or this machine computes otherwise), not a false claim of the worker's.
    if (const Status replay = CheckReplay(job, rows); !replay.ok()) {
      spdlog::warn("job {}: {}; the attempt failed", b.job_id(), replay.message());
      jobs_.Fail(b.job_id(), replay.message());
      TellToStop(m.peer, b.job_id());
      continue;
    }
    jobs_.Heard(b.job_id(), clock_());
    accepted.emplace_back(b.job_id(), std::move(rows));
  }
  std::vector<int64_t> inserted(accepted.size(), 0);
  if (!accepted.empty()) {
    // A busy or full database (Begin() already retried briefly): give up for this round without
    // acknowledging anything. The workers keep the batches and send them again; nothing
    // unstored is ever acknowledged.
    Status s = store_.Begin();
    for (size_t i = 0; i < accepted.size() && s.ok(); ++i) {
      auto n = store_.InsertEpisodes(accepted[i].first, accepted[i].second);
      if (n.ok()) {
        inserted[i] = *n;
      } else {
        s = n.status();
        store_.Rollback();
      }
    }
    if (s.ok()) s = store_.Commit();
    if (!s.ok()) {
      ++store_failures_;
      spdlog::warn(
          "storing {} episode batches failed ({}); not acknowledging them, the workers "
          "will send them again",
          accepted.size(), s.message());
      return;
    }
  }
  int64_t total = 0, steps = 0;
  for (size_t i = 0; i < accepted.size(); ++i) {
    total += inserted[i];
    const std::vector<EpisodeResult>& rows = accepted[i].second;
    for (size_t k = rows.size() - std::min(rows.size(), static_cast<size_t>(inserted[i]));
         k < rows.size(); ++k) {
      steps += rows[k].steps;
    }
    jobs_.SawSteps(accepted[i].first, rows, inserted[i]);
    jobs_.EpisodesStored(accepted[i].first, inserted[i]);
  }
  stored_.push_back({clock_(), total, steps});
  // Every batch is acknowledged, stale ones too: the ack lets the worker forget them. Except a
  // job waiting to be taken back after a restart: its worker must keep the batch and resend it.
  for (const auto& [m, e] : batches) {
    const Job* job = jobs_.Find(e.batch().job_id());
    if (job != nullptr && job->leased()) continue;
    Acknowledge(m, e.batch().job_id(), e.batch().batch_seq());
  }
}

void Coordinator::Reply(const RouterMessage& m, wire::Envelope& e) {
  socket_.Send(m.peer, m.req_style, EncodeEnvelope(e));
}

void Coordinator::ReplyError(const RouterMessage& m, wire::Error::Code code,
                             const std::string& msg) {
  wire::Envelope e;
  e.mutable_error()->set_code(code);
  e.mutable_error()->set_message(msg);
  Reply(m, e);
}

void Coordinator::ReplyQueryError(const RouterMessage& m, const Status& status) {
  ReplyError(
      m, status.code() == Status::Code::kNotFound ? wire::Error::NOT_FOUND : wire::Error::INTERNAL,
      status.message());
}

void Coordinator::Handle(const RouterMessage& m, const wire::Envelope& e) {
  switch (e.body_case()) {
    case wire::Envelope::kSubmit:
      return OnSubmit(m, e.submit());
    case wire::Envelope::kStatusQuery:
      return OnStatus(m, e.status_query());
    case wire::Envelope::kResultsQuery:
      return OnResults(m, e.results_query());
    case wire::Envelope::kCancel:
      return OnCancel(m, e.cancel());
    case wire::Envelope::kEpisodesQuery:
      return OnEpisodes(m, e.episodes_query());
    case wire::Envelope::kLineageQuery:
      return OnLineage(m, e.lineage_query());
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
  auto spec = ParseSweepSpec(s.spec_yaml(), file, algorithms_);
  if (!spec.ok()) return ReplyError(m, wire::Error::BAD_REQUEST, spec.status().message());
  auto jobs = ExpandSweep(*spec, file, algorithms_, options_.max_jobs, options_.check_job);
  if (!jobs.ok()) return ReplyError(m, wire::Error::BAD_REQUEST, jobs.status().message());
  wire::Envelope reply;
  const std::string identity = CanonicalSpec(*spec);
  if (!s.force_new()) {
    // The same sweep in other words (comments, layout) is the same sweep.
    auto existing = store_.FindSweep(s.spec_yaml(), identity, [this](const std::string& text) {
      auto stored = ParseSweepSpec(text, "stored sweep", algorithms_);
      return stored.ok() ? CanonicalSpec(*stored) : std::string();
    });
    if (!existing.ok()) return ReplyError(m, wire::Error::INTERNAL, existing.status().message());
    if (*existing != 0) {
      auto requeued = ResumeIfCancelled(*existing);
      if (!requeued.ok()) return ReplyError(m, wire::Error::INTERNAL, requeued.status().message());
      reply.mutable_submit_reply()->set_sweep_id(*existing);
      reply.mutable_submit_reply()->set_jobs(spec->JobCount());
      reply.mutable_submit_reply()->set_existing(true);
      reply.mutable_submit_reply()->set_requeued(*requeued);
      return Reply(m, reply);
    }
  }
  NewSweep sweep;
  sweep.name = spec->name;
  sweep.algorithm = spec->algorithm;
  sweep.spec_text = s.spec_yaml();
  sweep.identity = identity;
  sweep.episodes_per_job = jobs->front().params.Int("episodes");
  sweep.created_at = clock_();
  sweep.planned_jobs = spec->JobCount();
  sweep.objectives = spec->AllObjectives();
  std::vector<JobRecord> created;
  auto id = store_.CreateSweep(sweep, *jobs, &created);
  if (!id.ok()) return ReplyError(m, wire::Error::INTERNAL, id.status().message());
  SetPlan(*id, *spec, file, sweep.episodes_per_job);
  jobs_.AddQueued(created);
  spdlog::info("sweep {} '{}': {} jobs queued{}", *id, spec->name, jobs->size(),
               spec->scheduler ? ", scheduler " + SchedulerKindName(spec->scheduler->kind) : "");
  reply.mutable_submit_reply()->set_sweep_id(*id);
  reply.mutable_submit_reply()->set_jobs(spec->JobCount());  // a search's later batches too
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
  if (PlanOf(sweep_id).search) to_propose_.insert(sweep_id);
  spdlog::info("sweep {} resumed: {} cancelled jobs queued again", sweep_id, requeued->size());
  return static_cast<int64_t>(requeued->size());
}

double Coordinator::EtaSeconds(const SweepCounts& c, double steps_per_second) const {
  if (c.queued + c.running + c.paused + c.to_propose == 0 || steps_per_second <= 0) return -1;
  std::vector<JobSteps> costs = jobs_.Costs(c.sweep_id);
  // A search's jobs still to be proposed cost what the others do.
  const int64_t planned = costs.empty() ? 0 : costs.front().planned;
  for (int64_t i = 0; i < c.to_propose; ++i) costs.push_back({planned, 0, 0, 0, NAN});
  const std::optional<double> left = RemainingSteps(costs, jobs_.WholeJobSteps(c.sweep_id));
  return left ? *left / steps_per_second : -1;
}

void Coordinator::OnStatus(const RouterMessage& m, const wire::StatusQuery& q) {
  auto counts = store_.Counts(q.sweep_id());
  if (!counts.ok()) {
    return ReplyQueryError(m, counts.status());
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
      const SweepPlan& plan = PlanOf(c.sweep_id);
      c.program = plan.program;
      c.waiting_for_program = c.queued > 0 && !SomeWorkerHas(plan.program);
      c.replayed = plan.replayed;
    }
    ToWire(c, r->add_sweeps());
  }
  int64_t free_slots = 0;
  for (const auto& [peer, w] : workers_) {
    free_slots += FreeSlots(peer, w);
  }
  r->set_workers(static_cast<int64_t>(workers_.size()));
  r->set_free_slots(free_slots);
  r->set_episodes_per_second(recent_episodes / kRateWindow);
  r->set_dropped_messages(dropped_);
  r->set_store_failures(store_failures_);
  r->set_pending_transitions(static_cast<int64_t>(jobs_.pending()));
  r->set_missed_assignments(missed_assignments_);
  r->set_stalled_jobs(stalled_jobs_);
  for (const auto& [peer, w] : workers_) {
    if (w.missed_assignments == 0 && w.busy_elsewhere == 0) continue;
    wire::WorkerNote* note = r->add_worker_notes();
    note->set_worker(w.name);
    note->set_missed_assignments(w.missed_assignments);
    note->set_busy_elsewhere(w.busy_elsewhere);
    if (r->worker_notes_size() >= 20) break;  // the status of a fleet stays short
  }
  r->set_invalid_claims(invalid_claims_);
  Reply(m, reply);
}

void Coordinator::OnResults(const RouterMessage& m, const wire::ResultsQuery& q) {
  std::vector<std::pair<std::string, std::string>> where;
  for (const wire::ParamFilter& f : q.where()) where.emplace_back(f.key(), f.value());
  std::optional<Objective> ranked_by;
  if (q.has_ranked_by()) {
    ranked_by = FromWire(q.ranked_by());
    if (!ranked_by) return ReplyError(m, wire::Error::BAD_REQUEST, "ranked_by: not an objective");
  }
  auto results = store_.Results(q.sweep_id(), where, ranked_by);
  if (!results.ok()) return ReplyQueryError(m, results.status());
  auto objectives = store_.Objectives(q.sweep_id());
  if (!objectives.ok()) return ReplyQueryError(m, objectives.status());
  wire::Envelope reply;
  for (const JobResult& j : *results) {
    ToWire(j, reply.mutable_results_reply()->add_jobs());
  }
  for (const Objective& o : *objectives) ToWire(o, reply.mutable_results_reply()->add_objectives());
  Reply(m, reply);
}

void Coordinator::OnEpisodes(const RouterMessage& m, const wire::EpisodesQuery& q) {
  constexpr int64_t kMaxPage = 20000;  // about 1.2 MB, well under the frame limit
  const int64_t limit = q.limit() <= 0 ? kMaxPage : std::min<int64_t>(q.limit(), kMaxPage);
  auto rows = store_.EpisodesPage(q.job_id(), q.from_episode(), limit);
  if (!rows.ok()) return ReplyQueryError(m, rows.status());
  wire::Envelope reply;
  wire::EpisodesReply* r = reply.mutable_episodes_reply();
  r->set_job_id(q.job_id());
  for (const EpisodeResult& row : *rows) ToWire(row, r->add_episodes());
  r->set_next_episode(static_cast<int64_t>(rows->size()) < limit ? -1 : rows->back().episode + 1);
  Reply(m, reply);
}

void Coordinator::OnLineage(const RouterMessage& m, const wire::LineageQuery& q) {
  constexpr int64_t kMaxPage = 10000;  // parameters of ~200 bytes each: about 2.5 MB
  if (const Status known = store_.CheckSweep(q.sweep_id()); !known.ok()) {
    return ReplyQueryError(m, known);
  }
  if (q.offset() < 0) return ReplyError(m, wire::Error::BAD_REQUEST, "a negative offset");
  const int64_t limit = q.limit() <= 0 ? kMaxPage : std::min<int64_t>(q.limit(), kMaxPage);
  auto steps = store_.Lineage(q.sweep_id(), q.offset(), limit);
  if (!steps.ok()) return ReplyQueryError(m, steps.status());
  wire::Envelope reply;
  wire::LineageReply* r = reply.mutable_lineage_reply();
  r->set_sweep_id(q.sweep_id());
  for (const LineageStep& s : *steps) ToWire(s, r->add_steps());
  r->set_next_offset(static_cast<int64_t>(steps->size()) < limit
                         ? -1
                         : q.offset() + static_cast<int64_t>(steps->size()));
  Reply(m, reply);
}

void Coordinator::OnCancel(const RouterMessage& m, const wire::CancelSweep& c) {
  if (const Status known = store_.CheckSweep(c.sweep_id()); !known.ok()) {
    return ReplyQueryError(m, known);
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

void Coordinator::OnHeartbeat(const RouterMessage& m, const wire::Heartbeat& h) {
  auto [it, fresh] = workers_.try_emplace(m.peer);
  WorkerInfo& w = it->second;
  w.name = ReadableName(h.worker().empty() ? m.peer : h.worker());
  w.slots = std::clamp(h.slots(), 0, 4096);
  w.last_seen = clock_();
  // The programs it has: names a sweep could give (others could never match), at most 64.
  w.programs.clear();
  for (int i = 0; i < std::min(h.programs_size(), 64); ++i) {
    if (CheckProgramName(h.programs(i)).ok()) w.programs.insert(h.programs(i));
  }
  if (fresh) {
    std::string programs;
    for (const std::string& p : w.programs) programs += (programs.empty() ? "" : ", ") + p;
    spdlog::info("worker {} joined with {} slots{}", w.name, w.slots,
                 programs.empty() ? "" : " and programs " + programs);
  }
  Reconcile(m.peer, w, h);
}

void Coordinator::Reconcile(const std::string& peer, WorkerInfo& w, const wire::Heartbeat& h) {
  const double now = w.last_seen;
  std::set<std::pair<int64_t, int>> listed;
  int ours = 0;
  for (int i = 0; i < std::min(h.running_size(), kMaxListedJobs); ++i) {
    const wire::RunningJob& r = h.running(i);
    if (!listed.emplace(r.job_id(), r.attempt()).second) continue;
    // After a restart: take back what this worker still runs, if it runs the attempt we
    // recorded.
    if (jobs_.Adopt(r.job_id(), r.attempt(), peer, w.name, now)) {
      spdlog::info("job {} taken back by worker {}", r.job_id(), w.name);
    }
    const Job* job = jobs_.Find(r.job_id());
    if (job == nullptr) continue;
    if (jobs_.RunsOn(r.job_id(), peer, r.attempt())) {
      if (job->state == JobState::kRunning) ++ours;
    } else if (job->peer != peer && job->state != JobState::kQueued) {
      // An attempt we gave up on (we thought the worker lost, or took the job back): its
      // results would be refused, so it only holds a slot.
      TellToStop(peer, r.job_id());
    }
  }
  w.busy_elsewhere = std::clamp(h.busy() - ours, 0, w.slots);
  if (ours > 0) w.misses_in_a_row = 0;
  // A worker's liveness after its start, and a span of heartbeats of a second or more: a
  // process starved of CPU for a moment (fast heartbeats on a loaded machine) is not taken for
  // one that lost its job.
  const double grace = std::max(2.0, options_.heartbeat_interval * options_.liveness);
  const double span = std::max(1.0, options_.heartbeat_interval);
  for (const int64_t id : jobs_.RunningOn(peer)) {
    const int attempt = jobs_.Find(id)->attempt;
    switch (jobs_.Unlisted(id, listed.count({id, attempt}) > 0, now, grace, span)) {
      case JobTable::Listing::kHeld:
        break;
      case JobTable::Listing::kUnstarted:
        ++w.missed_assignments;
        ++missed_assignments_;
        spdlog::warn(
            "job {}: worker {} never listed it ({} such in all); queued again, no "
            "attempt spent",
            id, w.name, w.missed_assignments);
        // Held back from new jobs for the grace, doubling with each miss in a row: the job
        // goes to a worker that shows what it holds meanwhile.
        w.held_back_until =
            now + std::min(60.0, grace * std::pow(2.0, std::min(w.misses_in_a_row, 6)));
        if (++w.misses_in_a_row >= options_.flap_failures && !w.flapping) {
          w.flapping = true;
          spdlog::warn("worker {}: {} assignments in a row never listed; sending it no more work",
                       w.name, w.misses_in_a_row);
        }
        break;
      case JobTable::Listing::kDropped:
        spdlog::warn("job {}: worker {} no longer lists it; retried", id, w.name);
        break;
    }
  }
}

int Coordinator::FreeSlots(const std::string& peer, const WorkerInfo& w) const {
  return std::max(0, w.slots - static_cast<int>(jobs_.JobsOn(peer)) - w.busy_elsewhere);
}

bool Coordinator::AgainstTheWorker(const wire::JobFinished& f, const Job& job, WorkerInfo* worker) {
  switch (f.fault()) {
    case wire::JobFinished::FAULT_WORKER:
      return true;
    case wire::JobFinished::FAULT_JOB:
    case wire::JobFinished::FAULT_CONTRACT:
      return false;  // the job's and its sweep's, whatever this worker is
    default:
      break;
  }
  // A worker that does not say: a user's program failing is its job's fault, unless the worker
  // cannot run it at all: the same failure before any episode, job after job.
  const bool same_start_failure = f.episodes() == 0 && f.error() == worker->last_start_failure;
  worker->last_start_failure = f.episodes() == 0 ? f.error() : "";
  if (job.def.algorithm == kProgramAlgorithm && !same_start_failure) {
    worker->failures_in_a_row = f.episodes() == 0 ? 1 : 0;
    return false;
  }
  return true;
}

void Coordinator::OnFinished(const RouterMessage& m, const wire::JobFinished& f) {
  const Job* job = jobs_.Find(f.job_id());
  // Acknowledged, so the worker stops resending it, once handled or found stale; except for a
  // job waiting to be taken back after a restart: its worker must send it again then.
  if (job == nullptr || !job->leased()) {
    finished_acks_.push_back({{m.peer, m.role, m.req_style, {}, true}, f.job_id(), f.seq()});
  }
  if (!jobs_.RunsOn(f.job_id(), m.peer, f.attempt()) || job->state != JobState::kRunning) {
    ++dropped_;
    return;
  }
  // Paused means at one of its rungs.
  int rung = 0;
  if (f.ok() && f.paused() && !f.stopped()) {
    const Scheduler* scheduler = SchedulerOf(job->def.sweep_id);
    rung = scheduler != nullptr ? scheduler->RungOf(job->def.params_json, f.episodes()) : 0;
    if (rung == 0) {
      return RejectClaim(
          m, f.job_id(),
          Status::InvalidArgument(fmt::format(
              "claims it paused after {} episodes; that is none of its rungs", f.episodes())));
    }
  }
  // Done means all its episodes, or fewer when it was told to stop.
  if (f.ok() && !f.stopped() && rung == 0 && f.episodes() != job->def.episodes) {
    return RejectClaim(
        m, f.job_id(),
        Status::InvalidArgument(fmt::format("claims it finished after {} episodes; the job has {}",
                                            f.episodes(), job->def.episodes)));
  }
  if (f.ok() && f.stopped() && !job->cancel_requested) {
    return RejectClaim(m, f.job_id(),
                       Status::InvalidArgument("claims it was stopped; nobody stopped it"));
  }
  if (f.ok() && !f.model().empty() && options_.check_model) {
    if (const Status s = options_.check_model(job->def.algorithm, f.model()); !s.ok()) {
      return RejectClaim(m, f.job_id(),
                         Status::InvalidArgument("sent a model that " + s.message()));
    }
  }
  // A running job's worker is always registered: losing a worker takes its jobs back.
  WorkerInfo& worker = workers_.at(m.peer);
  if (f.ok()) {
    worker.failures_in_a_row = 0;
  } else {
    spdlog::warn("job {} failed on {}: {}", f.job_id(), worker.name, f.error());
    if (AgainstTheWorker(f, *job, &worker) &&
        ++worker.failures_in_a_row >= options_.flap_failures && !worker.flapping) {
      worker.flapping = true;
      spdlog::warn("worker {}: {} jobs in a row failed; sending it no more work", worker.name,
                   worker.failures_in_a_row);
    }
    // A breach of the protocol is the program's, the same on every attempt: no retry.
    if (f.fault() == wire::JobFinished::FAULT_CONTRACT) {
      return jobs_.Failed(f.job_id(),
                          f.error() +
                              " (not retried: a program breaks its protocol "
                              "the same way on every attempt)",
                          /*may_retry=*/false);
    }
    return jobs_.Failed(f.job_id(), f.error());
  }
  const ModelsRule& models = PlanOf(job->def.sweep_id).models;
  std::string model;
  if (f.ok() && !f.stopped() && models.keep != ModelsRule::Keep::kNone) {
    model = f.model();
    if (!model.empty() && models.keep == ModelsRule::Keep::kBest) {
      auto& [count, bytes] = models_added_[job->def.sweep_id];
      ++count;
      bytes += static_cast<int64_t>(model.size());
    }
  }
  jobs_.Finished(f.job_id(), f.episodes(), f.stopped(), rung, std::move(model));
}

void Coordinator::OnCheckpoint(const RouterMessage& m, const wire::JobCheckpoint& c) {
  const Job* job = jobs_.Find(c.job_id());
  if (job != nullptr && job->leased()) {
    // Waiting to be taken back after a restart: unacknowledged, its worker sends it again once
    // it has taken the job back. Dropped, a paused job would lose its state at its rung.
    return;
  }
  if (!jobs_.RunsOn(c.job_id(), m.peer, c.attempt())) {
    ++dropped_;
  } else if (c.episodes() <= 0 || c.episodes() >= job->def.episodes) {
    return RejectClaim(m, c.job_id(),
                       Status::InvalidArgument(fmt::format("a checkpoint after {} episodes of {}",
                                                           c.episodes(), job->def.episodes)));
  } else if (c.episodes() > job->episodes_stored) {
    return;  // its episodes are not all stored yet (the store failed): wait for the resend
  } else if (const Status s = store_.PutCheckpoint(c.job_id(), c.episodes(), c.data(), clock_());
             !s.ok()) {
    spdlog::warn("job {}: keeping a checkpoint failed ({}); the worker sends it again", c.job_id(),
                 s.message());
    return;
  }
  if (jobs_.RunsOn(c.job_id(), m.peer, c.attempt())) jobs_.Heard(c.job_id(), clock_());
  Acknowledge(m, c.job_id(), c.seq());
}

void Coordinator::OnGoodbye(const RouterMessage& m, const wire::Goodbye&) {
  const auto it = workers_.find(m.peer);
  if (it == workers_.end()) return;  // never registered, or already given up on
  const int64_t held = static_cast<int64_t>(jobs_.JobsOn(m.peer));
  const int64_t queued = jobs_.GiveBack(m.peer);
  spdlog::info("worker {} left; the {} it was running queued again at once{}", it->second.name,
               Plural(queued, "job"),
               held > queued ? fmt::format(" ({} more retried)", held - queued) : "");
  workers_.erase(it);
}

void Coordinator::CheckLiveness() {
  const double now = clock_();
  for (const int64_t id : jobs_.ExpireLeases(now)) {
    spdlog::info("job {}: no worker took it back; queued again", id);
  }
  const double deadline = options_.heartbeat_interval * options_.liveness;
  if (last_liveness_check_ > 0 && now - last_liveness_check_ > deadline / 2) {
    // We were not listening (a slow round: a busy database, a stopped process): silence from
    // the workers meanwhile is ours, not theirs.
    for (auto& [peer, w] : workers_) w.last_seen = now;
    jobs_.ExcuseSilence(now);
  }
  last_liveness_check_ = now;
  for (const JobTable::Stall& stall :
       jobs_.TakeStalled(now, options_.stall_seconds, kStallFactor)) {
    ++stalled_jobs_;
    spdlog::warn("job {}: {}; retried", stall.job_id, stall.reason);
    TellToStop(stall.peer, stall.job_id);
  }
  for (auto it = workers_.begin(); it != workers_.end();) {
    if (now - it->second.last_seen <= deadline) {
      ++it;
      continue;
    }
    spdlog::warn("worker {} missed {} heartbeats; requeueing its {} jobs", it->second.name,
                 options_.liveness, jobs_.JobsOn(it->first));
    jobs_.LoseWorker(it->first, "worker lost");
    it = workers_.erase(it);
  }
  if (now - last_heartbeat_sent_ >= options_.heartbeat_interval) {
    last_heartbeat_sent_ = now;
    wire::Envelope hb;
    hb.mutable_heartbeat();
    const std::string frame = EncodeEnvelope(hb);
    for (const auto& [peer, w] : workers_) socket_.Send(peer, false, frame);
  }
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

StatusOr<std::vector<ConfigScore>> ScoreSearch(ResultsReader& store,
                                               const std::vector<SweepJob>& jobs,
                                               const SweepSpec& spec, size_t position) {
  const Objective objective = spec.AllObjectives().at(position);
  std::vector<JobResult> results;
  for (const SweepJob& j : jobs) {
    JobResult r;
    r.job_id = j.id;
    r.params_json = j.params_json;
    r.status = j.status;
    r.episodes = j.episodes;
    if (j.episodes > 0 && HasResult(j.status)) {
      auto value = store.ObjectiveValue(j.id, j.episodes, objective, objective.window);
      if (!value.ok()) return value.status();
      r.scores = {value->value_or(NAN)};
    }
    results.push_back(std::move(r));
  }
  return ScoreConfigurations(results, objective);
}

StatusOr<std::vector<TpeTrial>> Coordinator::SearchHistory(const std::vector<SweepJob>& jobs,
                                                            const SweepSpec& spec) {
  // Each objective's configurations, all in the order tried.
  const std::vector<Objective> objectives = spec.AllObjectives();
  std::vector<std::vector<ConfigScore>> by_objective;
  for (size_t k = 0; k < objectives.size(); ++k) {
    auto scores = ScoreSearch(store_, jobs, spec, k);
    if (!scores.ok()) return scores.status();
    by_objective.push_back(*std::move(scores));
  }
  auto found = SpecParams(spec, algorithms_);
  if (!found.ok()) return found.status();
  const std::vector<ParamSpec>& params = **found;
  std::vector<TpeTrial> history;
  for (size_t i = 0; i < by_objective[0].size(); ++i) {
    const ConfigScore& c = by_objective[0][i];
    if (c.seeds == 0) continue;
    auto set = ParamSetFromJson(spec.algorithm, params, c.params_json);
    if (!set.ok()) continue;
    TpeTrial trial;
    for (const SweepSpec::Distribution& d : spec.distributions) {
      trial.values.push_back(set->values().at(d.name));
    }
    trial.score = objectives[0].Oriented(c.score);  // the searches take higher as better
    if (objectives.size() > 1) {
      for (size_t k = 0; k < objectives.size(); ++k) {
        trial.objectives.push_back(objectives[k].Oriented(by_objective[k][i].score));
      }
    }
    history.push_back(std::move(trial));
  }
  return history;
}

void Coordinator::ProposeBatches() {
  for (auto it = to_propose_.begin(); it != to_propose_.end();) {
    const int64_t sweep_id = *it;
    const SweepPlan& plan = PlanOf(sweep_id);
    auto stored = store_.SweepJobs(sweep_id);
    auto sweep = store_.GetSweep(sweep_id);
    if (!stored.ok() || !sweep.ok()) {
      ++it;  // the store is busy: next round
      continue;
    }
    it = to_propose_.erase(it);
    if (!plan.search || sweep->status != SweepStatus::kActive) continue;
    const SweepSpec& spec = *plan.search;
    // Every batch is proposed from the scores of all before it: once every job has ended.
    const bool ended = std::all_of(stored->begin(), stored->end(),
                                   [](const SweepJob& j) { return IsFinal(j.status); });
    const int64_t seeds = static_cast<int64_t>(spec.seeds.size());
    const int64_t configs = static_cast<int64_t>(stored->size()) / seeds;
    if (!ended || configs >= spec.count) continue;
    auto history = SearchHistory(*stored, spec);
    if (!history.ok()) {
      to_propose_.insert(sweep_id);
      break;
    }
    const std::vector<TpeTrial>& scored_history = *history;
    const int64_t batch = configs / spec.tpe_batch;
    auto jobs =
        ExpandTpeBatch(spec, plan.file, algorithms_, scored_history, batch, options_.check_job);
    if (!jobs.ok()) {
      // A proposal this coordinator cannot run (past a job's memory limit): the search ends.
      spdlog::error("sweep {}: batch {} cannot be proposed ({}); the search ends here", sweep_id,
                    batch + 1, jobs.status().message());
      int64_t ignored = 0;
      jobs_.CancelSweep(sweep_id, &ignored);
      continue;
    }
    std::vector<JobRecord> created;
    if (const Status s = store_.AddJobs(sweep_id, *jobs, &created); !s.ok()) {
      spdlog::warn("sweep {}: storing batch {} failed ({}); trying again", sweep_id, batch + 1,
                   s.message());
      to_propose_.insert(sweep_id);
      break;
    }
    jobs_.AddQueued(created);
    spdlog::info("sweep {}: TPE batch {} of {} proposed from {} scored configurations", sweep_id,
                 batch + 1, TpeBatchCount(spec), scored_history.size());
  }
}

StatusOr<std::optional<double>> Coordinator::Metric(const Scheduler& scheduler, int64_t job_id,
                                                    int64_t episode, size_t k) {
  const auto key = std::make_tuple(job_id, episode, k);
  if (const auto it = metrics_.find(key); it != metrics_.end()) return it->second;
  const Objective& objective = scheduler.objective(k);
  auto value = store_.ObjectiveValue(job_id, episode, objective, scheduler.spec().window);
  if (!value.ok()) {
    spdlog::warn("job {}: reading its metric failed ({})", job_id, value.status().message());
    return value.status();  // not cached: read again at the next decision
  }
  // The episodes before a rung never change once stored: the value holds for good. Higher is
  // better for the schedulers and PBT alike.
  const std::optional<double> oriented =
      *value ? std::optional<double>(objective.Oriented(**value)) : std::nullopt;
  metrics_[key] = oriented;
  return oriented;
}

void Coordinator::PruneModels() {
  // Ranking reads every job of the sweep: once per this many models (or bytes of them: A2C's
  // default critic makes a model of 655 KB), and once it is idle.
  constexpr int64_t kPruneEvery = 1000;
  constexpr int64_t kPruneEveryBytes = int64_t{256} << 20;
  for (auto it = models_added_.begin(); it != models_added_.end();) {
    const int64_t sweep_id = it->first;
    const auto [added, bytes] = it->second;
    if (added < kPruneEvery && bytes < kPruneEveryBytes && jobs_.JobsIn(sweep_id) > 0) {
      ++it;
      continue;
    }
    auto results = EndedScores(sweep_id);
    auto kept = store_.ModelSizes(sweep_id);
    if (!results.ok() || !kept.ok()) {
      ++it;  // the store is busy: next round
      continue;
    }
    const SweepPlan& plan = PlanOf(sweep_id);
    const std::vector<int64_t> rejected = ModelsToDrop(*results, plan.models, plan.objective);
    std::vector<int64_t> drop;
    for (const auto& [job_id, bytes] : *kept) {
      if (std::binary_search(rejected.begin(), rejected.end(), job_id)) drop.push_back(job_id);
    }
    if (const Status s = store_.DropModels(drop); !s.ok()) {
      spdlog::warn("sweep {}: dropping {} models failed ({}); trying again", sweep_id, drop.size(),
                   s.message());
      ++it;
      continue;
    }
    if (!drop.empty()) {
      spdlog::info("sweep {}: {} models kept, {} dropped by its models rule", sweep_id,
                   kept->size() - drop.size(), drop.size());
    }
    // A sweep with jobs still running is looked at again once they have ended.
    if (jobs_.JobsIn(sweep_id) > 0) {
      (it++)->second = {0, 0};
    } else {
      ended_scores_.erase(sweep_id);
      it = models_added_.erase(it);
    }
  }
}

StatusOr<std::vector<JobResult>> Coordinator::EndedScores(int64_t sweep_id) {
  auto jobs = store_.SweepJobs(sweep_id);
  if (!jobs.ok()) return jobs.status();
  std::map<int64_t, std::vector<double>>& known = ended_scores_[sweep_id];
  std::vector<JobResult> out;
  out.reserve(jobs->size());
  for (const SweepJob& j : *jobs) {
    JobResult r;
    r.job_id = j.id;
    r.params_json = j.params_json;
    r.status = j.status;
    r.episodes = j.episodes;
    if (IsFinal(j.status) && j.episodes > 0) {
      auto at = known.find(j.id);
      if (at == known.end()) {
        auto scores = store_.FinalScores(j.id, {PlanOf(sweep_id).objective});
        if (!scores.ok()) return scores.status();
        at = known.emplace(j.id, *scores).first;
      }
      r.scores = at->second;
    }
    out.push_back(std::move(r));
  }
  return out;
}

void Coordinator::Schedule() {
  for (const int64_t sweep : jobs_.TakeTouchedSweeps()) {
    if (PlanOf(sweep).search) to_propose_.insert(sweep);
    // A sweep without a scheduler has nothing to decide (and costs no query), unless jobs were
    // paused by one whose file no longer parses: those run to the end.
    if (SchedulerOf(sweep) != nullptr) {
      to_schedule_.insert(sweep);
    } else {
      for (const int64_t id : jobs_.PausedIn(sweep)) jobs_.Promote(id);
    }
  }
  // Deciding reads every job of the sweep: in a sweep of many jobs, at most schedule_share of
  // the coordinator's time goes to it (a tenth: a decision waits ten times the last one's cost).
  const double started = clock_();
  if (started < next_schedule_) return;
  for (auto it = to_schedule_.begin(); it != to_schedule_.end();) {
    const int64_t sweep_id = *it;
    const Scheduler* scheduler = SchedulerOf(sweep_id);
    auto stored = store_.SweepJobs(sweep_id);
    if (!stored.ok()) {
      spdlog::warn("sweep {}: reading its jobs failed ({}); deciding later", sweep_id,
                   stored.status().message());
      ++it;
      continue;
    }
    it = to_schedule_.erase(it);
    if (std::all_of(stored->begin(), stored->end(),
                    [](const SweepJob& j) { return IsFinal(j.status); })) {
      // The sweep is over: its metrics and (asynchronous PBT) held states are needed no more.
      for (const SweepJob& j : *stored) {
        metrics_.erase(metrics_.lower_bound({j.id, INT64_MIN, 0}),
                       metrics_.lower_bound({j.id + 1, INT64_MIN, 0}));
      }
      if (const Pbt* pbt = PlanOf(sweep_id).pbt.get(); pbt != nullptr && !pbt->spec().synchronous) {
        if (const Status s = store_.DropHeldPbtStates(sweep_id); !s.ok()) {
          spdlog::warn("sweep {}: dropping its held PBT states failed ({})", sweep_id, s.message());
        }
      }
      continue;
    }
    const Pbt* pbt = PlanOf(sweep_id).pbt.get();
    const bool decided = pbt != nullptr ? DecidePbt(sweep_id, *pbt, *stored)
                                        : DecideRungs(sweep_id, *scheduler, *stored);
    if (!decided) {  // a decision on a value that could not be read waits
      to_schedule_.insert(sweep_id);
      break;
    }
  }
  ThrottleSchedule(started, clock_());
}

bool Coordinator::DecideRungs(int64_t sweep_id, const Scheduler& scheduler,
                              const std::vector<SweepJob>& jobs) {
  std::vector<Scheduler::Member> members;
  members.reserve(jobs.size());
  for (const SweepJob& j : jobs) {
    Scheduler::Member m;
    m.job_id = j.id;
    m.index = j.index;
    m.params_json = j.params_json;
    m.episodes = j.episodes;
    m.status = j.status;
    members.push_back(std::move(m));
  }
  bool unreadable = false;
  const auto decisions = scheduler.Decide(
      members, Scheduler::ObjectivesFn([&](int64_t job, int64_t episode, size_t k) {
        auto v = Metric(scheduler, job, episode, k);
        if (!v.ok()) unreadable = true;
        return v.ok() ? *v : std::nullopt;
      }));
  if (unreadable) return false;
  int promoted = 0, stopped = 0;
  for (const Scheduler::Decision& d : decisions) {
    if (d.promote) {
      promoted += jobs_.Promote(d.job_id);
    } else if (jobs_.Stop(d.job_id, d.rung, d.reason)) {
      ++stopped;
      spdlog::debug("job {} stopped: {}", d.job_id, d.reason);
    }
  }
  if (promoted + stopped > 0) {
    spdlog::info(
        "sweep {}: {} jobs go on, {} stopped by its {} scheduler (their reasons in jobs.reason)",
        sweep_id, promoted, stopped, SchedulerKindName(scheduler.spec().kind));
  }
  return true;
}

bool Coordinator::RegainStates(const Pbt& pbt, const std::vector<Pbt::Job>& members,
                               const std::map<int64_t, int64_t>& reached) {
  bool any = false;
  for (const Pbt::Job& m : members) {
    if (m.status != JobStatus::kPaused || m.state_episodes == m.episodes) continue;
    const auto decided = reached.find(m.job_id);
    if (decided != reached.end() && decided->second >= m.episodes / pbt.spec().interval) continue;
    if (!regained_.insert({m.job_id, m.episodes}).second) continue;  // once: it may keep none
    spdlog::info(
        "job {}: paused at episode {} without its state there; runs again from {} to "
        "pause there with it",
        m.job_id, m.episodes,
        m.state_episodes > 0 ? "its state after episode " + std::to_string(m.state_episodes)
                             : std::string("episode 0"));
    any = jobs_.Promote(m.job_id, /*past_rung=*/false) || any;
  }
  return any;
}

bool Coordinator::DecidePbt(int64_t sweep_id, const Pbt& pbt, const std::vector<SweepJob>& jobs) {
  // Nothing to decide while a job still runs (or waits to), when every member waits for the
  // others; as one arrives, while none waits: the store is read only then.
  const auto waits = [](const SweepJob& j) { return j.status == JobStatus::kPaused; };
  if (pbt.spec().synchronous
          ? std::any_of(jobs.begin(), jobs.end(),
                        [&](const SweepJob& j) { return !IsFinal(j.status) && !waits(j); })
          : std::none_of(jobs.begin(), jobs.end(), waits)) {
    return true;
  }
  auto states = store_.CheckpointEpisodes(sweep_id);
  auto reached = store_.LineageReached(sweep_id);
  using ByJob = std::map<int64_t, std::vector<int64_t>>;
  auto held = pbt.spec().synchronous ? ByJob() : store_.HeldPbtStates(sweep_id);
  auto took = pbt.spec().synchronous ? ByJob() : store_.PbtTakes(sweep_id);
  if (!states.ok() || !reached.ok() || !held.ok() || !took.ok()) {
    const Status& s = !states.ok()    ? states.status()
                      : !reached.ok() ? reached.status()
                      : !held.ok()    ? held.status()
                                      : took.status();
    spdlog::warn("sweep {}: reading its checkpoints and lineage failed ({}); deciding later",
                 sweep_id, s.message());
    return false;
  }
  std::vector<Pbt::Job> members;
  members.reserve(jobs.size());
  for (const SweepJob& j : jobs) {
    const auto state = states->find(j.id);
    const auto of = [&](const ByJob& by) {
      const auto it = by.find(j.id);
      return it != by.end() ? it->second : std::vector<int64_t>();
    };
    members.push_back({j.id, j.index, j.params_json, j.status, j.episodes,
                       state != states->end() ? state->second : -1, of(*held), of(*took)});
  }
  if (RegainStates(pbt, members, *reached)) return true;
  const Scheduler& rungs = *SchedulerOf(sweep_id);
  bool unreadable = false;
  auto decision = pbt.Decide(sweep_id, members, *reached, [&](int64_t job, int64_t episode) {
    auto v = Metric(rungs, job, episode);
    if (!v.ok()) unreadable = true;
    return v.ok() ? *v : std::nullopt;
  });
  if (unreadable) return false;
  if (!decision.ok()) {
    spdlog::error("sweep {}: its PBT generation cannot be decided: {}", sweep_id,
                  decision.status().message());
    return true;
  }
  if (!decision->has_value()) return true;
  const Pbt::Decision& d = **decision;
  if (!d.steps.empty()) {
    std::optional<Store::HeldStates> hold;
    if (!pbt.spec().synchronous) hold = Store::HeldStates{sweep_id, d.drop_held_before};
    if (const Status s = store_.PutPbtGeneration(d.steps, clock_(), hold); !s.ok()) {
      spdlog::warn("sweep {}: storing PBT generation {} failed ({}); deciding again", sweep_id,
                   d.generation, s.message());
      return false;
    }
    if (pbt.spec().synchronous) {
      spdlog::info("sweep {}: PBT generation {} of {}: {} members took the state of better ones",
                   sweep_id, d.generation, pbt.Generations(), d.exploited);
    } else {
      spdlog::debug("sweep {}: PBT, up to generation {} of {}: {} members took better ones' state",
                    sweep_id, d.generation, pbt.Generations(), d.exploited);
    }
  }
  for (const LineageStep& step : d.steps) {
    if (step.exploited()) jobs_.Redefine(step.job_id, step.params_json);
  }
  for (const int64_t id : d.resume) jobs_.Promote(id);
  return true;
}

void Coordinator::AddParamChanges(const Job& job, const SweepPlan& plan, wire::JobAssignment* a) {
  if (plan.schedules.empty()) return;
  const auto algo = algorithms_.find(job.def.algorithm);
  if (algo == algorithms_.end()) return;
  auto base = ParamSetFromJson(job.def.algorithm, algo->second, job.def.params_json);
  if (!base.ok()) return;  // the worker refuses the job with its own reading of them
  for (const auto& [episode, params] : ScheduledChanges(*base, plan.schedules)) {
    wire::ParamChange* c = a->add_changes();
    c->set_episode(episode);
    c->set_params_json(params.ToJson());
  }
}

void Coordinator::ThrottleSchedule(double started, double now) {
  const double took = now - started;
  next_schedule_ = took > 0.001 && options_.schedule_share > 0
                       ? now + took / options_.schedule_share
                       : 0.0;
}

void Coordinator::Dispatch() {
  const size_t queued = jobs_.queued();
  if (queued == 0) return;
  // Free slots round-robin over the workers, so a sweep spreads over all of them.
  // Workers that lost none of our assignments first.
  std::vector<std::pair<std::string, std::string>> slots;
  std::vector<std::pair<std::string, int>> free;
  const double now = clock_();
  for (const auto& [peer, w] : workers_) {
    if (!w.flapping && now >= w.held_back_until) free.emplace_back(peer, FreeSlots(peer, w));
  }
  std::stable_sort(free.begin(), free.end(), [this](const auto& a, const auto& b) {
    return workers_.at(a.first).missed_assignments < workers_.at(b.first).missed_assignments;
  });
  for (bool more = true; more;) {
    more = false;
    for (auto& [peer, n] : free) {
      // Enough for every queued job, and one of each worker so a retry can avoid its last one.
      if (n <= 0 || slots.size() >= queued + workers_.size()) continue;
      slots.emplace_back(peer, workers_.at(peer).name);
      more = --n > 0 || more;
    }
  }
  if (slots.empty()) return;
  // A job of a user's program goes only to a worker that declared the program.
  const JobTable::Fits fits = [this](const Job& job, const std::string& peer) {
    if (job.def.algorithm != kProgramAlgorithm) return true;
    return workers_.at(peer).programs.count(PlanOf(job.def.sweep_id).program) > 0;
  };
  auto started = jobs_.Start(slots, clock_(), fits);
  if (!started.ok()) {
    spdlog::warn("starting jobs failed ({}); they stay queued", started.status().message());
    return;
  }
  for (const Assignment& a : *started) {
    wire::Envelope e;
    *e.mutable_assignment() = a.message;
    const Job* job = jobs_.Find(a.message.job_id());
    if (job == nullptr) continue;
    const SweepPlan& plan = PlanOf(job->def.sweep_id);
    if (plan.models.keep == ModelsRule::Keep::kNone) e.mutable_assignment()->set_skip_model(true);
    if (job->def.algorithm == kProgramAlgorithm) {
      e.mutable_assignment()->set_program(plan.program);
      e.mutable_assignment()->set_timeout_seconds(plan.timeout_seconds);
    }
    AddParamChanges(*job, plan, e.mutable_assignment());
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
        ++plans_[job->def.sweep_id].replayed;
        spdlog::info(
            "job {}: no checkpoint to resume from; runs again from episode 0, and its "
            "{} stored episodes must come again, equal",
            job->def.id, job->episodes_stored);
      }
    }
    // It pauses at its first rung after where it starts, not after what is stored: a rung it
    // passed before a crash lost its pause there (and its state) is reached again, and decided
    // with it, as it would have been without the crash. A rung it was promoted from is behind it.
    if (const Scheduler* s = SchedulerOf(job->def.sweep_id); s != nullptr) {
      e.mutable_assignment()->set_pause_after(
          s->NextPause(job->def.params_json, std::max(resume_at, job->promoted_at)));
    }
    socket_.Send(a.peer, false, EncodeEnvelope(e));
  }
}

Status Coordinator::CheckReplay(const Job& job, const std::vector<EpisodeResult>& rows) {
  if (rows.empty() || rows.front().episode >= job.episodes_stored) return Status::Ok();
  // The stored episodes among the batch's, matched by index: what is stored need not be one run
  // of indices (a batch lost in a coordinator's crash comes again after later ones were stored).
  auto stored = store_.EpisodesPage(job.def.id, rows.front().episode,
                                    static_cast<int64_t>(rows.size()));
  if (!stored.ok()) return Status::Ok();  // unreadable now: the insert keeps what is stored
  size_t at = 0;
  for (const EpisodeResult& was : *stored) {
    while (at < rows.size() && rows[at].episode < was.episode) ++at;
    if (at == rows.size()) break;
    if (rows[at].episode != was.episode) continue;
    if (auto why = EpisodeDifference(was, rows[at])) {
      return Status::InvalidArgument(
          *why + " (came again unlike the one stored): the run is not deterministic for its "
                 "seed, or this machine computes otherwise");
    }
  }
  return Status::Ok();
}

bool Coordinator::SomeWorkerHas(const std::string& program) const {
  for (const auto& [peer, w] : workers_) {
    if (!w.flapping && w.programs.count(program) > 0) return true;
  }
  return false;
}

}  // namespace mcsweep
