// Opening a results database file: SQLite's handle, once the file is known to be ours. Our
// databases are marked (application_id, user_version); another program's SQLite file, or one
// that is not SQLite, is refused untouched, and so is one a newer mcsweep wrote. Shared by the
// read model (common/database/results_reader.h) and the coordinator's store, its one writer.
#ifndef MCSWEEP_COMMON_DATABASE_DATABASE_FILE_H_
#define MCSWEEP_COMMON_DATABASE_DATABASE_FILE_H_

#include <cstdint>
#include <string>

#include "common/status.h"

struct sqlite3;

namespace mcsweep {

// SQLite's application_id of our files: "mcsw".
inline constexpr int64_t kApplicationId = 0x6D637377;
// The schema this version writes; 2: jobs may be paused or stopped by a scheduler (jobs.rung,
// jobs.reason); 3: trained models and their evaluations (models, evaluations,
// evaluation_episodes), tables a version-2 file gains when a writer opens it; 4: a user's
// program's named metrics with their episodes (episode_metrics), likewise; 5: each sweep's
// objectives (objectives, and the job_scores view), the older sweeps' filled in by the writer
// that upgrades the file; 6: each sweep's jobs counted by status (job_counts, kept by triggers
// and by the store's inserts), counted from the jobs by the writer that upgrades the file; 7:
// an ended job's results kept on its row (jobs.last100_mean, best_reward, total_seconds,
// last_eval), cleared by every episode stored after, columns the writer that upgrades the file
// adds; 8: episodes stored in blocks (common/database/episode_blocks.h), the views `episodes`
// and `episode_metrics` in place of the tables of those names, into which the writer that
// upgrades the file rewrites them.
inline constexpr int64_t kSchemaVersion = 8;

// The tables of version 3, created when missing by every writer (the coordinator's store and
// `mcsweep evaluate`).
inline constexpr const char* kModelTablesSql = R"sql(
CREATE TABLE IF NOT EXISTS models (
  job_id INTEGER PRIMARY KEY REFERENCES jobs(id),
  episodes INTEGER NOT NULL,
  data BLOB NOT NULL,
  saved_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS evaluations (
  id INTEGER PRIMARY KEY,
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  model_episodes INTEGER NOT NULL,
  first_seed INTEGER NOT NULL,
  last_seed INTEGER NOT NULL,
  episodes INTEGER NOT NULL,
  max_steps INTEGER NOT NULL,
  created_at REAL NOT NULL,
  UNIQUE (job_id, first_seed, last_seed, episodes, max_steps)
);
CREATE TABLE IF NOT EXISTS evaluation_episodes (
  evaluation_id INTEGER NOT NULL REFERENCES evaluations(id),
  seed INTEGER NOT NULL,
  episode INTEGER NOT NULL,
  total_reward REAL NOT NULL,
  steps INTEGER NOT NULL,
  reached_goal INTEGER NOT NULL,
  PRIMARY KEY (evaluation_id, seed, episode)
) WITHOUT ROWID;
)sql";

struct DatabaseFile {
  sqlite3* db = nullptr;  // the caller's to close
  bool empty = false;     // no tables yet (opened writable only)
  // Its jobs table has rung and reason (version 2, or no table yet); false for a version-1 file,
  // which a writer upgrades.
  bool scheduler_columns = true;
  // Its jobs table keeps an ended job's results (version 7, or no table yet).
  bool summary_columns = true;
  // Its episodes are a table of rows (version 7 and before), with its programs' metrics in
  // another (episode_metrics, versions 4 to 7); false once they are blocks (version 8: the
  // table episode_blocks, and views of those names), or for a file with no tables yet.
  bool episode_rows = false;
};

// Opens the file at `path` (created when `read_only` is false) and identifies it: InvalidArgument
// naming it when it is not ours (or, read-only, empty) or is of a newer schema; IoError when it
// cannot be opened or read.
StatusOr<DatabaseFile> OpenDatabaseFile(const std::string& path, bool read_only);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_DATABASE_DATABASE_FILE_H_
