// PausePolicy: where a sweep's jobs pause, and what happens to them there. The one interface the
// sweep planner (coordinator/sweep_planner.h) drives: a Scheduler's rungs, where a job goes on or
// stops for good (coordinator/scheduler.h), and population-based training's generations, where
// a member may take a better one's state and parameters before it goes on (coordinator/pbt.h).
//
// A policy decides from what the store holds, read through PauseReads, and says what to do in a
// PauseOutcome; the planner applies it (the store first, then the jobs' states). A read that
// fails leaves the decision for a later round.
#ifndef MCSWEEP_COORDINATOR_PAUSE_POLICY_H_
#define MCSWEEP_COORDINATOR_PAUSE_POLICY_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/database/results_reader.h"
#include "common/objective.h"
#include "common/status.h"

namespace mcsweep {

// What the store holds of a PBT sweep's states and lineage, by job id.
struct PbtStored {
  std::map<int64_t, int64_t> checkpoint_episodes;  // the episodes each job's checkpoint is after
  std::map<int64_t, int64_t> reached;              // the generation its lineage has reached
  // Asynchronous only (empty otherwise): the episodes of the states held for later members, and
  // the generations at which each job took another's state.
  std::map<int64_t, std::vector<int64_t>> held, took;
};

// What a policy reads to decide: the planner's, over the store.
class PauseReads {
 public:
  virtual ~PauseReads() = default;
  // A job's value of the policy's objective `k` at `episode` (over its episodes before it,
  // higher better: a minimised objective's negated); nullopt when it has none. Not OK: the store
  // could not be read now.
  virtual StatusOr<std::optional<double>> Metric(int64_t job_id, int64_t episode, size_t k) = 0;
  // The checkpoints and lineage of sweep `sweep_id`; `asynchronous` reads the held states and
  // takes too.
  virtual StatusOr<PbtStored> ReadPbt(int64_t sweep_id, bool asynchronous) = 0;
};

// What to do with a sweep's paused jobs, applied in this order.
struct PauseOutcome {
  // Lineage steps to store (in one transaction with what they change), before any job goes on;
  // with `drop_held_before` > 0, the held states below that episode go in the same transaction.
  std::vector<LineageStep> steps;
  bool hold_states = false;  // asynchronous PBT: the steps' states are held for later members
  int64_t drop_held_before = 0;
  std::string note;             // said once the steps are stored
  bool note_is_detail = false;  // said at debug level (one per member, not per generation)
  // Jobs that go on to their next pause.
  std::vector<int64_t> promote;
  // Jobs queued to run again to the pause they are at (a paused job whose state there a crash
  // lost), and why (for the log).
  struct Rerun {
    int64_t job_id = 0;
    std::string why;
  };
  std::vector<Rerun> rerun;
  struct Stop {
    int64_t job_id = 0;
    int rung = 0;        // 1-based
    std::string reason;  // what ranked it out (jobs.reason)
  };
  std::vector<Stop> stop;
};

class PausePolicy {
 public:
  virtual ~PausePolicy() = default;
  // Which pause (1-based) a job of these parameters is at after `episodes`; 0 when none is there.
  virtual int RungOf(const std::string& params_json, int64_t episodes) const = 0;
  // Where a job of these parameters that has `done` episodes pauses next; 0 when it runs to the
  // end.
  virtual int64_t NextPause(const std::string& params_json, int64_t done) const = 0;
  // The objectives its decisions rank by (k < objectives()), and the episodes before a pause
  // their value is taken over.
  virtual size_t objectives() const = 0;
  virtual const Objective& objective(size_t k) const = 0;
  virtual int64_t window() const = 0;
  // What it is, for the log ("median scheduler", "PBT").
  virtual std::string Name() const = 0;
  // What to do now with the paused jobs among `jobs` (every job of sweep `sweep_id`, none of
  // them all ended). Unavailable when a read failed: decided again later. Another error: the
  // sweep cannot be decided (its jobs stay paused; logged).
  virtual StatusOr<PauseOutcome> DecidePaused(int64_t sweep_id, const std::vector<SweepJob>& jobs,
                                              PauseReads& reads) = 0;
  // Whether it holds jobs' states in the store for later decisions (asynchronous PBT), to be
  // dropped once the sweep is over.
  virtual bool HoldsStates() const { return false; }
};

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_PAUSE_POLICY_H_
