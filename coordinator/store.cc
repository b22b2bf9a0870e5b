#include "coordinator/store.h"

#include <fmt/format.h>
#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <set>
#include <thread>

#include "common/text.h"

namespace mcsweep {
namespace {

// The jobs table's columns, in the schema and in the upgrade from version 1.
constexpr const char* kJobsTable = R"sql((
  id INTEGER PRIMARY KEY,
  sweep_id INTEGER NOT NULL REFERENCES sweeps(id),
  idx INTEGER NOT NULL,
  params TEXT NOT NULL,
  seed INTEGER NOT NULL,
  status TEXT NOT NULL DEFAULT 'queued'
    CHECK (status IN ('queued', 'running', 'paused', 'done', 'failed', 'cancelled', 'stopped')),
  attempts INTEGER NOT NULL DEFAULT 0,
  worker TEXT,
  started_at REAL,
  finished_at REAL,
  episodes INTEGER NOT NULL DEFAULT 0,
  error TEXT,
  rung INTEGER,
  reason TEXT,
  UNIQUE (sweep_id, idx)
))sql";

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
  status TEXT NOT NULL DEFAULT 'active'
);
CREATE INDEX IF NOT EXISTS sweeps_by_hash ON sweeps(spec_hash);
CREATE TABLE IF NOT EXISTS jobs %JOBS%;
CREATE INDEX IF NOT EXISTS jobs_by_status ON jobs(status, id);
CREATE TABLE IF NOT EXISTS episodes (
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  episode INTEGER NOT NULL,
  total_reward REAL NOT NULL,
  steps INTEGER NOT NULL,
  reached_goal INTEGER NOT NULL,
  epsilon REAL,
  seconds REAL NOT NULL,
  eval_reward REAL,
  PRIMARY KEY (job_id, episode)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS checkpoints (
  job_id INTEGER PRIMARY KEY REFERENCES jobs(id),
  episodes INTEGER NOT NULL,
  data BLOB NOT NULL,
  saved_at REAL NOT NULL
);
)sql";

// `sql` with the jobs table's columns in place of %JOBS%.
std::string WithJobsTable(const char* sql) {
  std::string out = sql;
  const size_t at = out.find("%JOBS%");
  if (at != std::string::npos) out.replace(at, 6, kJobsTable);
  return out;
}

// A prepared statement freed at scope exit, for the queries that are not on the hot path.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) { rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr); }
  ~Stmt() { sqlite3_finalize(stmt_); }
  bool ok() const { return rc_ == SQLITE_OK; }
  sqlite3_stmt* get() { return stmt_; }
  int Step() { return sqlite3_step(stmt_); }
  // Ready to step again, with new bindings.
  void Reset() { sqlite3_reset(stmt_); }
  void Int(int i, int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
  void Real(int i, double v) { sqlite3_bind_double(stmt_, i, v); }
  void Text(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  int64_t ColInt(int i) { return sqlite3_column_int64(stmt_, i); }
  double ColReal(int i) {
    return sqlite3_column_type(stmt_, i) == SQLITE_NULL ? std::nan("")
                                                        : sqlite3_column_double(stmt_, i);
  }
  std::string ColText(int i) {
    const unsigned char* t = sqlite3_column_text(stmt_, i);
    return t == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(t));
  }
  // The schema's CHECK holds `jobs.status` to the names JobStatusName spells.
  JobStatus ColJobStatus(int i) { return ParseJobStatus(ColText(i)).value_or(JobStatus::kQueued); }
  SweepStatus ColSweepStatus(int i) {
    return ParseSweepStatus(ColText(i)).value_or(SweepStatus::kActive);
  }

 private:
  sqlite3_stmt* stmt_ = nullptr;
  int rc_;
};

void BindOptionalReal(sqlite3_stmt* s, int i, double v) {
  if (std::isnan(v)) {
    sqlite3_bind_null(s, i);
  } else {
    sqlite3_bind_double(s, i, v);
  }
}

}  // namespace

std::string SpecHash(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return fmt::format("{:016x}", h);
}

namespace {

// Marks our databases (SQLite's application_id and user_version), so another program's file is
// told apart from ours and left alone.
constexpr int64_t kApplicationId = 0x6D637377;  // "mcsw"
// 2: jobs may be paused or stopped by a scheduler (jobs.rung, jobs.reason).
constexpr int64_t kSchemaVersion = 2;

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
  const bool ours = names.count("sweeps") && names.count("jobs") && names.count("episodes");
  return ours ? Kind::kOurs : Kind::kForeign;
}

}  // namespace

StatusOr<std::unique_ptr<Store>> Store::Open(const std::string& path, bool read_only) {
  if (path.empty()) return Status::InvalidArgument("the database path is empty");
  sqlite3* db = nullptr;
  const int flags = read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  if (sqlite3_open_v2(path.c_str(), &db, flags, nullptr) != SQLITE_OK) {
    const std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return Status::IoError("cannot open database '" + path + "': " + msg);
  }
  // Writers wait briefly for a lock and then report busy, so the coordinator's loop never blocks
  // long; readers may wait longer.
  sqlite3_busy_timeout(db, read_only ? 5000 : 200);
  std::unique_ptr<Store> store(new Store(db));
  store->path_ = path;
  // Nothing is written before we know the file is ours (or empty).
  std::string tables;
  auto kind = Identify(db, path, &tables);
  if (!kind.ok()) return kind.status();
  if (*kind == Kind::kForeign || (read_only && *kind == Kind::kEmpty)) {
    return Status::InvalidArgument("'" + path + "' is not an mcsweep database (" +
                                   (tables.empty() ? "no tables" : "its tables: " + tables) +
                                   "); mcsweep reads and writes only its own");
  }
  if (*kind == Kind::kOurs) {
    int64_t version = 0;
    {  // (statements finished before any write: an open one locks its table)
      Stmt v(db, "PRAGMA user_version");
      if (v.ok() && v.Step() == SQLITE_ROW) version = v.ColInt(0);
      Stmt columns(db, "SELECT COUNT(*) FROM pragma_table_info('jobs') WHERE name = 'rung'");
      const bool has_jobs = tables.find("jobs") != std::string::npos;
      store->scheduler_columns_ =
          !has_jobs || (columns.ok() && columns.Step() == SQLITE_ROW && columns.ColInt(0) > 0);
    }
    if (version > kSchemaVersion) {
      return Status::InvalidArgument(fmt::format(
          "'{}' was written by a newer mcsweep (schema version {}; this one reads up to {})", path,
          version, kSchemaVersion));
    }
    if (read_only) return store;
    if (!store->scheduler_columns_) {
      char* err = nullptr;
      if (sqlite3_exec(db, WithJobsTable(kMigrateFrom1Template).c_str(), nullptr, nullptr, &err) !=
          SQLITE_OK) {
        const std::string msg = err ? err : sqlite3_errmsg(db);
        sqlite3_free(err);
        sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
        return Status::IoError("cannot upgrade the database '" + path + "': " + msg);
      }
      store->scheduler_columns_ = true;
    }
  }
  if (read_only) return store;
  MCSWEEP_RETURN_IF_ERROR(store->MarkOurs());
  MCSWEEP_RETURN_IF_ERROR(store->Exec("PRAGMA journal_mode=WAL"));
  MCSWEEP_RETURN_IF_ERROR(store->Exec("PRAGMA synchronous=NORMAL"));
  MCSWEEP_RETURN_IF_ERROR(store->Exec(WithJobsTable(kSchemaTemplate).c_str()));
  MCSWEEP_RETURN_IF_ERROR(store->Prepare(
      &store->insert_episode_,
      "INSERT OR IGNORE INTO episodes (job_id, episode, total_reward, steps, reached_goal, "
      "epsilon, seconds, eval_reward) VALUES (?, ?, ?, ?, ?, ?, ?, ?)"));
  MCSWEEP_RETURN_IF_ERROR(store->Prepare(&store->add_episode_count_,
                                         "UPDATE jobs SET episodes = episodes + ? WHERE id = ?"));
  return store;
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

Status Store::CheckFileStillThere() {
  int moved = 0;
  if (sqlite3_file_control(db_, "main", SQLITE_FCNTL_HAS_MOVED, &moved) == SQLITE_OK && moved) {
    return Status::IoError("the database file '" + path_ +
                           "' was deleted or moved while in use; what is written now would be "
                           "lost with it");
  }
  return Status::Ok();
}

Store::Store(sqlite3* db) : db_(db) {}

Store::~Store() {
  sqlite3_finalize(insert_episode_);
  sqlite3_finalize(add_episode_count_);
  sqlite3_close(db_);
}

Status Store::Error(const std::string& what) const {
  return Status::IoError(what + ": " + sqlite3_errmsg(db_));
}

Status Store::Injected(std::string_view operation) const {
  if (fail_ && fail_(operation)) {
    return Status::IoError(std::string(operation) + ": database is locked (injected)");
  }
  return Status::Ok();
}

Status Store::Exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    return Status::IoError(std::string("sqlite: ") + msg);
  }
  return Status::Ok();
}

Status Store::Prepare(sqlite3_stmt** stmt, const char* sql) {
  if (sqlite3_prepare_v2(db_, sql, -1, stmt, nullptr) != SQLITE_OK) return Error("prepare");
  return Status::Ok();
}

Status Store::Begin() {
  // busy_timeout covers most waits; a reader holding a WAL snapshot can still make BEGIN
  // IMMEDIATE fail at once, so retry with backoff for a while.
  MCSWEEP_RETURN_IF_ERROR(Injected("begin"));
  int delay_ms = 10;
  for (int attempt = 0;; ++attempt) {
    const int rc = sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
    if (rc == SQLITE_OK) return Status::Ok();
    if ((rc != SQLITE_BUSY && rc != SQLITE_LOCKED) || attempt == 3) return Error("begin");
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    delay_ms *= 2;
  }
}

Status Store::Commit() {
  if (const Status injected = Injected("commit"); !injected.ok()) {
    Rollback();
    return injected;
  }
  if (sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK) {
    const Status s = Error("commit");
    Rollback();
    return s;
  }
  return Status::Ok();
}

void Store::Rollback() { sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr); }

StatusOr<int64_t> Store::FindSweep(
    const std::string& spec_text, const std::string& identity,
    const std::function<std::string(const std::string&)>& identity_of) {
  Stmt s(db_, "SELECT id, spec FROM sweeps WHERE spec_hash IN (?, ?) ORDER BY id");
  if (!s.ok()) return Error("find sweep");
  s.Text(1, SpecHash(identity));
  s.Text(2, SpecHash(spec_text));
  while (s.Step() == SQLITE_ROW) {
    const std::string stored = s.ColText(1);
    if (stored == spec_text || (!identity.empty() && identity_of(stored) == identity)) {
      return s.ColInt(0);
    }
  }
  return int64_t{0};
}

StatusOr<int64_t> Store::CreateSweep(const NewSweep& sweep, const std::vector<JobSpec>& jobs,
                                     std::vector<JobRecord>* created) {
  MCSWEEP_RETURN_IF_ERROR(Injected("create sweep"));
  std::vector<JobRecord> records;
  records.reserve(jobs.size());
  MCSWEEP_RETURN_IF_ERROR(Begin());
  Stmt ins(db_,
           "INSERT INTO sweeps (name, algorithm, spec, spec_hash, jobs, episodes_per_job, "
           "created_at) VALUES (?, ?, ?, ?, ?, ?, ?)");
  if (!ins.ok()) {
    Rollback();
    return Error("insert sweep");
  }
  ins.Text(1, sweep.name);
  ins.Text(2, sweep.algorithm);
  ins.Text(3, sweep.spec_text);
  ins.Text(4, SpecHash(sweep.identity.empty() ? sweep.spec_text : sweep.identity));
  ins.Int(5, std::max(sweep.planned_jobs, static_cast<int64_t>(jobs.size())));
  ins.Int(6, sweep.episodes_per_job);
  ins.Real(7, sweep.created_at);
  if (ins.Step() != SQLITE_DONE) {
    const Status s = Error("insert sweep");
    Rollback();
    return s;
  }
  const int64_t sweep_id = sqlite3_last_insert_rowid(db_);
  if (const Status s =
          InsertJobs(sweep_id, 0, sweep.algorithm, sweep.episodes_per_job, jobs, &records);
      !s.ok()) {
    Rollback();
    return s;
  }
  MCSWEEP_RETURN_IF_ERROR(Commit());
  if (created != nullptr) *created = std::move(records);
  return sweep_id;
}

Status Store::InsertJobs(int64_t sweep_id, int64_t first_index, const std::string& algorithm,
                         int64_t episodes, const std::vector<JobSpec>& jobs,
                         std::vector<JobRecord>* records) {
  Stmt job(db_, "INSERT INTO jobs (sweep_id, idx, params, seed) VALUES (?, ?, ?, ?)");
  for (size_t i = 0; i < jobs.size(); ++i) {
    sqlite3_reset(job.get());
    job.Int(1, sweep_id);
    job.Int(2, first_index + static_cast<int64_t>(i));
    job.Text(3, jobs[i].params.ToJson());
    job.Int(4, static_cast<int64_t>(jobs[i].seed));
    if (job.Step() != SQLITE_DONE) return Error("insert job");
    JobRecord r;
    r.job = {sqlite3_last_insert_rowid(db_), sweep_id,     algorithm,
             jobs[i].params.ToJson(),        jobs[i].seed, episodes};
    r.status = JobStatus::kQueued;
    records->push_back(std::move(r));
  }
  return Status::Ok();
}

Status Store::AddJobs(int64_t sweep_id, const std::vector<JobSpec>& jobs,
                      std::vector<JobRecord>* created) {
  MCSWEEP_RETURN_IF_ERROR(Injected("add jobs"));
  MCSWEEP_RETURN_IF_ERROR(Begin());
  Stmt sweep(db_,
             "SELECT s.algorithm, s.episodes_per_job, (SELECT COUNT(*) FROM jobs WHERE sweep_id "
             "= s.id) FROM sweeps s WHERE s.id = ?");
  sweep.Int(1, sweep_id);
  if (!sweep.ok() || sweep.Step() != SQLITE_ROW) {
    Rollback();
    return Status::NotFound("no sweep " + std::to_string(sweep_id));
  }
  std::vector<JobRecord> records;
  const Status s =
      InsertJobs(sweep_id, sweep.ColInt(2), sweep.ColText(0), sweep.ColInt(1), jobs, &records);
  if (!s.ok()) {
    Rollback();
    return s;
  }
  MCSWEEP_RETURN_IF_ERROR(Commit());
  if (created != nullptr) *created = std::move(records);
  return Status::Ok();
}

StatusOr<std::vector<int64_t>> Store::ActiveSweeps() {
  Stmt s(db_, "SELECT id FROM sweeps WHERE status = 'active' ORDER BY id");
  if (!s.ok()) return Error("active sweeps");
  std::vector<int64_t> out;
  while (s.Step() == SQLITE_ROW) out.push_back(s.ColInt(0));
  return out;
}

namespace {
std::string JobColumns(bool scheduler_columns) {
  return std::string(
             "SELECT j.id, j.sweep_id, s.algorithm, j.params, j.seed, j.status, j.attempts, "
             "j.episodes, s.episodes_per_job, ") +
         (scheduler_columns ? "COALESCE(j.rung, 0)" : "0") +
         " FROM jobs j JOIN sweeps s ON s.id = j.sweep_id ";
}

JobRecord ReadJob(Stmt& s) {
  JobRecord r;
  r.job = {s.ColInt(0), s.ColInt(1), s.ColText(2), s.ColText(3), static_cast<uint64_t>(s.ColInt(4)),
           s.ColInt(8)};
  r.status = s.ColJobStatus(5);
  r.attempts = s.ColInt(6);
  r.episodes_stored = s.ColInt(7);
  r.rung = s.ColInt(9);
  return r;
}
}  // namespace

StatusOr<std::vector<JobRecord>> Store::UnfinishedJobs() {
  Stmt s(db_, (JobColumns(scheduler_columns_) +
               "WHERE j.status IN ('queued', 'running', 'paused') ORDER BY j.id")
                  .c_str());
  if (!s.ok()) return Error("unfinished jobs");
  std::vector<JobRecord> out;
  while (s.Step() == SQLITE_ROW) out.push_back(ReadJob(s));
  return out;
}

StatusOr<std::vector<JobRecord>> Store::ResumeCancelled(int64_t sweep_id) {
  MCSWEEP_RETURN_IF_ERROR(Injected("resume cancelled"));
  MCSWEEP_RETURN_IF_ERROR(Begin());
  const auto fail = [this](const char* what) {
    const Status s = Error(what);
    Rollback();
    return s;
  };
  Stmt read(db_, (JobColumns(scheduler_columns_) +
                  "WHERE j.sweep_id = ? AND j.status = 'cancelled' ORDER BY j.id")
                     .c_str());
  if (!read.ok()) return fail("read cancelled jobs");
  read.Int(1, sweep_id);
  std::vector<JobRecord> out;
  while (read.Step() == SQLITE_ROW) {
    out.push_back(ReadJob(read));
    out.back().status = JobStatus::kQueued;
  }
  if (out.empty()) {
    Rollback();
    return out;
  }
  Stmt sweep(db_, "UPDATE sweeps SET status = 'active' WHERE id = ?");
  sweep.Int(1, sweep_id);
  if (!sweep.ok() || sweep.Step() != SQLITE_DONE) return fail("resume sweep");
  Stmt jobs(db_,
            "UPDATE jobs SET status = 'queued', error = '', finished_at = NULL "
            "WHERE sweep_id = ? AND status = 'cancelled'");
  jobs.Int(1, sweep_id);
  if (!jobs.ok() || jobs.Step() != SQLITE_DONE) return fail("requeue cancelled jobs");
  MCSWEEP_RETURN_IF_ERROR(Commit());
  return out;
}

StatusOr<JobRecord> Store::GetJob(int64_t job_id) {
  Stmt s(db_, (JobColumns(scheduler_columns_) + "WHERE j.id = ?").c_str());
  if (!s.ok()) return Error("get job");
  s.Int(1, job_id);
  if (s.Step() != SQLITE_ROW) return Status::NotFound("no job " + std::to_string(job_id));
  return ReadJob(s);
}

Status Store::MarkRunning(int64_t job_id, const std::string& worker, int64_t attempt, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark running"));
  Stmt s(db_,
         "UPDATE jobs SET status = 'running', worker = ?, attempts = ?, "
         "started_at = COALESCE(started_at, ?) WHERE id = ?");
  s.Text(1, worker);
  s.Int(2, attempt);
  s.Real(3, now);
  s.Int(4, job_id);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("mark running");
}

Status Store::MarkQueued(int64_t job_id, int64_t attempts) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark queued"));
  Stmt s(db_, "UPDATE jobs SET status = 'queued', worker = NULL, attempts = ? WHERE id = ?");
  s.Int(1, attempts);
  s.Int(2, job_id);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("mark queued");
}

Status Store::MarkFinished(int64_t job_id, JobStatus status, const std::string& error,
                           double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark finished"));
  Stmt s(db_, "UPDATE jobs SET status = ?, error = NULLIF(?, ''), finished_at = ? WHERE id = ?");
  s.Text(1, std::string(JobStatusName(status)));
  s.Text(2, error);
  s.Real(3, now);
  s.Int(4, job_id);
  if (s.Step() != SQLITE_DONE) return Error("mark finished");
  return Ended(job_id);
}

Status Store::MarkPaused(int64_t job_id, int rung) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark paused"));
  Stmt s(db_, "UPDATE jobs SET status = 'paused', rung = ? WHERE id = ?");
  s.Int(1, rung);
  s.Int(2, job_id);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("mark paused");
}

Status Store::MarkStopped(int64_t job_id, int rung, const std::string& reason, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark stopped"));
  Stmt s(db_,
         "UPDATE jobs SET status = 'stopped', rung = ?, reason = ?, "
         "finished_at = ? WHERE id = ?");
  s.Int(1, rung);
  s.Text(2, reason);
  s.Real(3, now);
  s.Int(4, job_id);
  if (s.Step() != SQLITE_DONE) return Error("mark stopped");
  return Ended(job_id);
}

Status Store::Ended(int64_t job_id) {
  Stmt drop(db_, "DELETE FROM checkpoints WHERE job_id = ?");
  drop.Int(1, job_id);
  if (drop.Step() != SQLITE_DONE) return Error("drop checkpoint");
  // A sweep whose jobs have all ended is done.
  Stmt sweep(
      db_,
      "UPDATE sweeps SET status = 'done' WHERE id = (SELECT sweep_id FROM jobs WHERE id = ?)"
      " AND status = 'active' AND NOT EXISTS (SELECT 1 FROM jobs WHERE sweep_id = "
      "sweeps.id AND status IN ('queued', 'running', 'paused')) AND (SELECT COUNT(*) FROM jobs "
      "WHERE sweep_id = sweeps.id) >= sweeps.jobs");
  sweep.Int(1, job_id);
  return sweep.Step() == SQLITE_DONE ? Status::Ok() : Error("mark sweep done");
}

Status Store::MarkSweepCancelled(int64_t sweep_id) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark sweep cancelled"));
  Stmt s(db_, "UPDATE sweeps SET status = 'cancelled' WHERE id = ? AND status = 'active'");
  s.Int(1, sweep_id);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("cancel sweep");
}

StatusOr<int64_t> Store::InsertEpisodes(int64_t job_id, const std::vector<EpisodeResult>& rows) {
  MCSWEEP_RETURN_IF_ERROR(Injected("insert episodes"));
  int64_t inserted = 0;
  for (const EpisodeResult& r : rows) {
    sqlite3_stmt* s = insert_episode_;
    sqlite3_reset(s);
    sqlite3_bind_int64(s, 1, job_id);
    sqlite3_bind_int64(s, 2, r.episode);
    sqlite3_bind_double(s, 3, r.total_reward);
    sqlite3_bind_int64(s, 4, r.steps);
    sqlite3_bind_int(s, 5, r.reached_goal ? 1 : 0);
    BindOptionalReal(s, 6, r.epsilon);
    sqlite3_bind_double(s, 7, r.seconds);
    BindOptionalReal(s, 8, r.eval_reward);
    if (sqlite3_step(s) != SQLITE_DONE) return Error("insert episode");
    inserted += sqlite3_changes(db_);
  }
  if (inserted > 0) {
    sqlite3_reset(add_episode_count_);
    sqlite3_bind_int64(add_episode_count_, 1, inserted);
    sqlite3_bind_int64(add_episode_count_, 2, job_id);
    if (sqlite3_step(add_episode_count_) != SQLITE_DONE) return Error("count episodes");
  }
  return inserted;
}

StatusOr<std::vector<SweepCounts>> Store::Counts(int64_t sweep_id) {
  Stmt s(db_,
         "SELECT s.id, s.name, s.algorithm, s.created_at, "
         "SUM(CASE WHEN j.status IN ('stopped', 'cancelled', 'failed') THEN j.episodes "
         "ELSE s.episodes_per_job END) + "
         "(CASE WHEN s.status = 'active' THEN s.jobs - COUNT(j.id) ELSE 0 END) * "
         "s.episodes_per_job, "
         "SUM(j.status = 'queued'), SUM(j.status = 'running'), SUM(j.status = 'done'), "
         "SUM(j.status = 'failed'), SUM(j.status = 'cancelled'), SUM(j.episodes), "
         "SUM(j.status = 'paused'), SUM(j.status = 'stopped'), "
         "CASE WHEN s.status = 'active' THEN s.jobs - COUNT(j.id) ELSE 0 END "
         "FROM sweeps s JOIN jobs j ON j.sweep_id = s.id WHERE ? = 0 OR s.id = ? "
         "GROUP BY s.id ORDER BY s.id");
  if (!s.ok()) return Error("counts");
  s.Int(1, sweep_id);
  s.Int(2, sweep_id);
  std::vector<SweepCounts> out;
  while (s.Step() == SQLITE_ROW) {
    SweepCounts c;
    c.sweep_id = s.ColInt(0);
    c.name = s.ColText(1);
    c.algorithm = s.ColText(2);
    c.created_at = s.ColReal(3);
    c.episodes_total = s.ColInt(4);
    c.queued = s.ColInt(5);
    c.running = s.ColInt(6);
    c.done = s.ColInt(7);
    c.failed = s.ColInt(8);
    c.cancelled = s.ColInt(9);
    c.episodes_stored = s.ColInt(10);
    c.paused = s.ColInt(11);
    c.stopped = s.ColInt(12);
    c.to_propose = s.ColInt(13);
    out.push_back(c);
  }
  if (sweep_id != 0 && out.empty()) {
    return Status::NotFound("no sweep " + std::to_string(sweep_id));
  }
  return out;
}

StatusOr<std::vector<JobResult>> Store::Results(
    int64_t sweep_id, const std::vector<std::pair<std::string, std::string>>& where) {
  std::string filters;
  for (size_t i = 0; i < where.size(); ++i) {
    // json_extract of a number is a number, so a bound number compares numerically; a key that
    // is not a parameter extracts NULL and matches nothing.
    filters += " AND json_extract(j.params, '$.' || ?) = ?";
  }
  // One pass over the sweep's episodes (in key order, no sort) gives each job's best reward,
  // time and last evaluated episode; the last 100 and that evaluation are read off the key.
  const std::string sql =
      "SELECT j.id, j.params, j.seed, j.status, j.episodes, "
      "(SELECT AVG(total_reward) FROM (SELECT total_reward FROM episodes e WHERE e.job_id = "
      "j.id ORDER BY e.episode DESC LIMIT 100)), "
      "a.best, COALESCE(a.seconds, 0), "
      "j.attempts, COALESCE(j.worker, ''), " +
      std::string(scheduler_columns_ ? "COALESCE(j.error, j.reason, ''), "
                                     : "COALESCE(j.error, ''), ") +
      "(SELECT eval_reward FROM episodes e WHERE e.job_id = j.id AND e.episode = a.evaluated) "
      "FROM jobs j LEFT JOIN (SELECT job_id, MAX(total_reward) AS best, SUM(seconds) AS seconds, "
      "MAX(CASE WHEN eval_reward IS NOT NULL THEN episode END) AS evaluated FROM episodes "
      "WHERE job_id IN (SELECT id FROM jobs WHERE sweep_id = ?1) GROUP BY job_id) a "
      "ON a.job_id = j.id WHERE j.sweep_id = ?1" + filters + " ORDER BY j.idx";
  Stmt s(db_, sql.c_str());
  if (!s.ok()) return Error("results");
  s.Int(1, sweep_id);
  int index = 2;
  for (const auto& [key, value] : where) {
    s.Text(index++, key);
    if (const auto number = ParseDouble(value)) {
      s.Real(index++, *number);
    } else if (value == "true" || value == "false") {
      s.Int(index++, value == "true" ? 1 : 0);
    } else {
      s.Text(index++, value);
    }
  }
  std::vector<JobResult> out;
  while (s.Step() == SQLITE_ROW) {
    JobResult r;
    r.job_id = s.ColInt(0);
    r.params_json = s.ColText(1);
    r.seed = static_cast<uint64_t>(s.ColInt(2));
    r.status = s.ColJobStatus(3);
    r.episodes = s.ColInt(4);
    r.final_moving_average = s.ColReal(5);
    r.best_reward = s.ColReal(6);
    r.seconds = s.ColReal(7);
    r.attempts = s.ColInt(8);
    r.worker = s.ColText(9);
    r.error = s.ColText(10);
    r.last_eval = s.ColReal(11);
    out.push_back(std::move(r));
  }
  // No row: an unknown sweep, or every job filtered out by `where`.
  if (out.empty()) MCSWEEP_RETURN_IF_ERROR(CheckSweep(sweep_id));
  return out;
}

Status Store::PutCheckpoint(int64_t job_id, int64_t episodes, const std::string& data, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("put checkpoint"));
  Stmt s(db_,
         "INSERT OR REPLACE INTO checkpoints (job_id, episodes, data, saved_at) "
         "VALUES (?, ?, ?, ?)");
  s.Int(1, job_id);
  s.Int(2, episodes);
  sqlite3_bind_blob(s.get(), 3, data.data(), static_cast<int>(data.size()), SQLITE_TRANSIENT);
  s.Real(4, now);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("put checkpoint");
}

StatusOr<std::optional<std::pair<int64_t, std::string>>> Store::GetCheckpoint(int64_t job_id) {
  Stmt s(db_, "SELECT episodes, data FROM checkpoints WHERE job_id = ?");
  if (!s.ok()) return Error("get checkpoint");
  s.Int(1, job_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return std::optional<std::pair<int64_t, std::string>>();
  if (rc != SQLITE_ROW) return Error("get checkpoint");
  const auto* bytes = static_cast<const char*>(sqlite3_column_blob(s.get(), 1));
  const int size = sqlite3_column_bytes(s.get(), 1);
  return std::optional<std::pair<int64_t, std::string>>(
      std::make_pair(s.ColInt(0), std::string(bytes == nullptr ? "" : bytes, size)));
}

Status Store::CheckSweep(int64_t sweep_id) {
  Stmt s(db_, "SELECT 1 FROM sweeps WHERE id = ?");
  if (!s.ok()) return Error("find sweep");
  s.Int(1, sweep_id);
  const int rc = s.Step();
  if (rc == SQLITE_ROW) return Status::Ok();
  if (rc == SQLITE_DONE) return Status::NotFound("no sweep " + std::to_string(sweep_id));
  return Error("find sweep");
}

StatusOr<std::vector<SweepJob>> Store::SweepJobs(int64_t sweep_id) {
  Stmt s(db_, "SELECT id, idx, params, status, episodes FROM jobs WHERE sweep_id = ? ORDER BY idx");
  if (!s.ok()) return Error("sweep jobs");
  s.Int(1, sweep_id);
  std::vector<SweepJob> out;
  while (s.Step() == SQLITE_ROW) {
    out.push_back({s.ColInt(0), s.ColInt(1), s.ColText(2), s.ColJobStatus(3), s.ColInt(4)});
  }
  return out;
}

StatusOr<StoredSweep> Store::GetSweep(int64_t sweep_id) {
  Stmt s(db_, "SELECT name, spec, episodes_per_job, status FROM sweeps WHERE id = ?");
  if (!s.ok()) return Error("get sweep");
  s.Int(1, sweep_id);
  if (s.Step() != SQLITE_ROW) return Status::NotFound("no sweep " + std::to_string(sweep_id));
  return StoredSweep{s.ColText(0), s.ColText(1), s.ColInt(2), s.ColSweepStatus(3)};
}

StatusOr<std::optional<double>> Store::MeanReward(int64_t job_id, int64_t from, int64_t to) {
  Stmt s(db_,
         "SELECT AVG(total_reward) FROM episodes WHERE job_id = ? AND episode >= ? AND "
         "episode < ?");
  if (!s.ok()) return Error("mean reward");
  s.Int(1, job_id);
  s.Int(2, from);
  s.Int(3, to);
  if (s.Step() != SQLITE_ROW) return Error("mean reward");
  const double v = s.ColReal(0);
  return std::isnan(v) ? std::nullopt : std::optional<double>(v);
}

StatusOr<std::optional<double>> Store::LastEvaluation(int64_t job_id, int64_t to) {
  Stmt s(db_,
         "SELECT eval_reward FROM episodes WHERE job_id = ? AND episode < ? AND eval_reward IS "
         "NOT NULL ORDER BY episode DESC LIMIT 1");
  if (!s.ok()) return Error("last evaluation");
  s.Int(1, job_id);
  s.Int(2, to);
  if (s.Step() != SQLITE_ROW) return std::optional<double>();
  return std::optional<double>(s.ColReal(0));
}

StatusOr<std::vector<EpisodeResult>> Store::Episodes(int64_t job_id) {
  return EpisodesPage(job_id, 0, INT64_MAX);
}

StatusOr<std::vector<CurveBucket>> Store::Curves(
    int64_t sweep_id, int64_t width, const std::vector<std::pair<int64_t, int64_t>>& from) {
  MCSWEEP_RETURN_IF_ERROR(CheckSweep(sweep_id));
  // Rows come in (job, episode) order, each job's contiguous, straight off the indexes; the
  // buckets are summed here as they pass (a GROUP BY would sort a million rows first).
  std::vector<CurveBucket> out;
  double reward = 0, steps = 0, eval = 0;
  int64_t evals = 0;
  auto close = [&] {
    if (out.empty() || out.back().count == 0) return;
    CurveBucket& b = out.back();
    b.reward = reward / static_cast<double>(b.count);
    b.steps = steps / static_cast<double>(b.count);
    b.eval = evals > 0 ? eval / static_cast<double>(evals) : std::nan("");
  };
  auto read = [&](Stmt& s) {
    while (s.Step() == SQLITE_ROW) {
      const int64_t job = s.ColInt(0);
      const int64_t bucket = s.ColInt(1) / width;
      if (out.empty() || out.back().job_id != job || out.back().bucket != bucket) {
        close();
        out.push_back(CurveBucket{job, bucket, 0, 0, 0, 0});
        reward = steps = eval = 0;
        evals = 0;
      }
      CurveBucket& b = out.back();
      ++b.count;
      reward += s.ColReal(2);
      steps += static_cast<double>(s.ColInt(3));
      if (sqlite3_column_type(s.get(), 4) != SQLITE_NULL) {
        eval += s.ColReal(4);
        ++evals;
      }
    }
    close();
  };
  if (from.empty()) {
    Stmt s(db_,
           "SELECT e.job_id, e.episode, e.total_reward, e.steps, e.eval_reward FROM jobs j "
           "JOIN episodes e ON e.job_id = j.id WHERE j.sweep_id = ? ORDER BY j.idx, e.episode");
    if (!s.ok()) return Error("curves");
    s.Int(1, sweep_id);
    read(s);
    return out;
  }
  Stmt owner(db_, "SELECT 1 FROM jobs WHERE id = ? AND sweep_id = ?");
  Stmt s(db_,
         "SELECT job_id, episode, total_reward, steps, eval_reward FROM episodes "
         "WHERE job_id = ? AND episode >= ? ORDER BY episode");
  if (!owner.ok() || !s.ok()) return Error("curves");
  for (const auto& [job, bucket] : from) {
    owner.Reset();
    owner.Int(1, job);
    owner.Int(2, sweep_id);
    if (owner.Step() != SQLITE_ROW) {
      return Status::NotFound("no job " + std::to_string(job) + " in sweep " +
                              std::to_string(sweep_id));
    }
    s.Reset();
    s.Int(1, job);
    s.Int(2, bucket > INT64_MAX / width ? INT64_MAX : bucket * width);
    read(s);
  }
  return out;
}

StatusOr<std::vector<EpisodeResult>> Store::EpisodesPage(int64_t job_id, int64_t from,
                                                         int64_t limit) {
  Stmt s(db_,
         "SELECT episode, total_reward, steps, reached_goal, epsilon, seconds, eval_reward "
         "FROM episodes WHERE job_id = ? AND episode >= ? ORDER BY episode LIMIT ?");
  if (!s.ok()) return Error("episodes");
  s.Int(1, job_id);
  s.Int(2, from);
  s.Int(3, limit);
  std::vector<EpisodeResult> out;
  while (s.Step() == SQLITE_ROW) {
    EpisodeResult r;
    r.episode = s.ColInt(0);
    r.total_reward = s.ColReal(1);
    r.steps = s.ColInt(2);
    r.reached_goal = s.ColInt(3) != 0;
    r.epsilon = s.ColReal(4);
    r.seconds = s.ColReal(5);
    r.eval_reward = s.ColReal(6);
    out.push_back(r);
  }
  if (out.empty()) {
    Stmt exists(db_, "SELECT 1 FROM jobs WHERE id = ?");
    exists.Int(1, job_id);
    if (exists.Step() != SQLITE_ROW) return Status::NotFound("no job " + std::to_string(job_id));
  }
  return out;
}

}  // namespace mcsweep
