#include "coordinator/fleet.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "common/program_params.h"

namespace mcsweep {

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

void HeartbeatPace::Update(size_t workers, double now) {
  // At most kLongestPeriod: what a worker takes (and what an int32 of ms holds).
  const double wanted = std::min(
      std::max(base_, kLongestPeriod),
      per_second_ > 0 ? std::max(base_, static_cast<double>(workers) / per_second_) : base_);
  if (wanted > asked_) {
    asked_ = wanted;
  } else if (wanted <= asked_ / 2) {
    // Workers hear the shorter period within one of it, then beat within the longer one.
    previous_ = std::max(asked_, judged(now));
    previous_until_ = now + (liveness_ + 1) * previous_ + wanted;
    asked_ = wanted;
  }
}

WorkerInfo& Fleet::Heard(const std::string& peer, const wire::Heartbeat& h, double now) {
  auto [it, fresh] = workers_.try_emplace(peer);
  WorkerInfo& w = it->second;
  w.name = ReadableName(h.worker().empty() ? peer : h.worker());
  w.slots = std::clamp(h.slots(), 0, 4096);
  if (fresh) by_last_seen_.emplace(w.last_seen, peer);
  SetLastSeen(peer, w, now);
  // What it offers: its Offer, bounded; a worker that sends none offers its slots as CPUs.
  if (h.has_offer() && h.offer().cpus() > 0) {
    const wire::Offer& o = h.offer();
    w.offer = {std::clamp(o.cpus(), 0, 4096), std::clamp(o.gpus(), 0, 1024),
               o.memory_mib() > 0 ? std::min<int64_t>(o.memory_mib(), int64_t{1} << 34) : -1};
  } else {
    w.offer = {w.slots, 0, -1};
  }
  // The programs it has: names a sweep could give (others could never match), at most 64.
  w.programs.clear();
  for (int i = 0; i < std::min(h.programs_size(), 64); ++i) {
    if (CheckProgramName(h.programs(i)).ok()) w.programs.insert(h.programs(i));
  }
  Touch(peer);
  if (fresh) {
    std::string programs;
    for (const std::string& p : w.programs) programs += (programs.empty() ? "" : ", ") + p;
    spdlog::info("worker {} joined with {}{}", w.name, ResourcesText(w.offer),
                 programs.empty() ? "" : " and programs " + programs);
  }
  return w;
}

void Fleet::Seen(const std::string& peer, double now) {
  if (WorkerInfo* w = Find(peer); w != nullptr) SetLastSeen(peer, *w, now);
}

void Fleet::SetLastSeen(const std::string& peer, WorkerInfo& w, double now) {
  if (w.last_seen == now) return;
  by_last_seen_.erase({w.last_seen, peer});
  w.last_seen = now;
  by_last_seen_.emplace(now, peer);
}

WorkerInfo& Fleet::At(const std::string& peer) {
  auto [it, fresh] = workers_.try_emplace(peer);
  if (fresh) by_last_seen_.emplace(it->second.last_seen, peer);
  return it->second;
}

void Fleet::Forget(const std::string& peer) {
  const auto it = workers_.find(peer);
  if (it == workers_.end()) return;
  by_last_seen_.erase({it->second.last_seen, peer});
  with_room_.erase(peer);
  with_room_ahead_.erase(peer);
  workers_.erase(it);
}

Resources Fleet::FreeFor(const std::string& peer, const WorkerInfo& w) const {
  Resources free = w.offer;
  if (held_on_) free = Less(free, held_on_(peer));
  free.cpus -= w.busy_elsewhere;
  return free;
}

int Fleet::AheadFor(const std::string& peer, const WorkerInfo& w) const {
  // Not behind a job that is not ours: how long that runs, nothing says.
  if (jobs_ahead_ <= 0 || w.slots <= 0 || w.busy_elsewhere > 0) return 0;
  const int64_t beyond = static_cast<int64_t>(jobs_on_(peer)) - static_cast<int64_t>(w.slots);
  return static_cast<int>(
      std::clamp<int64_t>(jobs_ahead_ - std::max<int64_t>(0, beyond), 0, jobs_ahead_));
}

void Fleet::Touch(const std::string& peer) {
  const auto it = workers_.find(peer);
  if (it != workers_.end() && FreeFor(peer, it->second).cpus > 0) {
    with_room_.insert(peer);
  } else {
    with_room_.erase(peer);
  }
  if (it != workers_.end() && AheadFor(peer, it->second) > 0) {
    with_room_ahead_.insert(peer);
  } else {
    with_room_ahead_.erase(peer);
  }
}

WorkerInfo* Fleet::Find(const std::string& peer) {
  const auto it = workers_.find(peer);
  return it == workers_.end() ? nullptr : &it->second;
}

std::vector<std::pair<std::string, std::string>> Fleet::TakeSilent(double now, double deadline) {
  // Oldest first: those silent too long, in the order of their routing ids.
  std::vector<std::string> silent;
  while (!by_last_seen_.empty() && now - by_last_seen_.begin()->first > deadline) {
    silent.push_back(by_last_seen_.begin()->second);
    by_last_seen_.erase(by_last_seen_.begin());
  }
  std::sort(silent.begin(), silent.end());
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& peer : silent) {
    const auto it = workers_.find(peer);
    out.emplace_back(peer, it->second.name);
    with_room_.erase(peer);
    with_room_ahead_.erase(peer);
    workers_.erase(it);
  }
  return out;
}

void Fleet::ExcuseSilence(double now) {
  by_last_seen_.clear();
  for (auto& [peer, w] : workers_) {
    w.last_seen = now;
    by_last_seen_.emplace(now, peer);
  }
}

int Fleet::FreeSlots(const std::string& peer, const WorkerInfo& w) const {
  // Its free CPUs where jobs ask for CPUs (a worker's slots are its CPUs otherwise).
  if (held_on_) {
    return static_cast<int>(
        std::max<int64_t>(0, w.offer.cpus - held_on_(peer).cpus - w.busy_elsewhere));
  }
  return std::max(0, w.slots - static_cast<int>(jobs_on_(peer)) - w.busy_elsewhere);
}

int64_t Fleet::FreeSlots() const {
  int64_t free = 0;
  for (const auto& [peer, w] : workers_) free += FreeSlots(peer, w);
  return free;
}

std::vector<std::pair<std::string, std::string>> Fleet::Slots(double now, size_t wanted) const {
  std::vector<std::pair<std::string, int>> free;
  for (const auto& [peer, w] : workers_) {
    if (!w.flapping && now >= w.held_back_until) free.emplace_back(peer, FreeSlots(peer, w));
  }
  // Workers that lost none of our assignments first.
  std::stable_sort(free.begin(), free.end(), [this](const auto& a, const auto& b) {
    return workers_.at(a.first).missed_assignments < workers_.at(b.first).missed_assignments;
  });
  std::vector<std::pair<std::string, std::string>> slots;
  for (bool more = true; more;) {
    more = false;
    for (auto& [peer, n] : free) {
      if (n <= 0 || slots.size() >= wanted) continue;
      slots.emplace_back(peer, workers_.at(peer).name);
      more = --n > 0 || more;
    }
  }
  return slots;
}

std::vector<Offer> Fleet::Offers(double now, bool ahead) const {
  std::vector<std::pair<int64_t, Offer>> ranked;
  const auto offer = [&](const std::string& peer) {
    const WorkerInfo& w = workers_.at(peer);
    if (w.flapping || now < w.held_back_until) return;
    const Resources free = FreeFor(peer, w);
    const int waiting = ahead ? AheadFor(peer, w) : 0;
    if (free.cpus <= 0 && waiting <= 0) return;
    ranked.push_back({w.missed_assignments, Offer{peer, w.name, free, waiting}});
  };
  for (const std::string& peer : with_room_) offer(peer);
  if (ahead) {
    for (const std::string& peer : with_room_ahead_) {
      if (with_room_.count(peer) == 0) offer(peer);
    }
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Offer> out;
  for (auto& [missed, offer] : ranked) out.push_back(std::move(offer));
  return out;
}

Resources Fleet::LargestOffer() const {
  Resources most{0, 0, 0};
  for (const auto& [peer, w] : workers_) {
    if (w.flapping) continue;
    most.cpus = std::max(most.cpus, w.offer.cpus);
    most.gpus = std::max(most.gpus, w.offer.gpus);
    most.memory_mib = most.memory_mib < 0 || w.offer.memory_mib < 0
                          ? -1
                          : std::max(most.memory_mib, w.offer.memory_mib);
  }
  return most;
}

bool Fleet::SomeWorkerOffers(const Resources& demand) const {
  for (const auto& [peer, w] : workers_) {
    if (!w.flapping && FitsIn(demand, w.offer)) return true;
  }
  return false;
}

bool Fleet::SomeWorkerHas(const std::string& program) const {
  for (const auto& [peer, w] : workers_) {
    if (!w.flapping && w.programs.count(program) > 0) return true;
  }
  return false;
}

void Fleet::CountAgainst(WorkerInfo& w, int count, const char* what) {
  if (count < flap_failures_ || w.flapping) return;
  w.flapping = true;
  spdlog::warn("worker {}: {} {}; sending it no more work", w.name, count, what);
}

bool Fleet::AgainstTheWorker(const wire::JobFinished& f, const std::string& algorithm,
                             WorkerInfo* worker) {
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
  if (algorithm == kProgramAlgorithm && !same_start_failure) {
    worker->failures_in_a_row = f.episodes() == 0 ? 1 : 0;
    return false;
  }
  return true;
}

}  // namespace mcsweep
