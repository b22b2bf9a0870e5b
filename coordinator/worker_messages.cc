// The coordinator's side of the worker protocol: heartbeats (and taking jobs back after a
// restart), episode batches, checkpoints, jobs' ends, goodbyes, liveness, and what a worker's
// false claim costs it. The rest of the Coordinator is in coordinator/coordinator.cc.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include "common/program_params.h"
#include "common/text.h"
#include "common/wire_records.h"
#include "coordinator/coordinator.h"

namespace mcsweep {
namespace {

// The most jobs of a heartbeat's list that are read: a worker holds at most its 4,096 slots' jobs
// and those whose end is not acknowledged yet; a frame of a million entries would otherwise cost
// every round it arrives in.
constexpr int kMaxListedJobs = 16384;

}  // namespace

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
  WorkerInfo& w = fleet_.At(m.peer);
  spdlog::warn("worker {}: job {}: {}; dropped, and the attempt failed", w.name, job_id,
               why.message());
  fleet_.CountAgainst(w, ++w.invalid_claims, "false claims");
  jobs_.Fail(job_id, "invalid results from worker " + w.name + ": " + why.message());
  TellToStop(m.peer, job_id);
}

void Coordinator::StoreBatches(const std::vector<Message>& batches) {
  std::vector<std::pair<int64_t, std::vector<EpisodeResult>>> accepted;  // (job, rows)
  for (const auto& [m, e] : batches) {
    const wire::EpisodeBatch& b = e->batch();
    fleet_.Seen(m.peer, clock_());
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
    if (const Status replay = CheckReplay(store_, job.def.id, job.episodes_stored, rows);
        !replay.ok()) {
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
    const Job* job = jobs_.Find(e->batch().job_id());
    if (job != nullptr && job->leased()) continue;
    Acknowledge(m, e->batch().job_id(), e->batch().batch_seq());
  }
}

void Coordinator::StoreDevices(int64_t job_id, const std::string& peer,
                               const wire::JobResources& held) {
  // Once, when what it holds changes: where it runs, for results and the dashboard.
  if (!jobs_.SetHeld(job_id, peer, held)) return;
  const wire::JobResources& kept = jobs_.Find(job_id)->held;
  const std::string devices = HeldText({kept.cpu_ids().begin(), kept.cpu_ids().end()},
                                       {kept.gpu_ids().begin(), kept.gpu_ids().end()});
  if (devices.empty()) return;
  if (const Status s = store_.SetDevices(job_id, devices); !s.ok()) {
    spdlog::warn("job {}: cannot store where it runs ({})", job_id, s.message());
  }
}

void Coordinator::OnHeartbeat(const RouterMessage& m, const wire::Heartbeat& h) {
  const size_t known = fleet_.size();
  Reconcile(m.peer, fleet_.Heard(m.peer, h, clock_()), h);
  if (fleet_.size() > known) {
    pace_.Update(fleet_.size(), clock_());
    // A worker joining a large fleet learns its period now, not a period later.
    if (pace_.paced()) socket_.Send(m.peer, false, HeartbeatFrame());
  }
}

std::string Coordinator::HeartbeatFrame() const {
  wire::Envelope hb;
  wire::Heartbeat* h = hb.mutable_heartbeat();
  if (pace_.paced()) h->set_interval_ms(static_cast<int32_t>(std::ceil(1000 * pace_.asked())));
  return EncodeEnvelope(hb);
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
      if (r.has_resources()) StoreDevices(r.job_id(), peer, r.resources());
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
        fleet_.CountAgainst(w, ++w.misses_in_a_row, "assignments in a row never listed");
        break;
      case JobTable::Listing::kDropped:
        spdlog::warn("job {}: worker {} no longer lists it; retried", id, w.name);
        break;
    }
  }
  fleet_.Touch(peer);  // what it says it is busy with, and what it holds of ours, changed
}

Status Coordinator::CheckFinished(const Job& job, const wire::JobFinished& f, int* rung) {
  // Paused means at one of its rungs.
  if (f.ok() && f.paused() && !f.stopped()) {
    const PausePolicy* pauses = planner_.PausesOf(job.def.sweep_id);
    *rung = pauses != nullptr ? pauses->RungOf(job.def.params_json, f.episodes()) : 0;
    if (*rung == 0) {
      return Status::InvalidArgument(fmt::format(
          "claims it paused after {} episodes; that is none of its rungs", f.episodes()));
    }
  }
  // Done means all its episodes, or fewer when it was told to stop.
  if (f.ok() && !f.stopped() && *rung == 0 && f.episodes() != job.def.episodes) {
    return Status::InvalidArgument(fmt::format(
        "claims it finished after {} episodes; the job has {}", f.episodes(), job.def.episodes));
  }
  if (f.ok() && f.stopped() && !job.cancel_requested) {
    return Status::InvalidArgument("claims it was stopped; nobody stopped it");
  }
  if (f.ok() && !f.model().empty() && options_.check_model) {
    if (const Status s = options_.check_model(job.def.algorithm, f.model()); !s.ok()) {
      return Status::InvalidArgument("sent a model that " + s.message());
    }
  }
  return Status::Ok();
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
  int rung = 0;
  if (const Status claim = CheckFinished(*job, f, &rung); !claim.ok()) {
    return RejectClaim(m, f.job_id(), claim);
  }
  // A running job's worker is always registered: losing a worker takes its jobs back.
  WorkerInfo& worker = *fleet_.Find(m.peer);
  // Where it ran, kept with it (a job shorter than a heartbeat was never listed running).
  if (f.has_resources()) StoreDevices(f.job_id(), m.peer, f.resources());
  if (f.ok()) {
    worker.failures_in_a_row = 0;
  } else {
    if (Fleet::AgainstTheWorker(f, job->def.algorithm, &worker)) {
      fleet_.CountAgainst(worker, ++worker.failures_in_a_row, "jobs in a row failed");
    }
    const int attempt = job->attempt;
    // A breach of the protocol is the program's, the same on every attempt: no retry.
    if (f.fault() == wire::JobFinished::FAULT_CONTRACT) {
      jobs_.Failed(f.job_id(),
                   f.error() +
                       " (not retried: a program breaks its protocol "
                       "the same way on every attempt)",
                   /*may_retry=*/false);
    } else {
      jobs_.Failed(f.job_id(), f.error());
    }
    // Said once, here, with what follows from it.
    const Job* after = jobs_.Find(f.job_id());
    const bool again = after != nullptr && after->state == JobState::kQueued;
    const JobState now = after != nullptr ? after->state : JobState::kFailed;
    spdlog::warn("job {} failed on {} (attempt {}): {}; {}", f.job_id(), worker.name, attempt,
                 f.error(),
                 again ? std::string("queued again")
                       : "it is " + std::string(JobStatusName(StoredStatus(now))));
    return;
  }
  const ModelsRule& models = planner_.PlanOf(job->def.sweep_id).models;
  std::string model;
  if (f.ok() && !f.stopped() && models.keep != ModelsRule::Keep::kNone) {
    model = f.model();
    if (!model.empty()) {
      planner_.ModelStored(job->def.sweep_id, static_cast<int64_t>(model.size()));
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
  const WorkerInfo* w = fleet_.Find(m.peer);
  if (w == nullptr) return;  // never registered, or already given up on
  const int64_t held = static_cast<int64_t>(jobs_.JobsOn(m.peer));
  const int64_t queued = jobs_.GiveBack(m.peer);
  spdlog::info("worker {} left; the {} it was running queued again at once{}", w->name,
               Plural(queued, "job"),
               held > queued ? fmt::format(" ({} more retried)", held - queued) : "");
  fleet_.Forget(m.peer);
}

void Coordinator::CheckLiveness() {
  const double now = clock_();
  for (const int64_t id : jobs_.ExpireLeases(now)) {
    spdlog::info("job {}: no worker took it back; queued again", id);
  }
  const double round_deadline = options_.heartbeat_interval * options_.liveness;
  if (last_liveness_check_ > 0 && now - last_liveness_check_ > round_deadline / 2) {
    // We were not listening (a slow round: a busy database, a stopped process): silence from
    // the workers meanwhile is ours, not theirs.
    fleet_.ExcuseSilence(now);
    jobs_.ExcuseSilence(now);
  }
  last_liveness_check_ = now;
  for (const JobTable::Stall& stall :
       jobs_.TakeStalled(now, options_.stall_seconds, kStallFactor)) {
    ++stalled_jobs_;
    spdlog::warn("job {}: {}; retried", stall.job_id, stall.reason);
    TellToStop(stall.peer, stall.job_id);
  }
  pace_.Update(fleet_.size(), now);
  for (const auto& [peer, name] : fleet_.TakeSilent(now, pace_.judged(now) * options_.liveness)) {
    spdlog::warn("worker {} missed {} heartbeats; requeueing its {} jobs", name, options_.liveness,
                 jobs_.JobsOn(peer));
    jobs_.LoseWorker(peer, "worker lost");
  }
  if (now - last_heartbeat_sent_ >= pace_.asked()) {
    last_heartbeat_sent_ = now;
    const std::string frame = HeartbeatFrame();
    for (const auto& [peer, w] : fleet_.workers()) socket_.Send(peer, false, frame);
  }
}

}  // namespace mcsweep
