// Fleet: the workers a coordinator knows, as their heartbeats describe them. Who is there, how
// many of their slots are free for our jobs, which programs they run, and which of them get no
// more work (their jobs keep failing, their claims are false, or they lose our assignments).
//
// It knows the workers, not the jobs: the coordinator tells it what each holds (JobTable) and
// what went wrong. It belongs to the coordinator's thread.
#ifndef MCSWEEP_COORDINATOR_FLEET_H_
#define MCSWEEP_COORDINATOR_FLEET_H_

#include <algorithm>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "common/resources.h"
#include "proto/mcsweep.pb.h"

namespace mcsweep {

struct WorkerInfo {
  std::string name;
  int slots = 0;
  double last_seen = 0;
  int failures_in_a_row = 0;
  int invalid_claims = 0;
  bool flapping = false;  // its jobs keep failing, or its claims are false: no more work
  // Slots its last heartbeat said were busy with jobs that are not ours on it (a peer that says
  // it is full gets nothing), and assignments of ours it never listed.
  int busy_elsewhere = 0;
  int64_t missed_assignments = 0;
  int misses_in_a_row = 0;         // since it last listed a job of ours
  double held_back_until = 0;      // after a miss: no new job before then
  std::set<std::string> programs;  // the user's programs it declared (its heartbeat's)
  // What it offers in all (its heartbeat's Offer; without one: `slots` CPUs, no GPU, no memory
  // bound), bounded.
  Resources offer{0, 0, -1};
  std::string last_start_failure;  // its last job's error, when that job failed at episode 0
};

// A peer's name for our log and status: at most 100 bytes (as `worker --name` allows), cut at a
// character's first byte, control characters shown as '?', so a peer cannot flood or forge log
// lines.
std::string ReadableName(const std::string& claimed);

// How often the coordinator asks its workers to heartbeat: its own period, or longer, so that
// a fleet's heartbeats come at most `per_second` a second in all (the rule Nomad paces its
// clients by): 10,000 workers at 1,000 a second beat every 10 s. The period grows with the
// fleet at once (a worker told the shorter one only beats more often than it must), and shrinks
// only when the fleet halves; until the workers have heard the shorter period, silence is judged
// by the longer one.
class HeartbeatPace {
 public:
  // The longest period asked, whatever the fleet: a worker beats at most this far apart.
  static constexpr double kLongestPeriod = 600;
  // `per_second` 0: no bound, always `base`.
  HeartbeatPace(double base, double per_second, int liveness)
      : base_(base), per_second_(per_second), liveness_(liveness), asked_(base) {}
  // The fleet has `workers` at `now`.
  void Update(size_t workers, double now);
  // What to ask of the workers (and how often the coordinator beats to them).
  double asked() const { return asked_; }
  // Whether that is longer than the coordinator's own period (a heartbeat then says it).
  bool paced() const { return asked_ > base_; }
  // What a worker's silence is judged by at `now`.
  double judged(double now) const {
    return now < previous_until_ ? std::max(previous_, asked_) : asked_;
  }

 private:
  double base_;
  double per_second_;
  int liveness_;
  double asked_;
  double previous_ = 0;        // a longer period asked before, that workers may still follow
  double previous_until_ = 0;  // until then
};

class Fleet {
 public:
  // How many of our jobs a peer holds now (JobTable::JobsOn).
  using JobsOn = std::function<size_t(const std::string& peer)>;
  // What our jobs on a peer hold there (JobTable::HeldOn).
  using HeldOn = std::function<Resources(const std::string& peer)>;
  Fleet(int flap_failures, JobsOn jobs_on, HeldOn held_on = nullptr)
      : flap_failures_(flap_failures), jobs_on_(std::move(jobs_on)), held_on_(std::move(held_on)) {}

  // A heartbeat of `peer` at `now`: the worker registered (logged the first time) or refreshed,
  // its name, slots and programs as it claims them, bounded.
  WorkerInfo& Heard(const std::string& peer, const wire::Heartbeat& h, double now);
  // Something else came from `peer` at `now`: it is alive.
  void Seen(const std::string& peer, double now);
  WorkerInfo* Find(const std::string& peer);
  // Registered or not (a peer's false claim is counted against it either way).
  WorkerInfo& At(const std::string& peer);
  void Forget(const std::string& peer);
  size_t size() const { return workers_.size(); }
  const std::map<std::string, WorkerInfo>& workers() const { return workers_; }

  // The workers silent for more than `deadline` seconds at `now`, forgotten: (peer, name).
  std::vector<std::pair<std::string, std::string>> TakeSilent(double now, double deadline);
  // We were not listening: every worker was seen `now`.
  void ExcuseSilence(double now);

  // Slots of the worker free for a job of ours.
  int FreeSlots(const std::string& peer, const WorkerInfo& w) const;
  int64_t FreeSlots() const;
  // Free slots, one (peer, name) each, round-robin over the workers that take jobs at `now` (the
  // ones that lost fewest of our assignments first), at most `wanted`.
  std::vector<std::pair<std::string, std::string>> Slots(double now, size_t wanted) const;
  // What each worker that takes jobs at `now` has free for ours (its offer, less what our jobs
  // on it hold and the slots busy with jobs not ours), the ones that lost fewest of our
  // assignments first. Only the workers that had room when last heard or Touched are looked
  // at: a dispatch costs what has room, not 10,000 busy workers.
  // With `ahead`, the workers that could hold a short job waiting (Offer::ahead) too: only
  // asked when a short job is queued, so a fleet busy with long ones still costs nothing.
  std::vector<Offer> Offers(double now, bool ahead = false) const;
  // What `peer` holds of ours may have shrunk (a job of ours left it): its room is looked at.
  void Touch(const std::string& peer);
  // Each worker may hold `jobs` jobs of ours beyond its slots, waiting there (Offer::ahead).
  void SetJobsAhead(int jobs) { jobs_ahead_ = jobs; }
  // Whether a live worker that takes jobs declared the program.
  bool SomeWorkerHas(const std::string& program) const;
  // The most any live worker that takes jobs offers in all, each resource on its own (memory
  // -1 when one bounds none).
  Resources LargestOffer() const;
  // Whether some live worker that takes jobs offers `demand` in all (free or not).
  bool SomeWorkerOffers(const Resources& demand) const;

  // The worker's `count`th failure of a kind in a row (`what`: "jobs in a row failed"): at
  // flap_failures it gets no more work (logged once).
  void CountAgainst(WorkerInfo& w, int count, const char* what);
  // Whether the failure `f` of a job (of `algorithm`) counts toward setting the worker aside
  // (docs/reliability.md).
  static bool AgainstTheWorker(const wire::JobFinished& f, const std::string& algorithm,
                               WorkerInfo* worker);

 private:
  int flap_failures_;
  JobsOn jobs_on_;
  HeldOn held_on_;
  std::map<std::string, WorkerInfo> workers_;  // by routing id
  // The workers by when they were last heard, oldest first: TakeSilent reads only the silent
  // ones, so a round costs the same with 10,000 workers as with 10.
  std::set<std::pair<double, std::string>> by_last_seen_;
  // The workers with room for a job of ours when last heard or Touched (a superset of those
  // with room now: Offers looks again).
  std::set<std::string> with_room_;
  // The workers that could take a short job to wait there when last heard or Touched.
  std::set<std::string> with_room_ahead_;
  Resources FreeFor(const std::string& peer, const WorkerInfo& w) const;
  // The jobs `peer` may still take to wait there: jobs_ahead_ less those already beyond its
  // slots.
  int AheadFor(const std::string& peer, const WorkerInfo& w) const;
  int jobs_ahead_ = 0;
  // `w` (of `peer`) last heard at `now`.
  void SetLastSeen(const std::string& peer, WorkerInfo& w, double now);
};

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_FLEET_H_
