#include "common/database/database_file.h"

#include <fmt/format.h>
#include <sqlite3.h>

#include <set>

#include "common/database/statement.h"

namespace mcsweep {
namespace {

// What the file at `db` is: ours (or an older mcsweep's, unmarked), empty, or something else.
enum class Kind { kOurs, kEmpty, kForeign };

StatusOr<Kind> Identify(sqlite3* db, const std::string& path, std::string* tables) {
  Stmt id(db, "PRAGMA application_id");
  const int rc = id.ok() ? id.Step() : sqlite3_errcode(db);
  if (rc != SQLITE_ROW) {
    const int code = sqlite3_errcode(db);
    if (code == SQLITE_NOTADB) {
      return Status::InvalidArgument("'" + path +
                                     "' is not an SQLite database (nor an mcsweep one)");
    }
    return Status::IoError("cannot read '" + path + "': " + sqlite3_errmsg(db));
  }
  const int64_t application_id = id.ColInt(0);
  Stmt list(db, "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name");
  std::set<std::string> names;
  while (list.ok() && list.Step() == SQLITE_ROW) names.insert(list.ColText(0));
  for (const std::string& n : names) *tables += (tables->empty() ? "" : ", ") + n;
  if (application_id == kApplicationId) return Kind::kOurs;
  if (application_id != 0) return Kind::kForeign;
  if (names.empty()) return Kind::kEmpty;
  // Written before databases were marked: our three tables.
  const bool ours = names.count("sweeps") && names.count("jobs") &&
                    (names.count("episodes") || names.count("episode_blocks"));
  return ours ? Kind::kOurs : Kind::kForeign;
}

}  // namespace

StatusOr<DatabaseFile> OpenDatabaseFile(const std::string& path, bool read_only) {
  if (path.empty()) return Status::InvalidArgument("the database path is empty");
  DatabaseFile file;
  const int flags = read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  if (sqlite3_open_v2(path.c_str(), &file.db, flags, nullptr) != SQLITE_OK) {
    const std::string msg = file.db ? sqlite3_errmsg(file.db) : "out of memory";
    sqlite3_close(file.db);
    return Status::IoError("cannot open database '" + path + "': " + msg);
  }
  // Writers wait briefly for a lock and then report busy, so the coordinator's loop never blocks
  // long; readers may wait longer.
  sqlite3_busy_timeout(file.db, read_only ? 5000 : 200);
  const auto refuse = [&file](Status s) {
    sqlite3_close(file.db);
    return s;
  };
  std::string tables;
  auto kind = Identify(file.db, path, &tables);
  if (!kind.ok()) return refuse(kind.status());
  if (*kind == Kind::kForeign || (read_only && *kind == Kind::kEmpty)) {
    return refuse(Status::InvalidArgument("'" + path + "' is not an mcsweep database (" +
                                          (tables.empty() ? "no tables" : "its tables: " + tables) +
                                          "); mcsweep reads and writes only its own"));
  }
  file.empty = *kind == Kind::kEmpty;
  if (file.empty) return file;
  int64_t version = 0;
  {  // (statements finished before any write: an open one locks its table)
    Stmt v(file.db, "PRAGMA user_version");
    if (v.ok() && v.Step() == SQLITE_ROW) version = v.ColInt(0);
    Stmt columns(file.db, "SELECT COUNT(*) FROM pragma_table_info('jobs') WHERE name = 'rung'");
    const bool has_jobs = tables.find("jobs") != std::string::npos;
    file.scheduler_columns =
        !has_jobs || (columns.ok() && columns.Step() == SQLITE_ROW && columns.ColInt(0) > 0);
    Stmt summary(file.db,
                 "SELECT COUNT(*) FROM pragma_table_info('jobs') WHERE name = 'total_seconds'");
    file.summary_columns =
        !has_jobs || (summary.ok() && summary.Step() == SQLITE_ROW && summary.ColInt(0) > 0);
    Stmt rows(file.db, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'episodes'");
    file.episode_rows = rows.ok() && rows.Step() == SQLITE_ROW;
  }
  if (version > kSchemaVersion) {
    return refuse(Status::InvalidArgument(fmt::format(
        "'{}' was written by a newer mcsweep (schema version {}; this one reads up to {})", path,
        version, kSchemaVersion)));
  }
  return file;
}

}  // namespace mcsweep
