#include "coordinator/job_table.h"

#include <fmt/format.h>

#include <algorithm>

#include "common/params.h"
#include "common/text.h"

namespace mcsweep {

JobStatus StoredStatus(JobState state) {
  switch (state) {
    case JobState::kQueued:
      return JobStatus::kQueued;
    case JobState::kRunning:
    case JobState::kFinishing:
      return JobStatus::kRunning;
    case JobState::kDone:
      return JobStatus::kDone;
    case JobState::kFailed:
      return JobStatus::kFailed;
    case JobState::kCancelled:
      return JobStatus::kCancelled;
    case JobState::kPaused:
      return JobStatus::kPaused;
    case JobState::kStopped:
      return JobStatus::kStopped;
  }
  return JobStatus::kQueued;
}

std::string_view JobStateName(JobState state) {
  return state == JobState::kFinishing ? "finishing" : JobStatusName(StoredStatus(state));
}

bool IsFinal(JobState state) { return IsFinal(StoredStatus(state)); }

bool IsActive(JobState state) { return state != JobState::kQueued && !IsFinal(state); }

namespace {

Job FromRecord(const JobRecord& r) {
  Job job;
  job.def = r.job;
  if (const auto limit = ParseInt(ParamText(r.job.params_json, "max_steps"))) {
    job.max_steps = *limit;
  }
  job.episodes_stored = r.episodes_stored;
  job.attempt = static_cast<int>(r.attempts);
  // A job promoted at rung k has been started k times more than it failed; a paused one will be.
  job.resumes = static_cast<int>(r.status == JobStatus::kPaused ? r.rung - 1 : r.rung);
  job.retry_base = static_cast<int>(r.retry_base);
  return job;
}

// Queued and never started: nothing of it but its definition, which the store keeps.
bool NeverStarted(const JobRecord& r) {
  return r.status == JobStatus::kQueued && r.attempts == 0 && r.episodes_stored == 0 &&
         r.rung == 0 && r.retry_base == 0;
}

}  // namespace

Status JobTable::Load(double lease_end) {
  auto records = store_.UnfinishedJobs();
  if (!records.ok()) return records.status();
  for (const JobRecord& r : *records) {
    Job job = FromRecord(r);
    if (r.status == JobStatus::kRunning) {
      job.state = JobState::kRunning;
      job.lease_end = lease_end;
    } else if (r.status == JobStatus::kPaused) {
      job.state = JobState::kPaused;
      touched_.insert(job.def.sweep_id);
    } else if (NeverStarted(r)) {
      AddQueued(QueuedJobs{r.job.sweep_id, r.job.episodes, {r.job.id}});
      continue;
    } else {
      QueueBack(job.def.id, job.def.sweep_id);
    }
    Hold(std::move(job));
  }
  return Status::Ok();
}

void JobTable::AddQueued(const QueuedJobs& jobs) {
  if (jobs.ids.empty()) return;
  ById& held = by_id_in_sweep_[jobs.sweep_id];
  held.jobs += static_cast<int64_t>(jobs.ids.size());
  held.episodes = jobs.episodes;
  by_id_only_ += jobs.ids.size();
  for (const int64_t id : jobs.ids) QueueBack(id, jobs.sweep_id);
}

void JobTable::AddQueued(const std::vector<JobRecord>& jobs) {
  for (const JobRecord& r : jobs) {
    if (NeverStarted(r)) {
      AddQueued(QueuedJobs{r.job.sweep_id, r.job.episodes, {r.job.id}});
      continue;
    }
    Hold(FromRecord(r));
    QueueBack(r.job.id, r.job.sweep_id);
  }
}

void JobTable::QueueFront(const Job& job) {
  queue_.push_front({job.def.id, job.def.sweep_id});
  ++queued_in_sweep_[job.def.sweep_id];
}

void JobTable::QueueBack(int64_t job_id, int64_t sweep_id) {
  queue_.push_back({job_id, sweep_id});
  ++queued_in_sweep_[sweep_id];
}

void JobTable::Unqueue(size_t i) {
  const auto n = queued_in_sweep_.find(queue_[i].sweep_id);
  if (n != queued_in_sweep_.end() && --n->second <= 0) queued_in_sweep_.erase(n);
  queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(i));
}

StatusOr<Job*> JobTable::Materialize(size_t i) {
  if (Job* job = Get(queue_[i].id)) return job;
  const int64_t sweep = queue_[i].sweep_id;
  std::vector<int64_t> ids;
  for (size_t k = i; k < queue_.size() && k < i + 1024 && ids.size() < 64; ++k) {
    if (queue_[k].sweep_id == sweep && jobs_.count(queue_[k].id) == 0) ids.push_back(queue_[k].id);
  }
  auto records = store_.JobRecords(ids);
  if (!records.ok()) return records.status();
  for (const JobRecord& r : *records) Hold(FromRecord(r));
  by_id_only_ -= ids.size();
  const auto held = by_id_in_sweep_.find(sweep);
  if (held != by_id_in_sweep_.end() && (held->second.jobs -= ids.size()) <= 0) {
    by_id_in_sweep_.erase(held);
  }
  return Get(queue_[i].id);
}

void JobTable::Hold(Job job) {
  const int64_t id = job.def.id;
  const int64_t sweep = job.def.sweep_id;
  const bool active = IsActive(job.state);
  if (const auto it = jobs_.find(id); it != jobs_.end()) CountRunning(it->second, -1);
  CountRunning(job, +1);
  if (jobs_.insert_or_assign(id, std::move(job)).second) ++held_in_sweep_[sweep];
  if (active) active_.insert(id);
}

void JobTable::Release(int64_t job_id) {
  const auto it = jobs_.find(job_id);
  if (it == jobs_.end()) return;
  const auto count = held_in_sweep_.find(it->second.def.sweep_id);
  if (--count->second == 0) held_in_sweep_.erase(count);
  CountRunning(it->second, -1);
  active_.erase(job_id);
  jobs_.erase(it);
}

size_t JobTable::JobsIn(int64_t sweep_id) const {
  const auto it = held_in_sweep_.find(sweep_id);
  const auto by_id = by_id_in_sweep_.find(sweep_id);
  return (it == held_in_sweep_.end() ? 0 : it->second) +
         (by_id == by_id_in_sweep_.end() ? 0 : static_cast<size_t>(by_id->second.jobs));
}

Job* JobTable::Get(int64_t job_id) {
  const auto it = jobs_.find(job_id);
  return it == jobs_.end() ? nullptr : &it->second;
}

const Job* JobTable::Find(int64_t job_id) const {
  const auto it = jobs_.find(job_id);
  return it == jobs_.end() ? nullptr : &it->second;
}

bool JobTable::RunsOn(int64_t job_id, const std::string& peer, int attempt) const {
  const Job* job = Find(job_id);
  return job != nullptr && !peer.empty() && job->peer == peer && job->attempt == attempt &&
         (job->state == JobState::kRunning || job->state == JobState::kFinishing);
}

size_t JobTable::JobsOn(const std::string& peer) const {
  const auto it = by_peer_.find(peer);
  return it == by_peer_.end() ? 0 : it->second.size();
}

void JobTable::CountRunning(const Job& job, int64_t delta) {
  // Finishing (its episodes still coming) is stored, and shown, as running: it counts.
  if (job.state != JobState::kRunning && job.state != JobState::kFinishing) return;
  int64_t& n = running_in_sweep_[job.def.sweep_id];
  n += delta;
  if (n <= 0) running_in_sweep_.erase(job.def.sweep_id);
}

void JobTable::SetMaxConcurrent(int64_t sweep_id, int64_t limit) {
  if (limit > 0) {
    max_concurrent_[sweep_id] = limit;
  } else {
    max_concurrent_.erase(sweep_id);
  }
}

int64_t JobTable::RunningIn(int64_t sweep_id) const {
  const auto it = running_in_sweep_.find(sweep_id);
  return it == running_in_sweep_.end() ? 0 : it->second;
}

void JobTable::Transition(Job& job, JobState to, bool written) {
  const bool stored_changes = StoredStatus(job.state) != StoredStatus(to);
  CountRunning(job, -1);
  job.state = to;
  CountRunning(job, +1);
  if (to != JobState::kRunning) job.ask_ticket.clear();  // no tell of it is taken again
  if (IsActive(to)) {
    active_.insert(job.def.id);
  } else {
    active_.erase(job.def.id);
  }
  if (to == JobState::kPaused || IsFinal(to)) touched_.insert(job.def.sweep_id);
  if (written) {
    job.synced = true;
    pending_.erase(job.def.id);
  } else if (stored_changes) {
    job.synced = false;
    pending_.insert(job.def.id);
  }
}

void JobTable::Detach(Job& job) {
  if (job.peer.empty()) return;
  freed_peers_.insert(job.peer);
  if (auto it = by_peer_.find(job.peer); it != by_peer_.end()) {
    it->second.erase(job.def.id);
    if (it->second.empty()) by_peer_.erase(it);
  }
  job.peer.clear();
}

const Resources& JobTable::Demand(const Job& job) const {
  if (uniform_demand_) return *uniform_demand_;
  if (!job.demand) job.demand = demand_ ? demand_(job) : Resources{};
  return *job.demand;
}

bool JobTable::SetHeld(int64_t job_id, const std::string& peer, const wire::JobResources& held) {
  Job* job = Get(job_id);
  if (job == nullptr || job->peer != peer || job->state != JobState::kRunning) return false;
  const std::string before = job->held.SerializeAsString();
  job->held.Clear();
  job->held.set_cpus(held.cpus());
  job->held.set_gpus(held.gpus());
  for (int i = 0; i < std::min(held.cpu_ids_size(), 1024); ++i) {
    job->held.add_cpu_ids(held.cpu_ids(i));
  }
  for (int i = 0; i < std::min(held.gpu_ids_size(), 64); ++i) {
    job->held.add_gpu_ids(held.gpu_ids(i));
  }
  return job->held.SerializeAsString() != before;
}

std::vector<const Job*> JobTable::RunningHeld(int64_t sweep_id) const {
  std::vector<const Job*> out;
  for (const int64_t id : active_) {
    const Job& job = jobs_.at(id);
    if (job.state != JobState::kRunning || (sweep_id != 0 && job.def.sweep_id != sweep_id))
      continue;
    if (job.held.cpu_ids_size() > 0 || job.held.gpu_ids_size() > 0) out.push_back(&job);
  }
  return out;
}

std::vector<Resources> JobTable::QueuedDemands(int64_t sweep_id, size_t most) const {
  // In queue order; a job held by id is read from the store (all at once) and let go.
  std::vector<std::optional<Resources>> asked;
  std::vector<int64_t> by_id;
  std::optional<Resources> uniform;  // a sweep whose jobs all ask the same: the first's
  for (const Queued& q : queue_) {
    if (asked.size() >= most) break;
    if (q.sweep_id != sweep_id) continue;
    if (const Job* job = Find(q.id)) {
      asked.push_back(Demand(*job));
      if (!Varies(sweep_id)) uniform = asked.back();
    } else {
      asked.emplace_back();
      by_id.push_back(q.id);
    }
  }
  if (!by_id.empty() && !uniform) {
    if (!Varies(sweep_id)) by_id.resize(1);
    auto records = store_.JobRecords(by_id);
    if (!records.ok()) return {};
    std::vector<Resources> read;
    for (const JobRecord& r : *records) {
      const Job job = FromRecord(r);
      read.push_back(demand_ ? demand_(job) : Resources{});
    }
    if (!Varies(sweep_id)) uniform = read.front();
    for (size_t k = 0, n = 0; k < asked.size(); ++k) {
      if (!asked[k] && !uniform) asked[k] = read[n++];
    }
  }
  std::vector<Resources> out;
  for (const std::optional<Resources>& a : asked) out.push_back(a ? *a : *uniform);
  return out;
}

Resources JobTable::HeldOn(const std::string& peer) const {
  Resources held{0, 0, 0};
  const auto it = by_peer_.find(peer);
  if (it == by_peer_.end()) return held;
  for (const int64_t id : it->second) {
    const Resources& d = Demand(jobs_.at(id));
    held = {held.cpus + d.cpus, held.gpus + d.gpus, held.memory_mib + d.memory_mib};
  }
  return held;
}

StatusOr<std::vector<Assignment>> JobTable::Start(
    const std::vector<std::pair<std::string, std::string>>& slots, double now, const Fits& fits) {
  // Each slot a worker's room for one job of one CPU, whatever the jobs ask.
  std::vector<Offer> offers;
  for (const auto& [peer, worker] : slots) offers.push_back({peer, worker, Resources{1, 0, -1}});
  uniform_demand_ = Resources{1, 0, 0};
  auto started = Start(std::move(offers), now, fits);
  uniform_demand_.reset();
  // The started ones hold a slot each; those still queued ask what their sweeps say.
  if (started.ok()) {
    for (const Assignment& a : *started) jobs_.at(a.message.job_id()).demand = Resources{1, 0, 0};
  }
  return started;
}

namespace {

// The offer `job` goes to: the first from `next` on (round robin) with `asks` free that `fits`
// it, one of another worker than the one it last failed on where there is one; offers.size()
// when none can run it.
// `may_wait`: the job may take an offer's `ahead` too.
size_t PickOffer(const Job& job, const Resources& asks, const std::vector<Offer>& offers,
                 size_t next, const JobTable::Fits& fits, bool may_wait) {
  const std::string& avoid = job.last_failure_worker;
  size_t chosen = offers.size();
  for (size_t n = 0; n < offers.size(); ++n) {
    const size_t k = (next + n) % offers.size();
    const bool room = FitsIn(asks, offers[k].free) || (may_wait && offers[k].ahead > 0);
    if (!room || (fits && !fits(job, offers[k].peer))) continue;
    if (chosen == offers.size()) chosen = k;
    if (avoid.empty() || offers[k].worker != avoid) return k;
  }
  return chosen;
}

}  // namespace

Assignment JobTable::AssignmentOf(const Job& job) {
  Assignment a;
  a.peer = job.peer;
  a.message.set_job_id(job.def.id);
  a.message.set_attempt(job.attempt);
  a.message.set_algorithm(job.def.algorithm);
  a.message.set_params_json(job.def.params_json);
  a.message.set_seed(job.def.seed);
  return a;
}

StatusOr<std::vector<Assignment>> JobTable::Start(std::vector<Offer> offers, double now,
                                                  const Fits& fits) {
  // The oldest queued jobs the store agrees are queued, each to an offer that has what it asks
  // and fits it; a job that failed to another worker than the one it failed on, when one can.
  std::vector<size_t> picked, offer_of;
  std::map<int64_t, int64_t> starting;  // by sweep, for their max_concurrent
  size_t next = 0;                      // round robin: where the search for the next job starts
  const auto room = [&offers] {
    return std::any_of(offers.begin(), offers.end(),
                       [](const Offer& o) { return o.free.cpus > 0 || o.ahead > 0; });
  };
  // Sweeps none of whose jobs can start now: at their limit, or their jobs all ask the same and
  // one fit no offer. Once every sweep in the queue is, the rest of the queue is not read.
  std::set<int64_t> blocked;
  for (size_t i = 0; i < queue_.size() && !offers.empty() && room(); ++i) {
    const int64_t sweep = queue_[i].sweep_id;
    if (blocked.count(sweep) > 0) {
      if (blocked.size() >= queued_in_sweep_.size()) break;
      continue;
    }
    if (const auto limit = max_concurrent_.find(sweep);
        limit != max_concurrent_.end() && RunningIn(sweep) + starting[sweep] >= limit->second) {
      blocked.insert(sweep);  // its sweep runs as many as it may
      continue;
    }
    auto held = Materialize(i);
    if (!held.ok()) return held.status();
    const Job& job = **held;
    if (!job.synced) continue;
    const Resources& asks = Demand(job);
    const size_t chosen = PickOffer(job, asks, offers, next, fits, MayWaitOnItsWorker(job));
    if (chosen == offers.size()) {  // nothing free can run it: it waits
      if (!Varies(sweep)) blocked.insert(sweep);
      continue;
    }
    if (FitsIn(asks, offers[chosen].free)) {
      offers[chosen].free = Less(offers[chosen].free, asks);
    } else {
      --offers[chosen].ahead;  // it waits on that worker for a core
    }
    next = chosen + 1;
    ++starting[sweep];
    picked.push_back(i);
    offer_of.push_back(chosen);
  }
  if (picked.empty()) return std::vector<Assignment>{};
  MCSWEEP_RETURN_IF_ERROR(store_.Begin());
  for (size_t k = 0; k < picked.size(); ++k) {
    const Job& job = jobs_.at(queue_[picked[k]].id);
    const Status s =
        store_.MarkRunning(job.def.id, offers[offer_of[k]].worker, job.attempt + 1, now);
    if (!s.ok()) {
      store_.Rollback();
      return s;
    }
  }
  MCSWEEP_RETURN_IF_ERROR(store_.Commit());

  std::vector<Assignment> out;
  for (size_t k = 0; k < picked.size(); ++k) {
    Job& job = jobs_.at(queue_[picked[k]].id);
    Transition(job, JobState::kRunning, /*written=*/true);
    ++job.attempt;
    job.started_at = job.last_heard = now;
    job.listed = false;
    job.unlisted_since = 0;
    job.longest_gap = 0;
    job.peer = offers[offer_of[k]].peer;
    job.worker = offers[offer_of[k]].worker;
    by_peer_[job.peer].insert(job.def.id);
    Assignment a = AssignmentOf(job);
    const Resources& asks = Demand(job);
    a.message.mutable_resources()->set_cpus(static_cast<int32_t>(asks.cpus));
    a.message.mutable_resources()->set_gpus(static_cast<int32_t>(asks.gpus));
    a.message.mutable_resources()->set_memory_mib(asks.memory_mib);
    out.push_back(std::move(a));
  }
  for (auto it = picked.rbegin(); it != picked.rend(); ++it) Unqueue(*it);
  return out;
}

StatusOr<std::optional<Assignment>> JobTable::StartAsked(int64_t sweep_id,
                                                         const std::string& ticket, double now,
                                                         double lease_end) {
  Job* found = nullptr;
  size_t at = 0;
  for (; at < queue_.size() && found == nullptr; ++at) {
    if (queue_[at].sweep_id != sweep_id) continue;
    auto held = Materialize(at);
    if (!held.ok()) return held.status();
    if ((*held)->synced) found = *held;
  }
  if (found == nullptr) return std::optional<Assignment>();
  Job& job = *found;
  MCSWEEP_RETURN_IF_ERROR(store_.MarkRunning(job.def.id, "ask", job.attempt + 1, now));
  Unqueue(at - 1);
  Transition(job, JobState::kRunning, /*written=*/true);
  ++job.attempt;
  job.started_at = job.last_heard = now;
  job.lease_end = lease_end;
  job.ask_ticket = ticket;
  job.worker = "ask";
  return std::optional<Assignment>(AssignmentOf(job));
}

const Job* JobTable::Asked(int64_t job_id, int attempt, const std::string& ticket) const {
  const Job* job = Find(job_id);
  if (job == nullptr || !job->leased() || job->ask_ticket.empty() || job->attempt != attempt ||
      job->ask_ticket.size() != ticket.size()) {
    return nullptr;
  }
  unsigned char differ = 0;
  for (size_t i = 0; i < ticket.size(); ++i) {
    differ |= static_cast<unsigned char>(job->ask_ticket[i] ^ ticket[i]);
  }
  return differ == 0 ? job : nullptr;
}

void JobTable::Told(int64_t job_id, double lease_end, bool finished) {
  Job* job = Get(job_id);
  if (job == nullptr || job->ask_ticket.empty() || !job->leased()) return;
  job->lease_end = lease_end;
  if (!finished) return;
  job->claimed_episodes = job->episodes_stored;
  job->stopped = false;
  job->rung = 0;
  Complete(*job);
}

bool JobTable::Adopt(int64_t job_id, int attempt, const std::string& peer,
                     const std::string& worker, double now) {
  Job* job = Get(job_id);
  if (job == nullptr || !job->leased() || !job->ask_ticket.empty() || job->attempt != attempt ||
      peer.empty()) {
    return false;
  }
  job->peer = peer;
  job->worker = worker;
  job->started_at = job->last_heard = now;
  job->listed = true;
  job->unlisted_since = 0;
  job->longest_gap = 0;
  by_peer_[peer].insert(job_id);
  return true;
}

std::vector<int64_t> JobTable::RunningOn(const std::string& peer) const {
  std::vector<int64_t> out;
  if (const auto it = by_peer_.find(peer); it != by_peer_.end()) {
    for (const int64_t id : it->second) {
      if (jobs_.at(id).state == JobState::kRunning) out.push_back(id);
    }
  }
  return out;
}

JobTable::Listing JobTable::Unlisted(int64_t job_id, bool listed, double now, double grace,
                                     double interval) {
  Job* job = Get(job_id);
  if (job == nullptr || job->state != JobState::kRunning || job->peer.empty()) {
    return Listing::kHeld;
  }
  if (listed) {
    job->listed = true;
    job->unlisted_since = 0;
    return Listing::kHeld;
  }
  // Heartbeats sent before the assignment arrived do not list it; nor do those a slow round of
  // ours let queue up (they are all read at one `now`): only a span of them counts.
  if (now - job->started_at < grace) return Listing::kHeld;
  if (job->unlisted_since == 0) job->unlisted_since = now;
  if (now - job->unlisted_since < interval) return Listing::kHeld;
  if (!job->listed) {
    Detach(*job);
    --job->attempt;  // it never reached the worker: as if it had not started
    job->unlisted_since = 0;
    Transition(*job, JobState::kQueued);
    QueueFront(*job);
    return Listing::kUnstarted;
  }
  Retry(*job, "its worker " + job->worker + " no longer holds it");
  return Listing::kDropped;
}

void JobTable::Heard(int64_t job_id, double now) {
  Job* job = Get(job_id);
  if (job == nullptr || job->state != JobState::kRunning) return;
  job->listed = true;
  job->longest_gap = std::max(job->longest_gap, now - job->last_heard);
  job->last_heard = std::max(job->last_heard, now);
}

void JobTable::ExcuseSilence(double now) {
  for (const int64_t id : active_) {
    Job& job = jobs_.at(id);
    if (job.state == JobState::kRunning) job.last_heard = std::max(job.last_heard, now);
  }
}

std::vector<JobTable::Stall> JobTable::TakeStalled(double now, double floor, double factor) {
  std::vector<Stall> out;
  if (floor <= 0) return out;
  const std::set<int64_t> active = active_;  // Retry changes it
  for (const int64_t id : active) {
    Job& job = jobs_.at(id);
    if (job.state != JobState::kRunning || job.peer.empty()) continue;
    const double limit = std::max(floor, factor * job.longest_gap);
    const double silent = now - job.last_heard;
    if (silent <= limit) continue;
    out.push_back({id, job.peer,
                   fmt::format("stalled on {}: nothing from it for {:.0f} s (the limit: {:.0f} s, "
                               "the larger of {:.0f} s and {:g}x its longest gap, {:.1f} s)",
                               job.worker, silent, limit, floor, factor, job.longest_gap)});
    Retry(job, out.back().reason);
  }
  return out;
}

std::vector<int64_t> JobTable::ExpireLeases(double now) {
  std::vector<int64_t> expired;
  const std::set<int64_t> active = active_;  // Transition changes it
  for (const int64_t id : active) {
    Job& job = jobs_.at(id);
    if (!job.leased() || now < job.lease_end) continue;
    Transition(job, JobState::kQueued);
    QueueBack(id, job.def.sweep_id);
    expired.push_back(id);
  }
  return expired;
}

void JobTable::EpisodesStored(int64_t job_id, int64_t count) {
  Job* job = Get(job_id);
  if (job == nullptr) return;
  job->episodes_stored += count;
  if (job->state == JobState::kFinishing && job->episodes_stored >= job->claimed_episodes) {
    Complete(*job);
  }
}

void JobTable::SawSteps(int64_t job_id, const std::vector<EpisodeResult>& rows, int64_t inserted) {
  Job* job = Get(job_id);
  if (job == nullptr || inserted <= 0) return;
  const size_t from = rows.size() - std::min(rows.size(), static_cast<size_t>(inserted));
  for (size_t i = from; i < rows.size(); ++i) {
    job->steps_seen += rows[i].steps;
    job->recent_steps = UpdateRecentSteps(job->recent_steps, rows[i].steps);
  }
  job->steps_seen_episodes += static_cast<int64_t>(rows.size() - from);
}

std::vector<JobSteps> JobTable::Costs(int64_t sweep_id) const {
  std::vector<JobSteps> out;
  for (const auto& [id, job] : jobs_) {
    if (job.def.sweep_id != sweep_id || IsFinal(job.state)) continue;
    out.push_back({job.def.episodes, job.episodes_stored, job.steps_seen_episodes, job.steps_seen,
                   job.recent_steps});
  }
  // Those held by id have run nothing: one entry for them all.
  if (const auto by_id = by_id_in_sweep_.find(sweep_id); by_id != by_id_in_sweep_.end()) {
    out.push_back({by_id->second.episodes, 0, 0, 0, NAN, by_id->second.jobs});
  }
  return out;
}

const std::vector<int64_t>& JobTable::WholeJobSteps(int64_t sweep_id) const {
  static const std::vector<int64_t> kNone;
  const auto it = whole_job_steps_.find(sweep_id);
  return it == whole_job_steps_.end() ? kNone : it->second;
}

bool JobTable::ShortJobs(int64_t sweep_id) const {
  const auto it = lengths_.find(sweep_id);
  return it != lengths_.end() && it->second.ended >= kShortJobsSeen &&
         it->second.longest < kShortJobSeconds;
}

bool JobTable::MayWaitOnItsWorker(const Job& job) const {
  if (!ShortJobs(job.def.sweep_id)) return false;
  const Resources& asks = Demand(job);
  return asks.cpus == 1 && asks.gpus == 0 && asks.memory_mib <= 0;
}

bool JobTable::AnyShortQueued() const {
  for (const auto& [sweep, queued] : queued_in_sweep_) {
    if (queued > 0 && ShortJobs(sweep)) return true;
  }
  return false;
}

void JobTable::Complete(Job& job) {
  Detach(job);
  if (!job.stopped && job.rung == 0) {
    Lengths& l = lengths_[job.def.sweep_id];
    ++l.ended;
    l.longest = std::max(l.longest, job.last_heard - job.started_at);
  }
  // A job seen here from its first episode to its last: what a whole job of its sweep costs.
  if (!job.stopped && job.rung == 0 && job.steps_seen_episodes == job.def.episodes) {
    std::vector<int64_t>& whole = whole_job_steps_[job.def.sweep_id];
    whole.push_back(job.steps_seen);
    if (whole.size() > 100) whole.erase(whole.begin());
  }
  if (job.stopped || (job.rung > 0 && job.cancel_requested)) {
    Transition(job, JobState::kCancelled);
  } else {
    Transition(job, job.rung > 0 ? JobState::kPaused : JobState::kDone);
  }
}

bool JobTable::Promote(int64_t job_id, bool past_rung) {
  Job* job = Get(job_id);
  if (job == nullptr || job->state != JobState::kPaused) return false;
  job->rung = 0;
  ++job->resumes;
  if (past_rung) job->promoted_at = job->episodes_stored;
  Transition(*job, JobState::kQueued);
  QueueFront(*job);  // it holds a checkpoint: resume it before starting new ones
  return true;
}

bool JobTable::Redefine(int64_t job_id, const std::string& params_json) {
  Job* job = Get(job_id);
  if (job == nullptr || job->state != JobState::kPaused) return false;
  job->def.params_json = params_json;
  return true;
}

std::vector<int64_t> JobTable::PausedIn(int64_t sweep_id) const {
  std::vector<int64_t> out;
  for (const int64_t id : active_) {
    const Job& job = jobs_.at(id);
    if (job.def.sweep_id == sweep_id && job.state == JobState::kPaused) out.push_back(id);
  }
  return out;
}

bool JobTable::Stop(int64_t job_id, int rung, const std::string& reason) {
  Job* job = Get(job_id);
  if (job == nullptr || job->state != JobState::kPaused) return false;
  job->rung = rung;
  job->reason = reason;
  Transition(*job, JobState::kStopped);
  return true;
}

void JobTable::Retry(Job& job, const std::string& reason) {
  Detach(job);
  job.error = reason;
  job.rung = 0;
  job.model.clear();
  if (job.cancel_requested) {
    Transition(job, JobState::kCancelled);
  } else if (job.attempt - job.resumes - job.retry_base >= max_attempts_) {
    // Resumes spend no attempt, and a retry (mcsweep retry) renews them.
    Transition(job, JobState::kFailed);
  } else {
    Transition(job, JobState::kQueued);
    QueueFront(job);  // a retry goes first
  }
}

void JobTable::Failed(int64_t job_id, const std::string& error, bool may_retry) {
  Job* job = Get(job_id);
  if (job == nullptr || job->state != JobState::kRunning || job->peer.empty()) return;
  if (!may_retry || (job->last_failure == error && job->last_failure_worker != job->worker)) {
    const std::string why = may_retry ? "failed the same way on " + job->last_failure_worker +
                                            " and " + job->worker + ": " + error
                                      : error;
    Detach(*job);
    job->error = why;
    return Transition(*job, job->cancel_requested ? JobState::kCancelled : JobState::kFailed);
  }
  job->last_failure = error;
  job->last_failure_worker = job->worker;
  Retry(*job, error);
}

void JobTable::Finished(int64_t job_id, int64_t episodes, bool stopped, int pause_rung,
                        std::string model) {
  Job* job = Get(job_id);
  if (job == nullptr || job->state != JobState::kRunning || job->peer.empty()) return;
  job->claimed_episodes = episodes;
  job->stopped = stopped;
  job->rung = stopped ? 0 : pause_rung;
  job->model = stopped ? std::string() : std::move(model);
  if (job->episodes_stored >= episodes) return Complete(*job);
  Transition(*job, JobState::kFinishing);
}

void JobTable::Fail(int64_t job_id, const std::string& reason) {
  Job* job = Get(job_id);
  if (job == nullptr || job->peer.empty()) return;
  if (job->state == JobState::kRunning || job->state == JobState::kFinishing) Retry(*job, reason);
}

void JobTable::LoseWorker(const std::string& peer, const std::string& reason) {
  const auto it = by_peer_.find(peer);
  if (it == by_peer_.end()) return;
  const std::set<int64_t> ids = it->second;
  for (const int64_t id : ids) Retry(jobs_.at(id), reason);
}

int64_t JobTable::GiveBack(const std::string& peer) {
  const auto it = by_peer_.find(peer);
  if (it == by_peer_.end()) return 0;
  const std::set<int64_t> ids = it->second;
  int64_t queued = 0;
  for (const int64_t id : ids) {
    Job& job = jobs_.at(id);
    if (job.state != JobState::kRunning || job.cancel_requested) {
      Retry(job, "its worker left");
      continue;
    }
    Detach(job);
    job.rung = 0;
    job.model.clear();
    ++job.resumes;  // leaving is not failing: the next start spends no attempt
    Transition(job, JobState::kQueued);
    QueueFront(job);
    ++queued;
  }
  return queued;
}

std::vector<std::pair<int64_t, std::string>> JobTable::CancelSweep(int64_t sweep_id,
                                                                   int64_t* queued_cancelled) {
  std::vector<std::pair<int64_t, std::string>> to_stop;
  int64_t queued = 0;
  for (auto& [id, job] : jobs_) {
    if (job.def.sweep_id != sweep_id || IsFinal(job.state)) continue;
    if (job.state == JobState::kQueued) {
      ++queued;
      Transition(job, JobState::kCancelled);
    } else if (job.leased() || job.state == JobState::kPaused) {
      Transition(job, JobState::kCancelled);
    } else if (!job.cancel_requested) {
      job.cancel_requested = true;
      // A finishing job has run its course: it ends done, with nothing to stop.
      if (job.state == JobState::kRunning) to_stop.emplace_back(id, job.peer);
    }
  }
  // Its jobs held by id only: cancelled in the store with the sweep (Flush).
  if (const auto by_id = by_id_in_sweep_.find(sweep_id); by_id != by_id_in_sweep_.end()) {
    queued += by_id->second.jobs;
    by_id_only_ -= static_cast<size_t>(by_id->second.jobs);
    by_id_in_sweep_.erase(by_id);
  }
  if (queued > 0) {
    std::deque<Queued> kept;
    for (const Queued& q : queue_) {
      const Job* job = Find(q.id);
      if (job != nullptr ? job->state == JobState::kQueued : q.sweep_id != sweep_id) {
        kept.push_back(q);
      }
    }
    queue_.swap(kept);
    queued_in_sweep_.clear();
    for (const Queued& q : queue_) ++queued_in_sweep_[q.sweep_id];
  }
  cancelled_sweeps_.insert(sweep_id);
  if (queued_cancelled != nullptr) *queued_cancelled = queued;
  return to_stop;
}

Status JobTable::Write(const Job& job, double now) {
  if (job.state == JobState::kQueued) return store_.MarkQueued(job.def.id, job.attempt);
  // A job done or paused at a rung keeps its agent from there (a stopped one the last rung's).
  if ((job.state == JobState::kPaused || job.state == JobState::kDone) && !job.model.empty()) {
    MCSWEEP_RETURN_IF_ERROR(store_.PutModel(job.def.id, job.claimed_episodes, job.model, now));
  }
  if (job.state == JobState::kPaused) return store_.MarkPaused(job.def.id, job.rung);
  if (job.state == JobState::kStopped) {
    return store_.MarkStopped(job.def.id, job.rung, job.reason, now);
  }
  return store_.MarkFinished(job.def.id, StoredStatus(job.state), job.error, now);
}

Status JobTable::Flush(double now) {
  if (pending_.empty() && cancelled_sweeps_.empty()) return Status::Ok();
  MCSWEEP_RETURN_IF_ERROR(store_.Begin());
  Status s;
  // The sweep first: a job's final write marks its sweep done only while the sweep is active.
  for (const int64_t sweep : cancelled_sweeps_) {
    if (s.ok()) s = store_.MarkSweepCancelled(sweep);
    if (s.ok()) s = store_.CancelQueued(sweep, now);
  }
  for (const int64_t id : pending_) {
    if (s.ok()) s = Write(jobs_.at(id), now);
  }
  if (!s.ok()) {
    store_.Rollback();
    return s;
  }
  MCSWEEP_RETURN_IF_ERROR(store_.Commit());
  cancelled_sweeps_.clear();
  for (const int64_t id : pending_) {
    Job& job = jobs_.at(id);
    job.synced = true;
    if (job.state == JobState::kPaused || IsFinal(job.state)) std::string().swap(job.model);
    if (IsFinal(job.state)) Release(id);
  }
  pending_.clear();
  return Status::Ok();
}

}  // namespace mcsweep
