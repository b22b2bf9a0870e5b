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
// jobs.reason).
inline constexpr int64_t kSchemaVersion = 2;

struct DatabaseFile {
  sqlite3* db = nullptr;  // the caller's to close
  bool empty = false;     // no tables yet (opened writable only)
  // Its jobs table has rung and reason (version 2, or no table yet); false for a version-1 file,
  // which a writer upgrades.
  bool scheduler_columns = true;
};

// Opens the file at `path` (created when `read_only` is false) and identifies it: InvalidArgument
// naming it when it is not ours (or, read-only, empty) or is of a newer schema; IoError when it
// cannot be opened or read.
StatusOr<DatabaseFile> OpenDatabaseFile(const std::string& path, bool read_only);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_DATABASE_DATABASE_FILE_H_
