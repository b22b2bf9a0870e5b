// SweepPlanner: what a sweep's file says beyond its first jobs, carried out between the
// coordinator's rounds. It proposes a search's later batches (TPE, MOTPE, NSGA-II), decides its
// jobs at their pauses through the sweep's PausePolicy (a scheduler's rungs or PBT's generations,
// coordinator/pause_policy.h), and drops the trained models its `models:` rule no longer keeps.
//
// It reads the store and changes jobs only through the JobTable, on the coordinator's thread, once
// a round's transitions are written (Round()); whatever it decides is in the JobTable before the
// round dispatches. A read or write of the store that fails is tried again in a later round.
#ifndef MCSWEEP_COORDINATOR_SWEEP_PLANNER_H_
#define MCSWEEP_COORDINATOR_SWEEP_PLANNER_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

#include "common/params.h"
#include "common/score.h"
#include "common/status.h"
#include "common/sweep_expansion.h"
#include "common/sweep_spec.h"
#include "common/tpe.h"
#include "coordinator/job_table.h"
#include "coordinator/pause_policy.h"
#include "coordinator/search_history.h"
#include "coordinator/store.h"

namespace mcsweep {

// A sweep's plan: what its file says beyond its jobs. Kept from its submit, or read back from the
// store after a restart.
struct SweepPlan {
  std::unique_ptr<PausePolicy> pauses;       // where its jobs pause and what happens there; or none
  std::vector<ParamScheduleSpec> schedules;  // parameters given a schedule
  std::optional<SweepSpec> search;           // a search (method: tpe, nsga2): its later batches
  std::string file;                          // its name, for messages
  ModelsRule models;                         // which trained agents it keeps
  Objective objective;                       // what ranks its jobs, everywhere
  std::string program;                       // algorithm: program: the program its jobs run
  double timeout_seconds = 0;                // and the longest silence of its output
  int64_t replayed = 0;        // jobs started again from episode 0 with episodes stored, since now
  int64_t max_concurrent = 0;  // its jobs running at once at most; 0: no limit
  bool pbt = false;            // population-based training: its members' generations are one run
  ResourcesSpec resources;     // what each of its jobs asks of its worker
};

struct PlannerOptions {
  // Refuses configurations a worker could not run (a search's proposals end the search).
  JobCheck check_job;
  // The most of the coordinator's time that decisions at pauses may take: after a round of them
  // that took over 1 ms the next waits (in real time) until this share holds. 0: no limit.
  double schedule_share = 0.1;
};

class SweepPlanner : private PauseReads {
 public:
  SweepPlanner(Store& store, JobTable& jobs, const AlgorithmParams& algorithms,
               PlannerOptions options, std::function<double()> clock);

  struct Submitted {
    int64_t sweep_id = 0;
    int64_t jobs = 0;       // its jobs, a search's later batches too
    bool existing = false;  // the same sweep (in whatever words) was there: nothing created
    // start_from: the earlier sweep's configurations it learns from, and those that did not
    // fit its space (`skip_note` says why the first did not).
    int64_t warm_trials = 0;
    int64_t warm_skipped = 0;
    std::string skip_note;
  };
  // A sweep file submitted (named `file`): stored with its first jobs queued, at most `max_jobs`
  // of them, and its plan kept; or, unless `force_new`, the stored sweep it is the same as.
  // InvalidArgument for a file that does not parse or expand (file, line, key); Internal when the
  // store failed.
  StatusOr<Submitted> Submit(const std::string& yaml, const std::string& file, bool force_new,
                             int64_t max_jobs);

  struct Extended {
    int64_t jobs = 0;   // its jobs in all, those still to be proposed too
    int64_t added = 0;  // configurations added
  };
  // A search (method random, tpe or nsga2) given `count` configurations in all, as if its file
  // had said so from the start: its stored file's count rewritten, a random search's new jobs
  // queued, a TPE search's batches proposed on from where it is. What it stores is exactly what a
  // sweep of that count from the start stores. Refused (InvalidArgument, saying why) for a grid,
  // PBT, a cancelled sweep, a smaller count (its own count changes nothing: an interrupted
  // extension resumes), over `max_jobs` jobs, a random search under a scheduler (its rungs rank
  // every configuration, so the new ones would have changed them), and a search whose last batch
  // the count cut short (the rest of it, proposed now, would learn from it). NotFound for no such
  // sweep; Internal when the store failed.
  StatusOr<Extended> Extend(int64_t sweep_id, int64_t count, int64_t max_jobs);
  struct Updated {
    std::vector<std::string> changes;  // what changed, a line each; none when nothing did
    int64_t jobs = 0;                  // its jobs in all
  };
  // A sweep's limits changed while it runs: its `max_concurrent` (0: none) written into its
  // stored file (no part of its identity) and in force from the next dispatch; its `count` as
  // Extend gives it. Refused as Extend refuses, and for a sweep that has ended (done or
  // cancelled) when only max_concurrent is given. NotFound for no such sweep.
  StatusOr<Updated> Update(int64_t sweep_id, std::optional<int64_t> max_concurrent,
                           std::optional<int64_t> count, int64_t max_jobs);
  // A sweep just created from `spec` (its file named `file`, `episodes` per job).
  void SetPlan(int64_t sweep_id, const SweepSpec& spec, const std::string& file, int64_t episodes);
  // The sweep's plan, read back from its stored file the first time after a restart (a file
  // that no longer parses gives an empty plan: its jobs run to the end).
  SweepPlan& PlanOf(int64_t sweep_id);
  const PausePolicy* PausesOf(int64_t sweep_id) { return PlanOf(sweep_id).pauses.get(); }

  // After a restart: the active sweeps' searches are looked at, and their models ranked again
  // once they have nothing running.
  Status Recover();
  // A search's jobs came back (a cancelled sweep resumed): it may have batches to propose.
  void Resumed(int64_t sweep_id);
  // A job of the sweep ended with a model of `bytes` to store: counted toward its next pruning.
  void ModelStored(int64_t sweep_id, int64_t bytes);

  // One round's decisions, in order: the pauses of the sweeps where something changed, the
  // searches' next batches, the models the rules no longer keep.
  void Round();

  // The schedule's changes of a job's parameters, for its assignment.
  void AddParamChanges(const Job& job, wire::JobAssignment* a);

 private:
  // The decisions at pauses of the sweeps where something changed (throttled, see
  // PlannerOptions::schedule_share).
  void Schedule();
  // A sweep's decision applied: the store first, then its jobs. False when the store could not
  // be written (decided again later).
  bool Apply(int64_t sweep_id, const PausePolicy& policy, const PauseOutcome& outcome);
  // TPE searches whose every job has ended get their next batch, proposed from the scores.
  void ProposeBatches();
  // The scored configurations of a search's jobs (every one ended), as its next batch learns
  // from them: what it started from first, then `own` (its own, also put there); an error when
  // the store could not be read.
  StatusOr<std::vector<TpeTrial>> SearchHistory(int64_t sweep_id, const std::vector<SweepJob>& jobs,
                                                const SweepSpec& spec, std::vector<TpeTrial>* own);
  // Drops the models the sweeps' `models:` rules no longer keep (common/model_retention.h):
  // for a sweep with nothing left running, and for one that stored kPruneEvery models (or
  // kPruneEveryBytes of them) since.
  void PruneModels();
  // `jobs` (the sweep's) as ModelsToDrop ranks them: the ended ones with their scores.
  StatusOr<std::vector<JobResult>> EndedScores(int64_t sweep_id, const std::vector<SweepJob>& jobs);
  // The jobs of the sweep ModelsToDrop ranks to judge the models `kept` (job ids): every job of
  // a small sweep (or a PBT one, whose members change parameters); of a large one, the jobs of
  // the configurations that have a model kept, found by ConfigIndex. Ranked among those
  // configurations alone, a model is dropped only where ranking the whole sweep drops it too;
  // a configuration with no model (a program's without artifact) that ranks above may leave
  // more kept than the rule says.
  StatusOr<std::vector<SweepJob>> JobsToRank(int64_t sweep_id, const std::vector<int64_t>& kept);

  // PauseReads, for the policy being decided (`deciding_`): a job's metric at a pause, cached
  // (the episodes before a pause never change once stored).
  StatusOr<std::optional<double>> Metric(int64_t job_id, int64_t episode, size_t k) override;
  StatusOr<PbtStored> ReadPbt(int64_t sweep_id, bool asynchronous) override;

  Store& store_;
  JobTable& jobs_;
  const AlgorithmParams& algorithms_;
  PlannerOptions options_;
  std::function<double()> clock_;

  std::map<int64_t, SweepPlan> plans_;  // by sweep
  std::set<int64_t> to_schedule_;       // sweeps to decide on
  std::set<int64_t> to_propose_;        // searches to look at
  double next_schedule_ = 0;            // clock_() seconds; not before (see Schedule)
  const PausePolicy* deciding_ = nullptr;
  // (job, episode, objective): its oriented value there.
  std::map<std::tuple<int64_t, int64_t, size_t>, std::optional<double>> metrics_;
  // Sweeps' models stored since their last pruning: how many, and their bytes.
  std::map<int64_t, std::pair<int64_t, int64_t>> models_added_;
  // Their ended jobs' scores by the first objective, what ModelsToDrop ranks by
  // (ResultsReader::FinalScores), read once: an ended job's never change. By sweep, then job;
  // a sweep's go when it has nothing left running.
  std::map<int64_t, std::map<int64_t, std::vector<double>>> ended_scores_;
  // A large sweep's jobs by configuration (the hash of their parameters' text), read once:
  // pruning its models reads the configurations with a model kept, not its million jobs.
  // Rebuilt when the sweep gains jobs.
  struct ConfigIndex {
    std::vector<std::pair<int64_t, uint64_t>> config_of;  // (job id, configuration), by id
    std::unordered_map<uint64_t, std::vector<int64_t>> jobs_of;
  };
  std::map<int64_t, ConfigIndex> config_index_;
  int64_t last_ranked_ = 0;  // jobs the last pruning ranked

 public:
  // Jobs the last pruning ranked (what it cost).
  int64_t last_ranked() const { return last_ranked_; }
};

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_SWEEP_PLANNER_H_
