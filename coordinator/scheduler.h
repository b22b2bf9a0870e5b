// Scheduler: a sweep's early stopping, as pure functions of what the store holds.
//
// Each job pauses at rungs (episode counts) fixed by the sweep file: successive halving and
// asha at episodes / eta^k (k = s .. 1), hyperband likewise within its bracket, median at
// grace_episodes and every interval after. At a rung its worker stops, keeps a checkpoint and the
// job is paused; Decide() then promotes it (it runs to the next rung, from the checkpoint) or
// stops it for good.
//
// A group is a configuration with all its seeds (or, with per_job, one job): its value at a
// rung is its jobs' values of the sweep's objective there, aggregated over its seeds as the
// objective says (their mean by default), and its jobs go on or stop together.
//
// Deterministic kinds (median, successive_halving, hyperband) decide a rung only when it is
// complete: every group still in the bracket is paused there. Their decisions depend on nothing
// but the episodes, so a sweep stops the same jobs at the same episodes whatever the number and
// speed of its workers, and after a coordinator restart. Ties go to the lower job index.
// asha promotes a group as soon as it is in the top 1/eta of those that reached its rung so far
// and stops it once no other can reach the rung: faster, and dependent on arrival order.
//
// Hyperband puts each configuration in one bracket, drawn from a hash of the sweep's name and the
// configuration, in the proportions of Li et al. (bracket s has ceil((s_max + 1) / (s + 1) *
// eta^s) of every sum over brackets).
#ifndef MCSWEEP_COORDINATOR_SCHEDULER_H_
#define MCSWEEP_COORDINATOR_SCHEDULER_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/job_status.h"
#include "common/sweep_spec.h"
#include "coordinator/pause_policy.h"

namespace mcsweep {

class Scheduler : public PausePolicy {
 public:
  // `objective` is the sweep's; `sweep_name` seeds hyperband's brackets; `episodes` is every
  // job's.
  Scheduler(const SchedulerSpec& spec, const Objective& objective, std::string sweep_name,
            int64_t episodes);
  // Under several objectives (`objectives`, the first `objective`): a group's value at a rung is
  // one per objective, and groups rank as multi-objective ASHA ranks them (Schmucker et al.,
  // "Multi-objective Asynchronous Successive Halving", 2021, its NSGA-II selection): by
  // non-dominated front, then crowding distance. Halving, hyperband and ASHA promote the top
  // 1/eta so ranked; the median rule stops a group once at least half of the others that have
  // values at the rung dominate it (a run is stopped only when it is dominated by enough).
  Scheduler(const SchedulerSpec& spec, std::vector<Objective> objectives, std::string sweep_name,
            int64_t episodes);

  const SchedulerSpec& spec() const { return spec_; }
  const Objective& objective(size_t k = 0) const override { return objectives_.at(k); }
  int64_t window() const override { return spec_.window; }
  std::string Name() const override;
  int64_t episodes() const { return episodes_; }
  // Hyperband's bracket of a configuration (its parameters as JSON); 0 for the other kinds.
  int Bracket(const std::string& params_json) const;
  // The rungs of a configuration's bracket: ascending, each below episodes.
  const std::vector<int64_t>& Rungs(const std::string& params_json) const;
  // Where a job of this configuration that has `done` episodes pauses next: the first rung above
  // `done`, or 0 when it runs to the end.
  int64_t NextPause(const std::string& params_json, int64_t done) const override;
  // Which of the configuration's rungs (1-based) is at `episodes`; 0 when none is.
  int RungOf(const std::string& params_json, int64_t episodes) const override;

  struct Member {
    int64_t job_id = 0;
    int64_t index = 0;  // position in the sweep; ties go to the lower
    std::string params_json;
    // A job without a result (HasResult: a failed one) is left out of every group.
    JobStatus status = JobStatus::kQueued;
    int64_t episodes = 0;  // stored (for a paused job, its rung)

    bool paused() const { return status == JobStatus::kPaused; }
    bool final() const { return IsFinal(status); }
    bool active() const { return !paused() && !final(); }  // queued or running
  };
  struct Decision {
    int64_t job_id = 0;
    bool promote = false;
    int rung = 0;        // 1-based index of the rung decided
    std::string reason;  // for a stop: what ranked it out
  };
  // A job's value of the objective at `episode` (over its episodes before it), higher better
  // (negated for a minimised objective); nullopt ranks last.
  using MetricFn = std::function<std::optional<double>(int64_t job_id, int64_t episode)>;
  // The same of objective `k` (0: the first) of several.
  using ObjectivesFn =
      std::function<std::optional<double>(int64_t job_id, int64_t episode, size_t k)>;

  // What to do with the paused jobs among `members` (every job of the sweep) now.
  std::vector<Decision> Decide(const std::vector<Member>& members, const MetricFn& metric) const;
  std::vector<Decision> Decide(const std::vector<Member>& members,
                               const ObjectivesFn& metric) const;
  size_t objectives() const override { return objectives_.size(); }
  // Decide() on the sweep's jobs, its metric read through `reads`: promotions and stops.
  StatusOr<PauseOutcome> DecidePaused(int64_t sweep_id, const std::vector<SweepJob>& jobs,
                                      PauseReads& reads) override;

 private:
  struct Group;
  std::string GroupKey(const Member& m) const;
  void DecideRung(std::vector<Group>& groups, int64_t rung, int rung_index,
                  std::vector<Decision>* out) const;
  void DecideAsha(std::vector<Group>& groups, const std::vector<int64_t>& rungs,
                  const ObjectivesFn& metric, std::vector<Decision>* out) const;
  // A group's value of each objective at `rung` from its jobs in `jobs` (all paused ones, or
  // all), aggregated over seeds; none where a job has none.
  void ValueAt(Group& g, int64_t rung, bool paused_only, const ObjectivesFn& metric) const;
  // What Rank() ranks by, in words for a stop's reason.
  std::string RankText() const;
  // `groups` best first: by value (one objective), or by front then crowding (several).
  void Rank(std::vector<Group>& groups) const;

  SchedulerSpec spec_;
  Objective objective_;
  std::vector<Objective> objectives_;  // every one, the first `objective_`
  std::string sweep_name_;
  int64_t episodes_;
  std::vector<std::vector<int64_t>> bracket_rungs_;  // by bracket
  std::vector<double> bracket_cdf_;                  // hyperband: cumulative share of configs
};

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_SCHEDULER_H_
