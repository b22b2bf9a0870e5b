// The results database's schema, its upgrade from older versions, and opening it for writing.
#include <sqlite3.h>

#include <string>

#include "common/database/database_file.h"
#include "common/database/objective_sql.h"
#include "common/database/statement.h"
#include "coordinator/store.h"

namespace mcsweep {
namespace {

// The jobs table's columns, in the schema and in the upgrade from version 1.
constexpr const char* kJobsTable = R"sql((
  id INTEGER PRIMARY KEY,
  sweep_id INTEGER NOT NULL REFERENCES sweeps(id),
  idx INTEGER NOT NULL,
  params TEXT NOT NULL,
  seed INTEGER NOT NULL,
  status TEXT NOT NULL DEFAULT %QUEUED%
    CHECK (status IN %JOB_STATUSES%),
  attempts INTEGER NOT NULL DEFAULT 0,
  worker TEXT,
  started_at REAL,
  finished_at REAL,
  episodes INTEGER NOT NULL DEFAULT 0,
  error TEXT,
  rung INTEGER,
  reason TEXT,
  last100_mean REAL,
  best_reward REAL,
  total_seconds REAL,
  last_eval REAL,
  UNIQUE (sweep_id, idx)
))sql";

// Version 7's columns, added to an older jobs table: what results reads of an ended job
// (Store::kKeepResults), NULL until it ends.
constexpr const char* kSummaryColumns = R"sql(
ALTER TABLE jobs ADD COLUMN last100_mean REAL;
ALTER TABLE jobs ADD COLUMN best_reward REAL;
ALTER TABLE jobs ADD COLUMN total_seconds REAL;
ALTER TABLE jobs ADD COLUMN last_eval REAL;
)sql";

constexpr const char* kSchemaTemplate = R"sql(
CREATE TABLE IF NOT EXISTS sweeps (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL,
  algorithm TEXT NOT NULL,
  spec TEXT NOT NULL,
  spec_hash TEXT NOT NULL,
  jobs INTEGER NOT NULL,
  episodes_per_job INTEGER NOT NULL,
  created_at REAL NOT NULL,
  status TEXT NOT NULL DEFAULT %ACTIVE%
);
CREATE INDEX IF NOT EXISTS sweeps_by_hash ON sweeps(spec_hash);
CREATE TABLE IF NOT EXISTS jobs %JOBS%;
CREATE INDEX IF NOT EXISTS jobs_by_status ON jobs(status, id);
-- Whether a sweep still has a job to run, asked at every job's end: a seek, not a walk over the
-- sweep's jobs in order (which grew with every job done: quadratic in a 100,000-job sweep).
CREATE INDEX IF NOT EXISTS jobs_by_sweep_status ON jobs(sweep_id, status);
-- Population-based training's decisions: from `episode` on (generation x interval), job_id
-- trains with `params` from the state of parent_job_id (itself when it kept its own; NULL at
-- generation 0); `score` is its member's at the decision.
CREATE TABLE IF NOT EXISTS pbt_lineage (
  sweep_id INTEGER NOT NULL REFERENCES sweeps(id),
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  generation INTEGER NOT NULL,
  episode INTEGER NOT NULL,
  member INTEGER NOT NULL,
  parent_job_id INTEGER REFERENCES jobs(id),
  parent_member INTEGER,
  params TEXT NOT NULL,
  score REAL,
  PRIMARY KEY (job_id, generation)
) WITHOUT ROWID;
CREATE INDEX IF NOT EXISTS pbt_lineage_by_sweep ON pbt_lineage(sweep_id, generation);
-- Asynchronous population-based training: each job's state at the generations some member
-- has yet to reach, for it to take (a job's checkpoint moves on with the job).
CREATE TABLE IF NOT EXISTS pbt_states (
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  episode INTEGER NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY (job_id, episode)
);
-- A TPE search's history from an earlier sweep (`start_from:`), read when it was submitted: each
-- scored configuration's parameters and its score by each of this sweep's objectives (in their
-- order, space-separated), in the order read.
CREATE TABLE IF NOT EXISTS warm_trials (
  sweep_id INTEGER NOT NULL REFERENCES sweeps(id),
  idx INTEGER NOT NULL,
  params TEXT NOT NULL,
  scores TEXT NOT NULL,
  PRIMARY KEY (sweep_id, idx)
) WITHOUT ROWID;
-- A search whose budget ended it (`budget:`): why, and when.
CREATE TABLE IF NOT EXISTS search_ends (
  sweep_id INTEGER PRIMARY KEY REFERENCES sweeps(id),
  reason TEXT NOT NULL,
  at REAL NOT NULL
);
-- A failed job run again (mcsweep retry): what its failed run had when it was queued again from
-- episode 0. Its attempts go on counting in jobs.attempts; those after the latest retry here are
-- the ones its limit counts.
CREATE TABLE IF NOT EXISTS job_retries (
  id INTEGER PRIMARY KEY,
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  attempts INTEGER NOT NULL,
  episodes INTEGER NOT NULL,
  error TEXT NOT NULL,
  retried_at REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS job_retries_by_job ON job_retries(job_id, attempts);
-- Where a job ran (or runs), when its worker pinned it to cores or gave it GPUs (its
-- heartbeat's listing, the latest attempt's): "cores 0,1, GPU 2". jobs.worker names the worker.
CREATE TABLE IF NOT EXISTS job_devices (
  job_id INTEGER PRIMARY KEY REFERENCES jobs(id),
  devices TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS checkpoints (
  job_id INTEGER PRIMARY KEY REFERENCES jobs(id),
  episodes INTEGER NOT NULL,
  data BLOB NOT NULL,
  saved_at REAL NOT NULL
);
)sql";

// Each sweep's jobs by status, in the same transaction as every change: what status reads in a
// few rows, however many jobs its sweeps have. Triggers keep it through every change of a job's
// status or episodes; new jobs are counted by Store::InsertJobs, once for all it inserts (a
// trigger a row made a million-job submit 4 times slower). Schema version 6: a version that
// does not count its inserts refuses the file. A database made before it is counted once when
// first opened for writing.
constexpr const char* kJobCountsTable = R"sql(
CREATE TABLE job_counts (
  sweep_id INTEGER NOT NULL,
  status TEXT NOT NULL,
  jobs INTEGER NOT NULL,
  episodes INTEGER NOT NULL,  -- stored, in all
  started INTEGER NOT NULL,   -- jobs with an episode stored
  unrun INTEGER NOT NULL,     -- the episodes of their sweep's plan they have not stored, in all
  PRIMARY KEY (sweep_id, status)
) WITHOUT ROWID;
CREATE TRIGGER job_counts_update AFTER UPDATE OF sweep_id, status, episodes ON jobs BEGIN
  UPDATE job_counts SET jobs = jobs - 1, episodes = episodes - OLD.episodes,
    started = started - (OLD.episodes > 0),
    unrun = unrun - MAX(0, (SELECT episodes_per_job FROM sweeps WHERE id = OLD.sweep_id)
                           - OLD.episodes)
    WHERE sweep_id = OLD.sweep_id AND status = OLD.status;
  %ADD_NEW%
END;
CREATE TRIGGER job_counts_delete AFTER DELETE ON jobs BEGIN
  UPDATE job_counts SET jobs = jobs - 1, episodes = episodes - OLD.episodes,
    started = started - (OLD.episodes > 0),
    unrun = unrun - MAX(0, (SELECT episodes_per_job FROM sweeps WHERE id = OLD.sweep_id)
                           - OLD.episodes)
    WHERE sweep_id = OLD.sweep_id AND status = OLD.status;
END;
INSERT INTO job_counts (sweep_id, status, jobs, episodes, started, unrun)
  SELECT j.sweep_id, j.status, COUNT(*), SUM(j.episodes), SUM(j.episodes > 0),
         SUM(MAX(0, s.episodes_per_job - j.episodes))
  FROM jobs j JOIN sweeps s ON s.id = j.sweep_id GROUP BY j.sweep_id, j.status;
)sql";

constexpr const char* kAddNewJobCount =
    R"sql(INSERT INTO job_counts (sweep_id, status, jobs, episodes, started, unrun)
  VALUES (NEW.sweep_id, NEW.status, 1, NEW.episodes, NEW.episodes > 0,
          MAX(0, (SELECT episodes_per_job FROM sweeps WHERE id = NEW.sweep_id) - NEW.episodes))
  ON CONFLICT (sweep_id, status) DO UPDATE SET jobs = jobs + 1,
    episodes = episodes + excluded.episodes, started = started + excluded.started,
    unrun = unrun + excluded.unrun;)sql";

// `sql` with the jobs table's columns in place of %JOBS%, and the statuses' names (from
// common/job_status.h, the one table) in place of %QUEUED%, %ACTIVE% and %JOB_STATUSES%.
std::string WithJobsTable(const char* sql) {
  std::string out = sql;
  const auto put = [&out](const std::string& name, const std::string& text) {
    for (size_t at = out.find(name); at != std::string::npos; at = out.find(name, at)) {
      out.replace(at, name.size(), text);
      at += text.size();
    }
  };
  put("%JOBS%", kJobsTable);
  put("%QUEUED%", SqlName(JobStatus::kQueued));
  put("%ACTIVE%", SqlName(SweepStatus::kActive));
  put("%JOB_STATUSES%", SqlAllJobStatuses());
  return out;
}

// Version 1's jobs table, rebuilt with the states and columns of version 2 (SQLite alters no
// CHECK constraint in place) the way SQLite's documentation says: a new table, the rows copied,
// the old one dropped and the new one renamed, so the other tables' references stay "jobs". One
// transaction: a failure leaves version 1 as it was.
constexpr const char* kMigrateFrom1Template = R"sql(
BEGIN IMMEDIATE;
CREATE TABLE jobs_v2 %JOBS%;
INSERT INTO jobs_v2 (id, sweep_id, idx, params, seed, status, attempts, worker, started_at,
                     finished_at, episodes, error)
  SELECT id, sweep_id, idx, params, seed, status, attempts, worker, started_at, finished_at,
         episodes, error FROM jobs;
DROP TABLE jobs;
ALTER TABLE jobs_v2 RENAME TO jobs;
PRAGMA user_version = 2;
COMMIT;
)sql";

}  // namespace

StatusOr<std::unique_ptr<Store>> Store::Open(const std::string& path) {
  auto file = OpenDatabaseFile(path, /*read_only=*/false);
  if (!file.ok()) return file.status();
  // Nothing is written before OpenDatabaseFile knows the file is ours (or empty).
  std::unique_ptr<Store> store(new Store(file->db, path, file->scheduler_columns));
  const bool summary_columns = file->summary_columns || !file->scheduler_columns;  // v1: rebuilt
  if (!store->scheduler_columns_) MCSWEEP_RETURN_IF_ERROR(store->UpgradeFrom1());
  if (!summary_columns) MCSWEEP_RETURN_IF_ERROR(store->AddSummaryColumns());
  if (file->episode_rows) MCSWEEP_RETURN_IF_ERROR(store->UpgradeToBlocks());
  // A new file's pages are 8 KiB: most 100-episode blocks (about 4 KB of text) then fit a page
  // beside others, where a 4 KiB page spilled each into an overflow page of its own (episode
  // streams 2.02M-2.04M/s with 4 KiB pages, 2.13M-2.14M with 8, 2.28M-2.40M with 16). 16 KiB
  // pages made each small commit write more: short jobs went from 0.75 to 0.63 of the bare loop.
  if (file->empty) MCSWEEP_RETURN_IF_ERROR(store->Exec("PRAGMA page_size = 8192"));
  MCSWEEP_RETURN_IF_ERROR(store->MarkOurs());
  MCSWEEP_RETURN_IF_ERROR(store->Exec("PRAGMA journal_mode=WAL"));
  MCSWEEP_RETURN_IF_ERROR(store->Exec("PRAGMA synchronous=NORMAL"));
  // The WAL is checkpointed by a thread of its own (WalCheckpointer); the writer does it only if
  // that falls behind by 16,384 pages, and a WAL that grew is cut back to 64 MiB once reused.
  MCSWEEP_RETURN_IF_ERROR(store->Exec("PRAGMA wal_autocheckpoint = 16384"));
  MCSWEEP_RETURN_IF_ERROR(store->Exec("PRAGMA journal_size_limit = 67108864"));
  MCSWEEP_RETURN_IF_ERROR(store->Exec(WithJobsTable(kSchemaTemplate).c_str()));
  MCSWEEP_RETURN_IF_ERROR(store->Exec(kModelTablesSql));
  MCSWEEP_RETURN_IF_ERROR(store->Exec(kEpisodeBlocksSql));
  store->layout_ = EpisodeLayout::kBlocks;
  MCSWEEP_RETURN_IF_ERROR(store->AddJobCounts());
  MCSWEEP_RETURN_IF_ERROR(store->Exec(ObjectiveSchemaSql().c_str()));
  // The sweeps stored before objectives were keep the one their views ranked by.
  MCSWEEP_RETURN_IF_ERROR(store->Exec(
      ("INSERT INTO objectives (sweep_id, position, kind, metric, mode, last_episodes, "
       "over_seeds) SELECT s.id, 0, " +
       LegacyObjectiveKindSql("s.id") +
       ", NULL, 'max', 100, 'mean' FROM sweeps s WHERE NOT EXISTS (SELECT 1 FROM objectives o "
       "WHERE o.sweep_id = s.id)")
          .c_str()));
  MCSWEEP_RETURN_IF_ERROR(store->PrepareBlockStatements());
  // An episode stored after a job's end (a retry's, a resumed job's) makes what was kept of it
  // stale: cleared in the same statement.
  MCSWEEP_RETURN_IF_ERROR(store->Prepare(
      &store->add_episode_count_,
      "UPDATE jobs SET episodes = episodes + ?, last100_mean = NULL, best_reward = NULL, "
      "total_seconds = NULL, last_eval = NULL WHERE id = ?"));
  if (path != ":memory:") {
    auto checkpointer = WalCheckpointer::Start(path);
    if (!checkpointer.ok()) return checkpointer.status();
    store->checkpointer_ = std::move(*checkpointer);
  }
  return store;
}

Status Store::UpgradeFrom1() {
  char* err = nullptr;
  if (sqlite3_exec(db_, WithJobsTable(kMigrateFrom1Template).c_str(), nullptr, nullptr, &err) !=
      SQLITE_OK) {
    const std::string msg = err ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    return Status::IoError("cannot upgrade the database '" + path_ + "': " + msg);
  }
  scheduler_columns_ = true;
  return Status::Ok();
}

Status Store::PrepareBlockStatements() {
  if (insert_block_ != nullptr) return Status::Ok();
  MCSWEEP_RETURN_IF_ERROR(
      Prepare(&insert_block_,
              "INSERT INTO episode_blocks (job_id, first_episode, episodes, total_reward, steps, "
              "reached_goal, epsilon, seconds, eval_reward, metrics) "
              "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"));
  return Prepare(&blocks_before_,
                 "SELECT first_episode, episodes FROM episode_blocks WHERE job_id = ?1 AND "
                 "first_episode <= ?2 ORDER BY first_episode DESC");
}

namespace {

// Reads a version-7 file's episode rows in (job, episode) order, each with its metrics.
class EpisodeRowReader {
 public:
  EpisodeRowReader(sqlite3* db, bool metrics)
      : rows_(db,
              "SELECT job_id, episode, total_reward, steps, reached_goal, epsilon, seconds, "
              "eval_reward FROM episodes ORDER BY job_id, episode"),
        metrics_(db, metrics ? "SELECT job_id, episode, name, value FROM episode_metrics ORDER BY "
                               "job_id, episode, name"
                             : "SELECT 0, 0, '', 0.0 WHERE 0") {
    more_metrics_ = metrics_.ok() && metrics_.Step() == SQLITE_ROW;
  }
  bool ok() const { return rows_.ok() && metrics_.ok(); }
  // The next row; false after the last. Metrics of no stored episode are left behind.
  bool Next(int64_t* job, EpisodeResult* r) {
    if (rows_.Step() != SQLITE_ROW) return false;
    *job = rows_.ColInt(0);
    r->episode = rows_.ColInt(1);
    r->total_reward = rows_.ColReal(2);
    r->steps = rows_.ColInt(3);
    r->reached_goal = rows_.ColInt(4) != 0;
    r->epsilon = rows_.ColReal(5);
    r->seconds = rows_.ColReal(6);
    r->eval_reward = rows_.ColReal(7);
    r->metrics.clear();
    const auto key = std::make_pair(*job, r->episode);
    while (more_metrics_ && std::make_pair(metrics_.ColInt(0), metrics_.ColInt(1)) <= key) {
      if (std::make_pair(metrics_.ColInt(0), metrics_.ColInt(1)) == key) {
        r->metrics.emplace_back(metrics_.ColText(2), metrics_.ColReal(3));
      }
      more_metrics_ = metrics_.Step() == SQLITE_ROW;
    }
    return true;
  }

 private:
  Stmt rows_;
  Stmt metrics_;
  bool more_metrics_ = false;
};

}  // namespace

Status Store::UpgradeToBlocks() {
  MCSWEEP_RETURN_IF_ERROR(Begin());  // all of it or none
  const auto fail = [this](const Status& s) {
    Rollback();
    return s;
  };
  bool metrics = false;
  {  // (finished before the tables are dropped: an open statement locks them)
    Stmt has(db_, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'episode_metrics'");
    metrics = has.ok() && has.Step() == SQLITE_ROW;
  }
  // The table (the views are not made while the tables of their names are there).
  if (const Status s = Exec(kEpisodeBlocksSql); !s.ok()) return fail(s);
  if (const Status s = PrepareBlockStatements(); !s.ok()) return fail(s);
  {
    EpisodeRowReader reader(db_, metrics);
    if (!reader.ok()) return fail(Error("read the episodes to upgrade"));
    std::vector<EpisodeResult> run;
    int64_t run_job = 0, job = 0;
    EpisodeResult r;
    const auto flush = [&]() -> Status {
      if (run.empty()) return Status::Ok();
      auto n = InsertRun(run_job, run.data(), run.size());
      run.clear();
      return n.status();
    };
    while (reader.Next(&job, &r)) {
      if (!run.empty() && (job != run_job || r.episode != run.back().episode + 1 ||
                           static_cast<int64_t>(run.size()) == kMaxBlockEpisodes)) {
        if (const Status s = flush(); !s.ok()) return fail(s);
      }
      run_job = job;
      run.push_back(r);
    }
    if (const Status s = flush(); !s.ok()) return fail(s);
  }
  // (job_scores is made again, reading the blocks.)
  if (const Status s = Exec(metrics ? "DROP TABLE episodes; DROP TABLE episode_metrics; DROP VIEW "
                                      "IF EXISTS job_scores;"
                                    : "DROP TABLE episodes; DROP VIEW IF EXISTS job_scores;");
      !s.ok()) {
    return fail(s);
  }
  if (const Status s = Exec(kEpisodeBlocksSql); !s.ok()) return fail(s);  // now the views
  return Commit();
}

Status Store::AddSummaryColumns() {
  MCSWEEP_RETURN_IF_ERROR(Begin());  // all four or none
  if (const Status s = Exec(kSummaryColumns); !s.ok()) {
    Rollback();
    return s;
  }
  return Commit();
}

Status Store::AddJobCounts() {
  Stmt has(db_, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'job_counts'");
  if (!has.ok()) return Error("read the schema");
  if (has.Step() == SQLITE_ROW) return Status::Ok();
  std::string sql = kJobCountsTable;
  const std::string add = kAddNewJobCount;
  for (size_t at = sql.find("%ADD_NEW%"); at != std::string::npos; at = sql.find("%ADD_NEW%")) {
    sql.replace(at, 9, add);
  }
  // The table, its triggers and the count of the jobs there are: all or nothing.
  MCSWEEP_RETURN_IF_ERROR(Begin());
  if (const Status s = Exec(sql.c_str()); !s.ok()) {
    Rollback();
    return s;
  }
  return Commit();
}

Status Store::MarkOurs() {
  // A write at once, so a file we cannot write (read-only, immutable, on a read-only mount) is
  // refused at start rather than at the first submit.
  const std::string sql = "PRAGMA application_id = " + std::to_string(kApplicationId) +
                          "; PRAGMA user_version = " + std::to_string(kSchemaVersion);
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    return Status::IoError("cannot write the database '" + path_ + "': " + msg);
  }
  return Status::Ok();
}

}  // namespace mcsweep
