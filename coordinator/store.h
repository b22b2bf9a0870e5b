// Store: the results database, SQLite in WAL mode. The coordinator is its only writer; any number
// of readers (the sqlite3 shell, `mcsweep status --db`, `mcsweep results --db`) may read while it
// writes.
//
// Schema (documented in the README):
//   sweeps(id, name, algorithm, spec, spec_hash, jobs, episodes_per_job, created_at, status)
//        spec_hash: of the sweep's identity (CanonicalSpec; of the text before identities)
//   jobs(id, sweep_id, idx, params JSON, seed, status, attempts, worker, started_at,
//        finished_at, episodes, error, rung, reason)
//        status: queued|running|paused|done|failed|cancelled|stopped; rung: where a scheduler
//        paused or stopped it (1-based), reason: why it stopped
//   episodes(job_id, episode, total_reward, steps, reached_goal, epsilon, seconds, eval_reward)
//        PRIMARY KEY (job_id, episode)
//
// Writes go through prepared statements in explicit transactions opened with BEGIN IMMEDIATE, so
// a batch of episode rows costs one commit. Episode inserts ignore rows already stored, which
// makes a resent batch harmless. SQLite errors become Status values here and nowhere else.
// A Store is used by one thread at a time.
#ifndef MCSWEEP_COORDINATOR_STORE_H_
#define MCSWEEP_COORDINATOR_STORE_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/job_status.h"
#include "common/records.h"
#include "common/status.h"
#include "common/sweep_spec.h"
#include "proto/mcsweep.pb.h"

struct sqlite3;
struct sqlite3_stmt;

namespace mcsweep {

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

// A job as its sweep's scheduler sees it.
struct SweepJob {
  int64_t id = 0;
  int64_t index = 0;
  std::string params_json;
  JobStatus status = JobStatus::kQueued;
  int64_t episodes = 0;
};

// A stored sweep's file, as submitted.
struct StoredSweep {
  std::string name;
  std::string spec_text;
  int64_t episodes_per_job = 0;
  SweepStatus status = SweepStatus::kActive;
};

// A job as the store holds it.
// A job's episodes averaged over fixed-width buckets of episodes: bucket k holds episodes
// [k * width, (k + 1) * width). What a chart of a given pixel width needs, read in one query.
struct CurveBucket {
  int64_t job_id = 0;
  int64_t bucket = 0;
  int64_t count = 0;          // episodes stored in it (the last one may still be filling)
  double reward = 0;          // mean total reward
  double steps = 0;           // mean steps
  double eval = 0;            // mean of its greedy evaluations; NaN without one
};

struct JobRecord {
  JobDefinition job;
  JobStatus status = JobStatus::kQueued;
  int64_t attempts = 0;
  int64_t episodes_stored = 0;
  int64_t rung = 0;  // the last scheduler rung it reached: each one passed was a resume
};

class Store {
 public:
  // Opens (creating when `read_only` is false) the database at `path` (":memory:" works) and its
  // schema. Our databases are marked (application_id, user_version); another program's SQLite
  // file, or one that is not SQLite, is refused untouched (InvalidArgument naming it), and so is
  // a file we cannot write when `read_only` is false (IoError naming it).
  static StatusOr<std::unique_ptr<Store>> Open(const std::string& path, bool read_only = false);
  // IoError when the open file no longer has its name (deleted or moved), OK otherwise.
  Status CheckFileStillThere();
  ~Store();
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
  // Stores a sweep and all its jobs (queued) in one transaction; returns the sweep id and, when
  // `created` is given, fills it with the new jobs in expansion order.
  StatusOr<int64_t> CreateSweep(const NewSweep& sweep, const std::vector<JobSpec>& jobs,
                                std::vector<JobRecord>* created = nullptr);

  // Adds jobs (queued) to a sweep, after those it has, in one transaction; fills `created` as
  // CreateSweep does.
  Status AddJobs(int64_t sweep_id, const std::vector<JobSpec>& jobs,
                 std::vector<JobRecord>* created);
  // The sweeps still active (some job not ended, or jobs still to be added).
  StatusOr<std::vector<int64_t>> ActiveSweeps();

  // Jobs still to run (queued, running or paused), oldest first.
  StatusOr<std::vector<JobRecord>> UnfinishedJobs();
  StatusOr<JobRecord> GetJob(int64_t job_id);
  Status MarkRunning(int64_t job_id, const std::string& worker, int64_t attempt, double now);
  // Queued again with `attempts` started (fewer than before when a start is undone).
  Status MarkQueued(int64_t job_id, int64_t attempts);
  Status MarkFinished(int64_t job_id, JobStatus status, const std::string& error,
                      double now);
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

  // Per-sweep job counts; `sweep_id` 0 for all sweeps. NotFound for an unknown id.
  StatusOr<std::vector<SweepCounts>> Counts(int64_t sweep_id);
  // One row per job of the sweep, in expansion order, keeping only the jobs whose parameters
  // match every (key, value) of `where` (values that read as numbers compare as numbers). The
  // keys and values go to SQLite as bound parameters.
  StatusOr<std::vector<JobResult>> Results(
      int64_t sweep_id, const std::vector<std::pair<std::string, std::string>>& where = {});
  // The latest checkpoint of a job, after its first `episodes` episodes (replacing an older one).
  Status PutCheckpoint(int64_t job_id, int64_t episodes, const std::string& data, double now);
  // The job's checkpoint, or nullopt: (episodes, data).
  StatusOr<std::optional<std::pair<int64_t, std::string>>> GetCheckpoint(int64_t job_id);

  // Every job of the sweep, in expansion order.
  StatusOr<std::vector<SweepJob>> SweepJobs(int64_t sweep_id);
  // The sweep's file; NotFound for an unknown id.
  StatusOr<StoredSweep> GetSweep(int64_t sweep_id);
  // The job's mean total reward over episodes [from, to); nullopt when none is stored.
  StatusOr<std::optional<double>> MeanReward(int64_t job_id, int64_t from, int64_t to);
  // The job's last greedy evaluation before episode `to`; nullopt when none ran.
  StatusOr<std::optional<double>> LastEvaluation(int64_t job_id, int64_t to);

  // OK when the sweep exists; NotFound ("no sweep N") otherwise.
  Status CheckSweep(int64_t sweep_id);
  // Every episode of a job, in order.
  StatusOr<std::vector<EpisodeResult>> Episodes(int64_t job_id);
  // Up to `limit` episodes of a job from episode `from` on, in order. NotFound for an unknown
  // job.
  StatusOr<std::vector<EpisodeResult>> EpisodesPage(int64_t job_id, int64_t from, int64_t limit);
  // The sweep's episodes in buckets of `width` (>= 1), by job then bucket. With `from` given,
  // only those jobs (each a job of the sweep, or NotFound), from their bucket `from[job]` on:
  // what a chart that has the earlier buckets still lacks. NotFound for an unknown sweep.
  StatusOr<std::vector<CurveBucket>> Curves(int64_t sweep_id, int64_t width,
                                            const std::vector<std::pair<int64_t, int64_t>>& from);

  // For tests: `fail(operation)` is asked before every write call ("begin", "commit",
  // "create sweep", "mark running", "mark queued", "mark finished", "mark paused", "mark stopped",
  // "mark sweep cancelled", "insert episodes"); true makes that call fail as a locked database
  // does, writing nothing.
  void SetWriteFaultsForTesting(std::function<bool(std::string_view operation)> fail) {
    fail_ = std::move(fail);
  }

 private:
  explicit Store(sqlite3* db);
  Status Exec(const char* sql);
  Status Prepare(sqlite3_stmt** stmt, const char* sql);
  Status Error(const std::string& what) const;
  Status MarkOurs();
  // A job reached a final state: its checkpoint goes, and its sweep is done once none is left.
  Status Ended(int64_t job_id);
  // Inserts `jobs` (queued) from position `first_index` on, inside the caller's transaction.
  Status InsertJobs(int64_t sweep_id, int64_t first_index, const std::string& algorithm,
                    int64_t episodes, const std::vector<JobSpec>& jobs,
                    std::vector<JobRecord>* records);
  // IoError when the test hook fails `operation`, OK otherwise.
  Status Injected(std::string_view operation) const;

  sqlite3* db_;
  std::string path_;
  // The jobs table has rung and reason (written by this version, or upgraded; false only for an
  // older database opened read-only).
  bool scheduler_columns_ = true;
  sqlite3_stmt* insert_episode_ = nullptr;
  sqlite3_stmt* add_episode_count_ = nullptr;
  std::function<bool(std::string_view)> fail_;
};

// A 64-bit FNV-1a hash of `text`, as 16 hex digits.
std::string SpecHash(const std::string& text);

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_STORE_H_
