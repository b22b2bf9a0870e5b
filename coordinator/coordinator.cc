#include "coordinator/coordinator.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

namespace mcsweep {
namespace {

// At most this many messages are taken per round, so a flood cannot starve commits and acks.
constexpr int kMessagesPerRound = 2000;

void FillStatus(const SweepCounts& c, wire::SweepStatus* s) {
  s->set_sweep_id(c.sweep_id);
  s->set_name(c.name);
  s->set_algorithm(c.algorithm);
  s->set_queued(c.queued);
  s->set_running(c.running);
  s->set_done(c.done);
  s->set_failed(c.failed);
  s->set_cancelled(c.cancelled);
  s->set_episodes_stored(c.episodes_stored);
  s->set_episodes_total(c.episodes_total);
  s->set_created_at(c.created_at);
}

}  // namespace

double WallClock() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Coordinator::Coordinator(TransportContext& ctx, Store& store, AlgorithmParams algorithms,
                         CoordinatorOptions options, std::function<double()> clock)
    : ctx_(ctx),
      store_(store),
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
      socket_(ctx, options_.security) {}

StatusOr<std::string> Coordinator::Bind(const std::string& endpoint) {
  return socket_.Bind(endpoint);
}

Status Coordinator::Recover() {
  auto jobs = store_.UnfinishedJobs();
  if (!jobs.ok()) return jobs.status();
  for (const JobRecord& job : *jobs) {
    if (job.status == "running") {
      orphans_[job.id] = job.attempts;
    } else {
      queue_.push_back(job.id);
    }
  }
  orphan_lease_end_ =
      clock_() + (options_.adopt_running ? 2.0 * options_.heartbeat_interval * options_.liveness
                                         : 0.0);
  if (!jobs->empty()) {
    spdlog::info("recovered {} unfinished jobs; {} were running and wait for their workers",
                 jobs->size(), orphans_.size());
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
  std::vector<std::pair<RouterMessage, wire::Envelope>> batches, others;
  if (socket_.Poll(poll_ms)) {
    for (int i = 0; i < kMessagesPerRound; ++i) {
      auto m = socket_.Receive();
      if (!m) break;
      wire::Envelope e;
      if (!m->well_framed || !DecodeEnvelope(m->payload, &e)) {
        ++dropped_;
        spdlog::warn("dropped a malformed message from a peer");
        continue;
      }
      if (e.version() != wire::VERSION_CURRENT) {
        ++dropped_;
        spdlog::warn("dropped a message of protocol version {}", e.version());
        ReplyError(*m, wire::Error::VERSION,
                   "protocol version " + std::to_string(e.version()) + " is not spoken here");
        continue;
      }
      if (e.has_batch()) {
        batches.emplace_back(std::move(*m), std::move(e));
      } else {
        others.emplace_back(std::move(*m), std::move(e));
      }
    }
  }
  if (!batches.empty()) MCSWEEP_RETURN_IF_ERROR(StoreBatches(batches));
  // After the batches: a JobFinished then sees every episode its worker sent before it.
  for (const auto& [m, e] : others) Handle(m, e);
  CheckLiveness();
  Dispatch();
  return Status::Ok();
}

Status Coordinator::StoreBatches(
    const std::vector<std::pair<RouterMessage, wire::Envelope>>& batches) {
  std::vector<std::pair<const RouterMessage*, const wire::EpisodeBatch*>> accepted;
  for (const auto& [m, e] : batches) {
    const wire::EpisodeBatch& b = e.batch();
    const auto it = running_.find(b.job_id());
    if (it == running_.end() || it->second.peer != m.peer || it->second.attempt != b.attempt()) {
      // From an attempt that is over (or never was): nothing is stored, but the ack lets the
      // worker forget it.
      ++dropped_;
    } else {
      accepted.emplace_back(&m, &b);
    }
    if (auto w = workers_.find(m.peer); w != workers_.end()) w->second.last_seen = clock_();
  }
  int64_t inserted = 0;
  std::vector<int64_t> touched;
  if (!accepted.empty()) {
    // A busy or full database (Begin() already retried briefly): give up for this round without
    // acknowledging anything. The workers keep the batches and send them again; nothing
    // unstored is ever acknowledged.
    Status s = store_.Begin();
    for (const auto& [m, b] : accepted) {
      if (!s.ok()) break;
      std::vector<EpisodeRow> rows;
      rows.reserve(static_cast<size_t>(b->episodes_size()));
      for (const wire::Episode& ep : b->episodes()) rows.push_back(EpisodeRowFromWire(ep));
      auto n = store_.InsertEpisodes(b->job_id(), rows);
      if (!n.ok()) {
        s = n.status();
        store_.Rollback();
        break;
      }
      inserted += *n;
      touched.push_back(b->job_id());
    }
    if (s.ok()) s = store_.Commit();
    if (!s.ok()) {
      ++store_failures_;
      spdlog::warn("storing {} episode batches failed ({}); not acknowledging them, the workers "
                   "will send them again",
                   accepted.size(), s.message());
      return Status::Ok();
    }
  }
  stored_.emplace_back(clock_(), inserted);
  // Every batch is acknowledged, stale ones too: the ack lets the worker forget them. Except a
  // job waiting to be taken back after a restart: its worker must keep the batch and resend it.
  for (const auto& [m, e] : batches) {
    if (orphans_.count(e.batch().job_id()) != 0) continue;
    wire::Envelope ack;
    ack.mutable_ack()->set_job_id(e.batch().job_id());
    ack.mutable_ack()->set_batch_seq(e.batch().batch_seq());
    Reply(m, ack);
  }
  // A job whose JobFinished arrived before its last episodes may be complete now.
  for (const int64_t id : touched) {
    const auto it = running_.find(id);
    if (it == running_.end() || !it->second.finishing) continue;
    auto job = store_.GetJob(id);
    if (job.ok() && job->episodes >= it->second.expected_episodes) {
      Finish(id, it->second.cancelled ? "cancelled" : "done", "");
    }
  }
  return Status::Ok();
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
  ReplyError(m,
             status.code() == Status::Code::kNotFound ? wire::Error::NOT_FOUND
                                                      : wire::Error::INTERNAL,
             status.message());
}

void Coordinator::Handle(const RouterMessage& m, const wire::Envelope& e) {
  switch (e.body_case()) {
    case wire::Envelope::kSubmit: return OnSubmit(m, e.submit());
    case wire::Envelope::kStatusQuery: return OnStatus(m, e.status_query());
    case wire::Envelope::kResultsQuery: return OnResults(m, e.results_query());
    case wire::Envelope::kCancel: return OnCancel(m, e.cancel());
    case wire::Envelope::kEpisodesQuery: return OnEpisodes(m, e.episodes_query());
    case wire::Envelope::kHeartbeat: return OnHeartbeat(m, e.heartbeat());
    case wire::Envelope::kFinished: return OnFinished(m, e.finished());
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
  auto jobs = ExpandSweep(*spec, file, algorithms_, options_.max_jobs);
  if (!jobs.ok()) return ReplyError(m, wire::Error::BAD_REQUEST, jobs.status().message());
  wire::Envelope reply;
  if (!s.force_new()) {
    auto existing = store_.FindSweepBySpec(s.spec_yaml());
    if (!existing.ok()) return ReplyError(m, wire::Error::INTERNAL, existing.status().message());
    if (*existing != 0) {
      reply.mutable_submit_reply()->set_sweep_id(*existing);
      reply.mutable_submit_reply()->set_jobs(static_cast<int64_t>(jobs->size()));
      reply.mutable_submit_reply()->set_existing(true);
      return Reply(m, reply);
    }
  }
  NewSweep sweep;
  sweep.name = spec->name;
  sweep.algorithm = spec->algorithm;
  sweep.spec_text = s.spec_yaml();
  sweep.episodes_per_job = jobs->front().params.Int("episodes");
  sweep.created_at = clock_();
  std::vector<int64_t> job_ids;
  auto id = store_.CreateSweep(sweep, *jobs, &job_ids);
  if (!id.ok()) return ReplyError(m, wire::Error::INTERNAL, id.status().message());
  queue_.insert(queue_.end(), job_ids.begin(), job_ids.end());
  spdlog::info("sweep {} '{}': {} jobs queued", *id, spec->name, jobs->size());
  reply.mutable_submit_reply()->set_sweep_id(*id);
  reply.mutable_submit_reply()->set_jobs(static_cast<int64_t>(jobs->size()));
  Reply(m, reply);
}

void Coordinator::OnStatus(const RouterMessage& m, const wire::StatusQuery& q) {
  auto counts = store_.Counts(q.sweep_id());
  if (!counts.ok()) {
    return ReplyQueryError(m, counts.status());
  }
  wire::Envelope reply;
  wire::StatusReply* r = reply.mutable_status_reply();
  for (const SweepCounts& c : *counts) FillStatus(c, r->add_sweeps());
  int64_t free_slots = 0;
  for (const auto& [peer, w] : workers_) {
    free_slots += std::max<int64_t>(0, w.slots - static_cast<int64_t>(w.jobs.size()));
  }
  r->set_workers(static_cast<int64_t>(workers_.size()));
  r->set_free_slots(free_slots);
  const double now = clock_();
  while (!stored_.empty() && stored_.front().first < now - 5.0) stored_.pop_front();
  int64_t recent = 0;
  for (const auto& [t, n] : stored_) recent += n;
  r->set_episodes_per_second(static_cast<double>(recent) / 5.0);
  r->set_dropped_messages(dropped_);
  r->set_store_failures(store_failures_);
  Reply(m, reply);
}

void Coordinator::OnResults(const RouterMessage& m, const wire::ResultsQuery& q) {
  std::vector<std::pair<std::string, std::string>> where;
  for (const wire::ParamFilter& f : q.where()) where.emplace_back(f.key(), f.value());
  auto results = store_.Results(q.sweep_id(), where);
  if (!results.ok()) {
    return ReplyQueryError(m, results.status());
  }
  wire::Envelope reply;
  for (const JobResult& j : *results) {
    wire::JobRow* row = reply.mutable_results_reply()->add_jobs();
    row->set_job_id(j.job_id);
    row->set_params_json(j.params_json);
    row->set_seed(j.seed);
    row->set_status(j.status);
    row->set_episodes(j.episodes);
    row->set_final_moving_average(j.final_moving_average);
    row->set_best_reward(j.best_reward);
    row->set_seconds(j.seconds);
    row->set_attempts(j.attempts);
    row->set_worker(j.worker);
    row->set_error(j.error);
  }
  Reply(m, reply);
}

void Coordinator::OnEpisodes(const RouterMessage& m, const wire::EpisodesQuery& q) {
  constexpr int64_t kMaxPage = 20000;  // about 1.2 MB, well under the frame limit
  const int64_t limit = q.limit() <= 0 ? kMaxPage : std::min<int64_t>(q.limit(), kMaxPage);
  auto rows = store_.EpisodesPage(q.job_id(), q.from_episode(), limit);
  if (!rows.ok()) return ReplyError(m, wire::Error::INTERNAL, rows.status().message());
  wire::Envelope reply;
  wire::EpisodesReply* r = reply.mutable_episodes_reply();
  r->set_job_id(q.job_id());
  for (const EpisodeRow& row : *rows) EpisodeRowToWire(row, r->add_episodes());
  r->set_next_episode(static_cast<int64_t>(rows->size()) < limit ? -1
                                                                 : rows->back().episode + 1);
  Reply(m, reply);
}

void Coordinator::OnCancel(const RouterMessage& m, const wire::CancelSweep& c) {
  auto cancelled = store_.CancelQueued(c.sweep_id());
  if (!cancelled.ok()) return ReplyError(m, wire::Error::INTERNAL, cancelled.status().message());
  const std::set<int64_t> gone(cancelled->begin(), cancelled->end());
  std::deque<int64_t> kept;
  for (const int64_t id : queue_) {
    if (gone.count(id) == 0) kept.push_back(id);
  }
  queue_.swap(kept);
  int64_t stopping = 0;
  auto running = store_.RunningJobs(c.sweep_id());
  if (running.ok()) {
    for (const int64_t id : *running) {
      auto it = running_.find(id);
      if (it == running_.end()) continue;
      it->second.cancelled = true;
      wire::Envelope stop;
      stop.mutable_stop_job()->set_job_id(id);
      socket_.Send(it->second.peer, false, EncodeEnvelope(stop));
      ++stopping;
    }
  }
  spdlog::info("sweep {} cancelled: {} queued jobs dropped, {} running told to stop",
               c.sweep_id(), cancelled->size(), stopping);
  wire::Envelope reply;
  reply.mutable_cancel_reply()->set_cancelled(static_cast<int64_t>(cancelled->size()));
  reply.mutable_cancel_reply()->set_stopping(stopping);
  Reply(m, reply);
}

void Coordinator::OnHeartbeat(const RouterMessage& m, const wire::Heartbeat& h) {
  auto [it, fresh] = workers_.try_emplace(m.peer);
  WorkerInfo& w = it->second;
  w.name = h.worker().empty() ? m.peer : h.worker();
  w.slots = std::clamp(h.slots(), 0, 4096);
  w.last_seen = clock_();
  if (fresh) spdlog::info("worker {} joined with {} slots", w.name, w.slots);
  // After a restart: take back what this worker still runs, if it runs the attempt we recorded.
  for (const wire::RunningJob& r : h.running()) {
    const auto it = orphans_.find(r.job_id());
    if (it == orphans_.end() || it->second != r.attempt()) continue;
    orphans_.erase(it);
    running_[r.job_id()] = Running{m.peer, r.attempt(), false, 0, false};
    w.jobs.insert(r.job_id());
    spdlog::info("job {} taken back by worker {}", r.job_id(), w.name);
  }
}

void Coordinator::OnFinished(const RouterMessage& m, const wire::JobFinished& f) {
  const auto it = running_.find(f.job_id());
  if (it == running_.end() || it->second.peer != m.peer || it->second.attempt != f.attempt()) {
    ++dropped_;
    return;
  }
  // A running job's worker is always registered: losing a worker requeues its jobs.
  WorkerInfo& worker = workers_.at(m.peer);
  if (!f.ok()) {
    spdlog::warn("job {} failed on {}: {}", f.job_id(), worker.name, f.error());
    if (++worker.failures_in_a_row >= options_.flap_failures && !worker.flapping) {
      worker.flapping = true;
      spdlog::warn("worker {}: {} jobs in a row failed; sending it no more work", worker.name,
                   worker.failures_in_a_row);
    }
    auto job = store_.GetJob(f.job_id());
    if (job.ok() && job->attempts < options_.max_attempts && !it->second.cancelled) {
      return Requeue(f.job_id(), f.error());
    }
    return Finish(f.job_id(), it->second.cancelled ? "cancelled" : "failed", f.error());
  }
  worker.failures_in_a_row = 0;
  auto job = store_.GetJob(f.job_id());
  const bool complete = job.ok() && job->episodes >= f.episodes();
  if (complete) return Finish(f.job_id(), f.stopped() ? "cancelled" : "done", "");
  it->second.finishing = true;
  it->second.expected_episodes = f.episodes();
  it->second.cancelled = it->second.cancelled || f.stopped();
}

void Coordinator::Finish(int64_t job_id, const std::string& status, const std::string& error) {
  const auto it = running_.find(job_id);
  if (it != running_.end()) {
    if (auto w = workers_.find(it->second.peer); w != workers_.end()) w->second.jobs.erase(job_id);
    running_.erase(it);
  }
  const Status s = store_.MarkFinished(job_id, status, error, clock_());
  if (!s.ok()) spdlog::error("job {}: {}", job_id, s.message());
}

void Coordinator::Requeue(int64_t job_id, const std::string& reason) {
  const auto it = running_.find(job_id);
  if (it != running_.end()) {
    if (auto w = workers_.find(it->second.peer); w != workers_.end()) w->second.jobs.erase(job_id);
    running_.erase(it);
  }
  auto job = store_.GetJob(job_id);
  if (job.ok() && job->attempts >= options_.max_attempts) {
    spdlog::warn("job {} failed after {} attempts: {}", job_id, job->attempts, reason);
    const Status s = store_.MarkFinished(job_id, "failed", reason, clock_());
    if (!s.ok()) spdlog::error("job {}: {}", job_id, s.message());
    return;
  }
  const Status s = store_.MarkQueued(job_id);
  if (!s.ok()) spdlog::error("job {}: {}", job_id, s.message());
  queue_.push_front(job_id);
}

void Coordinator::CheckLiveness() {
  const double now = clock_();
  if (!orphans_.empty() && now >= orphan_lease_end_) {
    for (const auto& [id, attempt] : orphans_) {
      spdlog::info("job {}: no worker took it back; queued again", id);
      const Status s = store_.MarkQueued(id);
      if (!s.ok()) spdlog::error("job {}: {}", id, s.message());
      queue_.push_back(id);
    }
    orphans_.clear();
  }
  const double deadline = options_.heartbeat_interval * options_.liveness;
  if (last_liveness_check_ > 0 && now - last_liveness_check_ > deadline / 2) {
    // We were not listening (a slow round: a busy database, a stopped process): silence from
    // the workers meanwhile is ours, not theirs.
    for (auto& [peer, w] : workers_) w.last_seen = now;
  }
  last_liveness_check_ = now;
  for (auto it = workers_.begin(); it != workers_.end();) {
    if (now - it->second.last_seen <= deadline) {
      ++it;
      continue;
    }
    spdlog::warn("worker {} missed {} heartbeats; requeueing its {} jobs", it->second.name,
                 options_.liveness, it->second.jobs.size());
    const std::set<int64_t> jobs = it->second.jobs;
    it = workers_.erase(it);
    for (const int64_t id : jobs) {
      running_.erase(id);
      Requeue(id, "worker lost");
    }
  }
  if (now - last_heartbeat_sent_ >= options_.heartbeat_interval) {
    last_heartbeat_sent_ = now;
    wire::Envelope hb;
    hb.mutable_heartbeat();
    const std::string frame = EncodeEnvelope(hb);
    for (const auto& [peer, w] : workers_) socket_.Send(peer, false, frame);
  }
}

void Coordinator::Dispatch() {
  bool gave = true;
  while (!queue_.empty() && gave) {
    gave = false;
    for (auto& [peer, w] : workers_) {
      if (queue_.empty()) break;
      if (w.flapping || static_cast<int>(w.jobs.size()) >= w.slots) continue;
      const int64_t id = queue_.front();
      queue_.pop_front();
      auto job = store_.GetJob(id);
      if (!job.ok() || job->status != "queued") continue;  // cancelled meanwhile
      const int attempt = static_cast<int>(job->attempts) + 1;
      const Status s = store_.MarkRunning(id, w.name, attempt, clock_());
      if (!s.ok()) {
        spdlog::error("job {}: {}", id, s.message());
        queue_.push_front(id);
        return;
      }
      wire::Envelope e;
      wire::JobAssignment* a = e.mutable_assignment();
      a->set_job_id(id);
      a->set_attempt(attempt);
      a->set_algorithm(job->algorithm);
      a->set_params_json(job->params_json);
      a->set_seed(job->seed);
      socket_.Send(peer, false, EncodeEnvelope(e));
      w.jobs.insert(id);
      running_[id] = Running{peer, attempt, false, 0, false};
      gave = true;
    }
  }
}

}  // namespace mcsweep
