// Store: the coordinator's writer of the results database (SQLite in WAL mode; `mcsweep evaluate`
// writes its evaluations beside it, client/agents/evaluation_store.h). It is the
// read model (common/database/results_reader.h) with the write path added: sweeps and their jobs
// created, each job's state changes, episodes inserted, checkpoints kept. Any number of readers
// (the sqlite3 shell, `mcsweep status --db`, the dashboard) may read while it writes.
//
// The schema and its upgrades are coordinator/store_schema.cc's; docs/database.md documents it:
//   sweeps(id, name, algorithm, spec, spec_hash, jobs, episodes_per_job, created_at, status)
//   jobs(id, sweep_id, idx, params, seed, status, attempts, worker, started_at, finished_at,
//        episodes, error, rung, reason)
//   episode_blocks(job_id, first_episode, episodes, total_reward, steps, reached_goal, epsilon,
//                  seconds, eval_reward, metrics): a job's episodes a run at a time
//                  (common/database/episode_blocks.h), and the views episodes and
//                  episode_metrics of one row an episode
//   checkpoints(job_id, episodes, data, saved_at): a job's latest, until it ends
//   pbt_lineage(sweep_id, job_id, generation, episode, member, parent_job_id, parent_member,
//               params, score): population-based training's decisions
//   models(job_id, episodes, data, saved_at): a job's trained agent, as its `models:` rule keeps
//   evaluations, evaluation_episodes: what `mcsweep evaluate` measured of stored models
//   objectives(sweep_id, position, kind, metric, mode, last_episodes, over_seeds): what ranks a
//   sweep, and the job_scores view of each job's value (common/database/objective_sql.h)
//
// Writes go through prepared statements in explicit transactions opened with BEGIN IMMEDIATE, so
// a round of episode batches costs one commit, and a batch one row. Episode inserts skip what is
// stored already, which makes a resent batch harmless. The WAL is checkpointed from a thread of
// its own (coordinator/wal_checkpointer.h). SQLite errors become Status values, as in the read
// model's and the database file's code (common/database/). A Store is used by one thread at a time.
#ifndef MCSWEEP_COORDINATOR_STORE_H_
#define MCSWEEP_COORDINATOR_STORE_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/database/episode_blocks.h"
#include "common/database/results_reader.h"
#include "common/job_status.h"
#include "common/records.h"
#include "common/status.h"
#include "common/sweep_expansion.h"
#include "common/sweep_spec.h"
#include "coordinator/wal_checkpointer.h"
#include "proto/mcsweep.pb.h"

struct sqlite3;
struct sqlite3_stmt;

namespace mcsweep {

// A configuration an earlier sweep scored, as a search started from it learns from it: its
// parameters, and its score by each of this sweep's objectives (NaN where it has none).
struct WarmTrial {
  std::string params_json;
  std::vector<double> scores;
};

struct NewSweep {
  std::string name;
  std::string algorithm;
  std::string spec_text;
  int64_t episodes_per_job = 0;
  double created_at = 0;
  // All the jobs it will have, when more than it starts with (a TPE search adds its batches as
  // the earlier ones end); 0: the jobs given.
  int64_t planned_jobs = 0;
  // Its meaning (CanonicalSpec): spec_hash is this one's hash; empty: the text's.
  std::string identity;
  // What ranks it (its file's); none stores the default, reward over 100 episodes.
  std::vector<Objective> objectives;
  // A TPE search's history from an earlier sweep (`start_from:`).
  std::vector<WarmTrial> warm;
};

// What a job runs: fixed when its sweep is stored.
struct JobDefinition {
  int64_t id = 0;
  int64_t sweep_id = 0;
  std::string algorithm;
  std::string params_json;
  uint64_t seed = 0;
  int64_t episodes = 0;  // the sweep's episodes per job
};

struct JobRecord {
  JobDefinition job;
  JobStatus status = JobStatus::kQueued;
  int64_t attempts = 0;
  int64_t episodes_stored = 0;
  int64_t rung = 0;        // the last scheduler rung it reached: each one passed was a resume
  int64_t retry_base = 0;  // its attempts when it was last retried (job_retries): spent before
};

// Jobs just stored, queued and never started: a sweep's ids in expansion order.
struct QueuedJobs {
  int64_t sweep_id = 0;
  int64_t episodes = 0;  // each one's, its sweep's
  std::vector<int64_t> ids;
};

class Store : public ResultsReader {
 public:
  // Opens or creates the database at `path` (":memory:" works) with its schema, upgrading an
  // older one. A file that is not ours is refused untouched (OpenDatabaseFile), and so is one we
  // cannot write (IoError naming it).
  static StatusOr<std::unique_ptr<Store>> Open(const std::string& path);
  // IoError when the open file no longer has its name (deleted or moved), OK otherwise.
  Status CheckFileStillThere();
  ~Store() override;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // Transactions: Begin() takes the write lock (BEGIN IMMEDIATE), retrying while another
  // connection holds it.
  Status Begin();
  Status Commit();
  void Rollback();

  // The first sweep stored with this text or, by `identity_of` (a stored text's identity; empty
  // when it no longer parses), this identity; 0 when none. Sweeps stored before identities
  // were hashed are found by their text alone.
  StatusOr<int64_t> FindSweep(const std::string& spec_text, const std::string& identity,
                              const std::function<std::string(const std::string&)>& identity_of);
  // A cancelled sweep active again: its cancelled jobs queued again (their episodes and
  // checkpoints kept), in one transaction; returns them. None when nothing of it was cancelled.
  StatusOr<std::vector<JobRecord>> ResumeCancelled(int64_t sweep_id);
  // Failed jobs of `sweep_id` queued again from episode 0 (`job_ids`, or all its failed ones when
  // empty), in one transaction: each one's attempts, episodes and error kept in job_retries, its
  // episodes, metrics, checkpoint and model dropped, and the sweep active again; returns them
  // (attempts renewed from `retry_base`). InvalidArgument, nothing changed, for a job that is not
  // the sweep's or has not failed (saying which and what it is).
  StatusOr<std::vector<JobRecord>> RetryFailed(int64_t sweep_id,
                                               const std::vector<int64_t>& job_ids, double now);
  // Stores a sweep and all its jobs (queued) in one transaction; returns the sweep id and, when
  // `created` is given, fills it with the new jobs' ids in expansion order.
  StatusOr<int64_t> CreateSweep(const NewSweep& sweep, const std::vector<JobSpec>& jobs,
                                QueuedJobs* created = nullptr);

  // Adds jobs (queued) to a sweep, after those it has, in one transaction; fills `created` as
  // CreateSweep does.
  Status AddJobs(int64_t sweep_id, const std::vector<JobSpec>& jobs, QueuedJobs* created);
  // A search given more configurations (`mcsweep extend`): its stored file, identity and planned
  // jobs become those of `spec_text` (the same file with the larger count), it is active again,
  // and `jobs` (a random search's new configurations; none for a TPE search, whose batches come
  // later) are added after those it has; one transaction. Fills `created` as CreateSweep does.
  Status ExtendSweep(int64_t sweep_id, const std::string& spec_text, const std::string& identity,
                     int64_t planned_jobs, const std::vector<JobSpec>& jobs, QueuedJobs* created);
  // The sweep's stored file replaced by `spec_text`, of the same identity (a limit changed).
  Status SetSpecText(int64_t sweep_id, const std::string& spec_text);
  // The history a search started from (NewSweep::warm), in order; none for most sweeps.
  StatusOr<std::vector<WarmTrial>> WarmTrials(int64_t sweep_id);
  // A search its budget ended, for `reason`: it plans no more jobs than it has, and is done once
  // they have ended; one transaction. Again for the same sweep: nothing changes.
  Status EndSearch(int64_t sweep_id, const std::string& reason, double now);
  // The sweeps still active (some job not ended, or jobs still to be added).
  StatusOr<std::vector<int64_t>> ActiveSweeps();

  // Jobs still to run (queued, running or paused), oldest first.
  StatusOr<std::vector<JobRecord>> UnfinishedJobs();
  // The jobs of `ids` (queued ones the table holds by id only), in that order; NotFound naming
  // the first that is not stored.
  StatusOr<std::vector<JobRecord>> JobRecords(const std::vector<int64_t>& ids);
  // Every job of `sweep_id` the store holds queued, cancelled at `now` (its sweep's cancel: the
  // jobs never started; those that ran are written one by one).
  Status CancelQueued(int64_t sweep_id, double now);
  StatusOr<JobRecord> GetJob(int64_t job_id);
  // Where `job_id` runs now (job_devices), in words.
  Status SetDevices(int64_t job_id, const std::string& devices);
  Status MarkRunning(int64_t job_id, const std::string& worker, int64_t attempt, double now);
  // Queued again with `attempts` started (fewer than before when a start is undone).
  Status MarkQueued(int64_t job_id, int64_t attempts);
  Status MarkFinished(int64_t job_id, JobStatus status, const std::string& error, double now);
  // Paused by its scheduler at rung `rung` (1-based), its checkpoint kept. A paused or stopped
  // job keeps the name of the worker that ran it last, as a done one does.
  Status MarkPaused(int64_t job_id, int rung);
  // Stopped by its scheduler at rung `rung`, for `reason`: final, its checkpoint dropped.
  Status MarkStopped(int64_t job_id, int rung, const std::string& reason, double now);
  // The sweep is cancelled (if it was active); its jobs are the caller's to end.
  Status MarkSweepCancelled(int64_t sweep_id);

  // Inserts episode rows of `job_id` (inside the caller's transaction), skipping episodes
  // already stored, and returns how many were new.
  StatusOr<int64_t> InsertEpisodes(int64_t job_id, const std::vector<EpisodeResult>& rows);

  // The latest checkpoint of a job, after its first `episodes` episodes (replacing an older one).
  Status PutCheckpoint(int64_t job_id, int64_t episodes, const std::string& data, double now);
  // The job's checkpoint, or nullopt: (episodes, data).
  StatusOr<std::optional<std::pair<int64_t, std::string>>> GetCheckpoint(int64_t job_id);

  // The episodes after which each job of the sweep has its checkpoint, by job id.
  StatusOr<std::map<int64_t, int64_t>> CheckpointEpisodes(int64_t sweep_id);
  // A population-based training generation (coordinator/pbt.h), in one transaction: its lineage
  // steps stored (one already there is kept), and for each step that takes another job's state,
  // the job's parameters set to the step's and the parent's checkpoint copied to it.
  // InvalidArgument, with nothing written, when a parent has no checkpoint at the step's episode.
  // Asynchronous PBT (`held`): the parent's state is taken from its checkpoint or from the
  // states held for it, the state at its episode of each step's job that kept its own is held
  // (pbt_states) for members that arrive later, and the held states at episodes below
  // `drop_before` are dropped.
  struct HeldStates {
    int64_t sweep_id = 0;
    int64_t drop_before = 0;
  };
  Status PutPbtGeneration(const std::vector<LineageStep>& steps, double now,
                          std::optional<HeldStates> held = std::nullopt);
  // The episodes of the states held for each job of the sweep, by job id.
  StatusOr<std::map<int64_t, std::vector<int64_t>>> HeldPbtStates(int64_t sweep_id);
  // The generations at which each job of the sweep took another's state, by job id.
  StatusOr<std::map<int64_t, std::vector<int64_t>>> PbtTakes(int64_t sweep_id);
  // Every state held for the sweep dropped (once it has ended).
  Status DropHeldPbtStates(int64_t sweep_id);
  // The highest generation of each job's stored lineage, by job id (absent: none).
  StatusOr<std::map<int64_t, int64_t>> LineageReached(int64_t sweep_id);

  // The job's trained model, after `episodes` training episodes (replacing an earlier one, as
  // a job paused at a rung has).
  Status PutModel(int64_t job_id, int64_t episodes, const std::string& data, double now);
  // Drops the models of `job_ids` (the sweep's `models:` rule keeps them no longer), in one
  // transaction.
  Status DropModels(const std::vector<int64_t>& job_ids);

  // For tests: `fail(operation)` is asked before every write call ("begin", "commit",
  // "create sweep", "mark running", "mark queued", "mark finished", "mark paused", "mark stopped",
  // "mark sweep cancelled", "insert episodes", "put model", "put pbt generation"); true makes that
  // call fail as a locked database does, writing nothing.
  void SetWriteFaultsForTesting(std::function<bool(std::string_view operation)> fail) {
    fail_ = std::move(fail);
  }

 private:
  Store(sqlite3* db, std::string path, bool scheduler_columns);
  Status Exec(const char* sql);
  Status Prepare(sqlite3_stmt** stmt, const char* sql);
  Status MarkOurs();
  // Version 1's jobs table rebuilt as version 2's, in one transaction.
  Status UpgradeFrom1();
  // The job_counts table and its triggers, counted from the jobs there are, where missing.
  Status AddJobCounts();
  // Version 7's columns of an ended job's results, added to an older jobs table (NULL: none
  // kept, computed when read).
  Status AddSummaryColumns();
  // A job reached a final state: its checkpoint goes (unless `keep_checkpoint`: a cancelled job
  // resumes from it), and its sweep is done once none is left.
  Status Ended(int64_t job_id, bool keep_checkpoint = false);
  // Inserts the sweep's objectives (none: the default one), inside the caller's transaction.
  Status InsertObjectives(int64_t sweep_id, const std::vector<Objective>& objectives);
  // Inserts the history a search started from, inside the caller's transaction.
  Status InsertWarmTrials(int64_t sweep_id, const std::vector<WarmTrial>& trials);
  // Inserts `jobs` (queued) from position `first_index` on, inside the caller's transaction;
  // their ids are appended to `created`.
  Status InsertJobs(int64_t sweep_id, int64_t first_index, const std::vector<JobSpec>& jobs,
                    QueuedJobs* created);
  // IoError when the test hook fails `operation`, OK otherwise.
  Status Injected(std::string_view operation) const;

  // Stores the episodes of `rows` (consecutive indices) not stored yet, in blocks; returns how
  // many were new.
  StatusOr<int64_t> InsertRun(int64_t job_id, const EpisodeResult* rows, size_t n);
  // Every stored episode table of an older file (episodes, episode_metrics) rewritten as
  // episode_blocks and its views, in one transaction.
  Status UpgradeToBlocks();
  // insert_block_ and blocks_before_, once the table is there.
  Status PrepareBlockStatements();

  sqlite3_stmt* insert_block_ = nullptr;
  // The stored blocks of a job from the last to start at or before an episode, newest first:
  // those a run may overlap.
  sqlite3_stmt* blocks_before_ = nullptr;
  sqlite3_stmt* add_episode_count_ = nullptr;
  EpisodeBlockText block_text_;  // reused: a batch's columns are written into the same buffers
  // Checkpoints the WAL beside the writer (none for an in-memory database).
  std::unique_ptr<WalCheckpointer> checkpointer_;
  std::function<bool(std::string_view)> fail_;
};

// A 64-bit FNV-1a hash of `text`, as 16 hex digits.
std::string SpecHash(const std::string& text);

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_STORE_H_
