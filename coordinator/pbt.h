// Pbt: population-based training's decisions (SweepSpec::pbt), as pure functions of what the
// store holds, the way coordinator/scheduler.h decides its rungs.
//
// A member is a configuration with every seed (jobs index / seeds .. + seeds - 1, as the sweep
// expanded them). Every job pauses at each multiple of the interval below its episodes, keeping
// its checkpoint. Once every job not ended is paused at generation g's episode, g is decided:
// the members still whole (none of their jobs ended) are ranked by their score there (the mean
// over their seeds; none ranks last; ties to the lower member); each of the bottom quantile, in
// member order, draws a member of the top quantile, takes its state seed by seed (its job of the
// same seed) and its parameters, each mutation then resampled or perturbed. Random draws come
// from Rng(seed of the sweep and g): the same stored episodes give the same decisions, whatever
// the workers and after a coordinator's restart. A generation already stored is not decided
// again: its jobs are only sent on.
//
// Asynchronous (pbt.synchronous: false): a member is decided as soon as every job of it not
// ended waits at a generation, ranked among the members that have reached that generation's
// episode by then (its own score and theirs there); when in their bottom quantile, it takes the
// state of one of their top quantile there: each decided job's state at its generation is held
// until every member not ended has been decided past it (Store::PutPbtGeneration). Draws come
// from Rng(the sweep's seed, g, the member): the decisions depend on which members arrived
// first, so they are not replayable, but a member's line, the states it took at the episodes it
// took them, is.
#ifndef MCSWEEP_COORDINATOR_PBT_H_
#define MCSWEEP_COORDINATOR_PBT_H_

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "common/database/results_reader.h"
#include "common/job_status.h"
#include "common/params.h"
#include "common/status.h"
#include "common/sweep_spec.h"
#include "coordinator/pause_policy.h"

namespace mcsweep {

class Pbt : public PausePolicy {
 public:
  // Precondition: `spec.pbt` is set; `params` are its algorithm's declarations.
  Pbt(const SweepSpec& spec, std::vector<ParamSpec> params, int64_t episodes);

  const PbtSpec& spec() const { return pbt_; }
  const Objective& objective() const { return spec_.objective; }

  // As a PausePolicy: its jobs pause at every generation's episode (RungOf: the generation), and
  // its members are ranked by the sweep's objective over the last pbt.window episodes.
  int RungOf(const std::string& params_json, int64_t episodes) const override;
  int64_t NextPause(const std::string& params_json, int64_t done) const override;
  size_t objectives() const override { return 1; }
  const Objective& objective(size_t) const override { return spec_.objective; }
  int64_t window() const override { return pbt_.window; }
  std::string Name() const override { return "PBT"; }
  bool HoldsStates() const override { return !pbt_.synchronous; }
  // Decide() on what the store holds. Before it, a paused job whose generation is not decided
  // and whose state there is not stored (a crash lost the checkpoint its pause came with) would
  // give none there, so the decision would hang on what a crash kept: it is run again from its
  // last state to pause there with it (once a job and generation), and nothing else is decided
  // this time.
  StatusOr<PauseOutcome> DecidePaused(int64_t sweep_id, const std::vector<SweepJob>& jobs,
                                      PauseReads& reads) override;
  int64_t seeds() const { return seeds_; }
  // Generation g's episode: g x interval (g >= 1 is below episodes).
  int64_t EpisodeOf(int64_t generation) const { return generation * pbt_.interval; }
  // The generations a job goes through: those whose episode is below its episodes.
  int64_t Generations() const { return (episodes_ - 1) / pbt_.interval; }

  struct Job {
    int64_t job_id = 0;
    int64_t index = 0;  // in the sweep: member index x seeds + seed position
    std::string params_json;
    JobStatus status = JobStatus::kQueued;
    int64_t episodes = 0;  // stored (a paused job's: its generation's episode)
    // The episodes its checkpoint holds its state after; -1: none. A paused job's state can be
    // copied when it holds its `episodes`.
    int64_t state_episodes = -1;
    // Asynchronous: the episodes at which its state is held for members that arrive later, and
    // the generations at which it took another's state (it gives none there: a donor's state is
    // its own line's, so that a member's line is a chain of jobs).
    std::vector<int64_t> held;
    std::vector<int64_t> took;
  };
  // A job's metric at `episode` (over the episodes before it); nullopt ranks last.
  using MetricFn = std::function<std::optional<double>(int64_t job_id, int64_t episode)>;

  struct Decision {
    // Lineage steps to store, in one transaction with the parameters and checkpoints they
    // change: every paused job's at the generation decided (and, before the first, each job's
    // generation 0).
    std::vector<LineageStep> steps;
    // The paused jobs that go on once the steps are stored (or were already).
    std::vector<int64_t> resume;
    int64_t generation = 0;  // the (last) generation decided
    int exploited = 0;       // members that took another's state
    // Asynchronous: the held states below this episode are needed no more (every job not
    // ended has been decided past them).
    int64_t drop_held_before = 0;
  };
  // What to decide now, given `jobs` (every job of the sweep) and the generation each job's
  // lineage has reached in the store (`stored`, by job id; absent: none). nullopt: nothing yet.
  // InvalidArgument when a job's parameters no longer read back (a bug or a foreign edit).
  StatusOr<std::optional<Decision>> Decide(int64_t sweep_id, const std::vector<Job>& jobs,
                                           const std::map<int64_t, int64_t>& stored,
                                           const MetricFn& metric) const;

  // `params` with each mutation resampled (probability resample_probability) or perturbed,
  // drawing from `rng`. Exposed for tests.
  StatusOr<std::string> Explore(const std::string& params_json, class Rng& rng) const;

 private:
  using Result = StatusOr<std::optional<Decision>>;
  Result DecideTogether(int64_t sweep_id, const std::vector<Job>& jobs,
                        const std::map<int64_t, int64_t>& stored, const MetricFn& metric) const;
  Result DecideAsOneArrives(int64_t sweep_id, const std::vector<Job>& jobs,
                            const std::map<int64_t, int64_t>& stored, const MetricFn& metric) const;

  // The paused jobs sent to regain a state, as (job, episodes): once each.
  std::vector<PauseOutcome::Rerun> RegainStates(const std::vector<Job>& members,
                                                const std::map<int64_t, int64_t>& reached);
  std::set<std::pair<int64_t, int64_t>> regained_;

  SweepSpec spec_;
  PbtSpec pbt_;
  std::vector<ParamSpec> params_;
  int64_t episodes_;
  int64_t seeds_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_PBT_H_
