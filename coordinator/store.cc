#include "coordinator/store.h"

#include <fmt/format.h>
#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <set>
#include <thread>

#include "common/database/objective_sql.h"
#include "common/database/statement.h"
#include "common/sweep_expansion.h"
#include "common/text.h"

namespace mcsweep {

std::string SpecHash(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return fmt::format("{:016x}", h);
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

Store::Store(sqlite3* db, std::string path, bool scheduler_columns)
    : ResultsReader(db, std::move(path), scheduler_columns) {}

Store::~Store() {  // the statements before the connection ~ResultsReader closes
  sqlite3_finalize(insert_block_);
  sqlite3_finalize(blocks_before_);
  sqlite3_finalize(add_episode_count_);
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
                                     QueuedJobs* created) {
  MCSWEEP_RETURN_IF_ERROR(Injected("create sweep"));
  QueuedJobs records;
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
  if (const Status s = InsertObjectives(sweep_id, sweep.objectives); !s.ok()) {
    Rollback();
    return s;
  }
  if (const Status s = InsertWarmTrials(sweep_id, sweep.warm); !s.ok()) {
    Rollback();
    return s;
  }
  records.episodes = sweep.episodes_per_job;
  if (const Status s = InsertJobs(sweep_id, 0, jobs, &records); !s.ok()) {
    Rollback();
    return s;
  }
  MCSWEEP_RETURN_IF_ERROR(Commit());
  if (created != nullptr) *created = std::move(records);
  return sweep_id;
}

Status Store::InsertObjectives(int64_t sweep_id, const std::vector<Objective>& given) {
  const std::vector<Objective> objectives = given.empty() ? std::vector<Objective>(1) : given;
  Stmt ins(db_,
           "INSERT INTO objectives (sweep_id, position, kind, metric, mode, last_episodes, "
           "over_seeds) VALUES (?, ?, ?, ?, ?, ?, ?)");
  if (!ins.ok()) return Error("insert objective");
  for (size_t i = 0; i < objectives.size(); ++i) {
    const Objective& o = objectives[i];
    ins.Reset();
    ins.Int(1, sweep_id);
    ins.Int(2, static_cast<int64_t>(i));
    ins.Text(3, std::string(KindName(o.kind)));
    if (o.kind == Objective::Kind::kMetric) {
      ins.Text(4, o.metric);
    } else {
      ins.Null(4);
    }
    ins.Text(5, std::string(o.Mode()));
    ins.Int(6, o.window);
    ins.Text(7, o.OverSeedsName());
    if (ins.Step() != SQLITE_DONE) return Error("insert objective");
  }
  return Status::Ok();
}

Status Store::InsertJobs(int64_t sweep_id, int64_t first_index, const std::vector<JobSpec>& jobs,
                         QueuedJobs* created) {
  Stmt job(db_, "INSERT INTO jobs (sweep_id, idx, params, seed) VALUES (?, ?, ?, ?)");
  if (!job.ok()) return Error("insert job");
  created->sweep_id = sweep_id;
  created->ids.reserve(created->ids.size() + jobs.size());
  std::string params;
  for (size_t i = 0; i < jobs.size(); ++i) {
    // A configuration's seeds share its parameters: their text is written once.
    if (i == 0 || !jobs[i].params.SharesValuesWith(jobs[i - 1].params)) {
      params = jobs[i].params.ToJson();
    }
    sqlite3_reset(job.get());
    job.Int(1, sweep_id);
    job.Int(2, first_index + static_cast<int64_t>(i));
    sqlite3_bind_text(job.get(), 3, params.data(), static_cast<int>(params.size()), SQLITE_STATIC);
    job.Int(4, static_cast<int64_t>(jobs[i].seed));
    if (job.Step() != SQLITE_DONE) return Error("insert job");
    created->ids.push_back(sqlite3_last_insert_rowid(db_));
  }
  if (jobs.empty()) return Status::Ok();
  // Counted here, all at once (job_counts: the table's triggers count every later change).
  Stmt count(db_,
             "INSERT INTO job_counts (sweep_id, status, jobs, episodes, started, unrun) SELECT "
             "?1, " +
                 SqlName(JobStatus::kQueued) +
                 ", ?2, 0, 0, ?2 * episodes_per_job FROM sweeps WHERE id = ?1 ON CONFLICT "
                 "(sweep_id, status) DO UPDATE SET jobs = jobs + excluded.jobs, unrun = unrun + "
                 "excluded.unrun");
  count.Int(1, sweep_id);
  count.Int(2, static_cast<int64_t>(jobs.size()));
  return count.ok() && count.Step() == SQLITE_DONE ? Status::Ok() : Error("count jobs");
}

Status Store::AddJobs(int64_t sweep_id, const std::vector<JobSpec>& jobs, QueuedJobs* created) {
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
  QueuedJobs records;
  records.episodes = sweep.ColInt(1);
  const Status s = InsertJobs(sweep_id, sweep.ColInt(2), jobs, &records);
  if (!s.ok()) {
    Rollback();
    return s;
  }
  MCSWEEP_RETURN_IF_ERROR(Commit());
  if (created != nullptr) *created = std::move(records);
  return Status::Ok();
}

Status Store::ExtendSweep(int64_t sweep_id, const std::string& spec_text,
                          const std::string& identity, int64_t planned_jobs,
                          const std::vector<JobSpec>& jobs, QueuedJobs* created) {
  MCSWEEP_RETURN_IF_ERROR(Injected("extend sweep"));
  MCSWEEP_RETURN_IF_ERROR(Begin());
  Stmt sweep(db_, "UPDATE sweeps SET spec = ?, spec_hash = ?, jobs = ?, status = " +
                      SqlName(SweepStatus::kActive) + " WHERE id = ?");
  sweep.Text(1, spec_text);
  sweep.Text(2, SpecHash(identity));
  sweep.Int(3, planned_jobs);
  sweep.Int(4, sweep_id);
  if (!sweep.ok() || sweep.Step() != SQLITE_DONE || sqlite3_changes(db_) != 1) {
    const Status s = Error("extend sweep");
    Rollback();
    return s;
  }
  Stmt read(db_,
            "SELECT s.algorithm, s.episodes_per_job, (SELECT COUNT(*) FROM jobs WHERE sweep_id "
            "= s.id) FROM sweeps s WHERE s.id = ?");
  read.Int(1, sweep_id);
  if (!read.ok() || read.Step() != SQLITE_ROW) {
    Rollback();
    return Status::NotFound("no sweep " + std::to_string(sweep_id));
  }
  QueuedJobs records;
  records.episodes = read.ColInt(1);
  if (const Status s = InsertJobs(sweep_id, read.ColInt(2), jobs, &records); !s.ok()) {
    Rollback();
    return s;
  }
  MCSWEEP_RETURN_IF_ERROR(Commit());
  if (created != nullptr) *created = std::move(records);
  return Status::Ok();
}

StatusOr<std::vector<int64_t>> Store::ActiveSweeps() {
  Stmt s(db_,
         "SELECT id FROM sweeps WHERE status = " + SqlName(SweepStatus::kActive) + " ORDER BY id");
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
         ", COALESCE((SELECT MAX(r.attempts) FROM job_retries r WHERE r.job_id = j.id), 0)"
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
  r.retry_base = s.ColInt(10);
  return r;
}
}  // namespace

StatusOr<std::vector<JobRecord>> Store::UnfinishedJobs() {
  Stmt s(db_, (JobColumns(scheduler_columns_) + "WHERE j.status IN " + SqlUnendedJobStatuses() +
               " ORDER BY j.id")
                  .c_str());
  if (!s.ok()) return Error("unfinished jobs");
  std::vector<JobRecord> out;
  while (s.Step() == SQLITE_ROW) out.push_back(ReadJob(s));
  return out;
}

StatusOr<std::vector<JobRecord>> Store::JobRecords(const std::vector<int64_t>& ids) {
  Stmt s(db_, JobColumns(scheduler_columns_) + "WHERE j.id = ?");
  if (!s.ok()) return Error("read jobs");
  std::vector<JobRecord> out;
  out.reserve(ids.size());
  for (const int64_t id : ids) {
    s.Reset();
    s.Int(1, id);
    const int rc = s.Step();
    if (rc == SQLITE_DONE) return Status::NotFound("no job " + std::to_string(id));
    if (rc != SQLITE_ROW) return Error("read jobs");
    out.push_back(ReadJob(s));
  }
  return out;
}

Status Store::CancelQueued(int64_t sweep_id, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("cancel queued"));
  Stmt s(db_,
         "UPDATE jobs SET status = " + SqlName(JobStatus::kCancelled) +
             ", finished_at = ? WHERE sweep_id = ? AND status = " + SqlName(JobStatus::kQueued));
  s.Real(1, now);
  s.Int(2, sweep_id);
  return s.ok() && s.Step() == SQLITE_DONE ? Status::Ok() : Error("cancel queued jobs");
}

StatusOr<std::vector<JobRecord>> Store::ResumeCancelled(int64_t sweep_id) {
  MCSWEEP_RETURN_IF_ERROR(Injected("resume cancelled"));
  MCSWEEP_RETURN_IF_ERROR(Begin());
  const auto fail = [this](const char* what) {
    const Status s = Error(what);
    Rollback();
    return s;
  };
  Stmt read(db_, (JobColumns(scheduler_columns_) + "WHERE j.sweep_id = ? AND j.status = " +
                  SqlName(JobStatus::kCancelled) + " ORDER BY j.id")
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
  Stmt sweep(db_, "UPDATE sweeps SET status = " + SqlName(SweepStatus::kActive) + " WHERE id = ?");
  sweep.Int(1, sweep_id);
  if (!sweep.ok() || sweep.Step() != SQLITE_DONE) return fail("resume sweep");
  Stmt jobs(db_, "UPDATE jobs SET status = " + SqlName(JobStatus::kQueued) +
                     ", error = '', finished_at = NULL WHERE sweep_id = ? AND status = " +
                     SqlName(JobStatus::kCancelled));
  jobs.Int(1, sweep_id);
  if (!jobs.ok() || jobs.Step() != SQLITE_DONE) return fail("requeue cancelled jobs");
  MCSWEEP_RETURN_IF_ERROR(Commit());
  return out;
}

namespace {

// Which of `sweep_id`'s jobs a retry takes: `asked`, each of them failed, or all its failed ones.
StatusOr<std::vector<JobRecord>> FailedToRetry(Store& store, sqlite3* db, bool scheduler_columns,
                                               int64_t sweep_id,
                                               const std::vector<int64_t>& asked) {
  std::vector<JobRecord> out;
  if (asked.empty()) {
    Stmt read(db, (JobColumns(scheduler_columns) + "WHERE j.sweep_id = ? AND j.status = " +
                   SqlName(JobStatus::kFailed) + " ORDER BY j.id")
                      .c_str());
    if (!read.ok()) return Status::IoError(std::string("read failed jobs: ") + sqlite3_errmsg(db));
    read.Int(1, sweep_id);
    while (read.Step() == SQLITE_ROW) out.push_back(ReadJob(read));
    return out;
  }
  for (const int64_t id : std::set<int64_t>(asked.begin(), asked.end())) {
    auto job = store.GetJob(id);
    if (!job.ok()) return Status::InvalidArgument("job " + std::to_string(id) + ": no such job");
    if (job->job.sweep_id != sweep_id) {
      return Status::InvalidArgument(
          fmt::format("job {} is sweep {}'s, not sweep {}'s", id, job->job.sweep_id, sweep_id));
    }
    if (job->status != JobStatus::kFailed) {
      return Status::InvalidArgument(
          fmt::format("job {} is {}, not failed: only a failed job is "
                      "retried",
                      id, JobStatusName(job->status)));
    }
    out.push_back(std::move(job).value());
  }
  return out;
}

}  // namespace

StatusOr<std::vector<JobRecord>> Store::RetryFailed(int64_t sweep_id,
                                                    const std::vector<int64_t>& job_ids,
                                                    double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("retry failed"));
  MCSWEEP_RETURN_IF_ERROR(Begin());
  auto jobs = FailedToRetry(*this, db_, scheduler_columns_, sweep_id, job_ids);
  if (!jobs.ok() || jobs->empty()) {
    Rollback();
    return jobs;
  }
  const auto fail = [this](const char* what) {
    const Status s = Error(what);
    Rollback();
    return s;
  };
  // The statements run for each job, in order; the first records what its failed run had.
  std::vector<std::unique_ptr<Stmt>> steps;
  steps.push_back(std::make_unique<Stmt>(
      db_,
      "INSERT INTO job_retries (job_id, attempts, episodes, error, retried_at) "
      "SELECT id, attempts, episodes, COALESCE(error, ''), ? FROM jobs WHERE id = ?"));
  for (const char* table : {"episode_blocks", "checkpoints", "models", "job_devices"}) {
    steps.push_back(
        std::make_unique<Stmt>(db_, std::string("DELETE FROM ") + table + " WHERE job_id = ?"));
  }
  steps.push_back(std::make_unique<Stmt>(
      db_, "UPDATE jobs SET status = " + SqlName(JobStatus::kQueued) +
               ", episodes = 0, error = '', finished_at = NULL, last100_mean = NULL, "
               "best_reward = NULL, total_seconds = NULL, last_eval = NULL" +
               (scheduler_columns_ ? ", rung = NULL, reason = NULL" : "") + " WHERE id = ?"));
  for (JobRecord& job : *jobs) {
    for (size_t i = 0; i < steps.size(); ++i) {
      Stmt& st = *steps[i];
      if (!st.ok()) return fail("retry failed jobs");
      st.Reset();
      if (i == 0) {
        st.Real(1, now);
        st.Int(2, job.job.id);
      } else {
        st.Int(1, job.job.id);
      }
      if (st.Step() != SQLITE_DONE) return fail("retry failed jobs");
    }
    job.status = JobStatus::kQueued;
    job.episodes_stored = 0;
    job.rung = 0;
    job.retry_base = job.attempts;
  }
  Stmt sweep(db_, "UPDATE sweeps SET status = " + SqlName(SweepStatus::kActive) + " WHERE id = ?");
  sweep.Int(1, sweep_id);
  if (!sweep.ok() || sweep.Step() != SQLITE_DONE) return fail("retry: sweep active again");
  MCSWEEP_RETURN_IF_ERROR(Commit());
  return jobs;
}

Status Store::SetDevices(int64_t job_id, const std::string& devices) {
  Stmt s(*statements_, "INSERT OR REPLACE INTO job_devices (job_id, devices) VALUES (?, ?)");
  if (!s.ok()) return Error("set devices");
  s.Int(1, job_id);
  s.Text(2, devices);
  if (s.Step() != SQLITE_DONE) return Error("set devices");
  return Status::Ok();
}

StatusOr<JobRecord> Store::GetJob(int64_t job_id) {
  Stmt s(*statements_, (JobColumns(scheduler_columns_) + "WHERE j.id = ?").c_str());
  if (!s.ok()) return Error("get job");
  s.Int(1, job_id);
  if (s.Step() != SQLITE_ROW) return Status::NotFound("no job " + std::to_string(job_id));
  return ReadJob(s);
}

Status Store::MarkRunning(int64_t job_id, const std::string& worker, int64_t attempt, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark running"));
  Stmt s(*statements_, "UPDATE jobs SET status = " + SqlName(JobStatus::kRunning) +
                           ", worker = ?, attempts = ?, "
                           "started_at = COALESCE(started_at, ?) WHERE id = ?");
  s.Text(1, worker);
  s.Int(2, attempt);
  s.Real(3, now);
  s.Int(4, job_id);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("mark running");
}

Status Store::MarkQueued(int64_t job_id, int64_t attempts) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark queued"));
  Stmt s(*statements_, "UPDATE jobs SET status = " + SqlName(JobStatus::kQueued) +
                           ", worker = NULL, attempts = ? WHERE id = ?");
  s.Int(1, attempts);
  s.Int(2, job_id);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("mark queued");
}

namespace {

// ", col = value, ..." of what results reads of a job, from its episodes now (schema 7): set in
// the statement that ends it, and cleared by the next episode stored (Store::InsertEpisodes) or
// deleted (a retry), so that a value kept is the one ResultsReader would compute.
// The same text every time: made once, not at every job's end.
const std::string& KeepResults() {
  static const std::string text = [] {
    const JobResultsSql r = JobResultsOf("jobs.id");
    return ", last100_mean = " + r.last100_mean + ", best_reward = " + r.best_reward +
           ", total_seconds = " + r.total_seconds + ", last_eval = " + r.last_eval;
  }();
  return text;
}

}  // namespace

Status Store::MarkFinished(int64_t job_id, JobStatus status, const std::string& error, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark finished"));
  Stmt s(*statements_, "UPDATE jobs SET status = ?, error = NULLIF(?, ''), finished_at = ?" +
                           KeepResults() + " WHERE id = ?");
  s.Text(1, std::string(JobStatusName(status)));
  s.Text(2, error);
  s.Real(3, now);
  s.Int(4, job_id);
  if (s.Step() != SQLITE_DONE) return Error("mark finished");
  // A cancelled job may be resumed (its sweep submitted again): from its checkpoint, kept.
  return Ended(job_id, /*keep_checkpoint=*/status == JobStatus::kCancelled);
}

Status Store::MarkPaused(int64_t job_id, int rung) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark paused"));
  Stmt s(*statements_, "UPDATE jobs SET status = " + SqlName(JobStatus::kPaused) + ", rung = ?" +
                           KeepResults() + " WHERE id = ?");
  s.Int(1, rung);
  s.Int(2, job_id);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("mark paused");
}

Status Store::MarkStopped(int64_t job_id, int rung, const std::string& reason, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark stopped"));
  Stmt s(*statements_, "UPDATE jobs SET status = " + SqlName(JobStatus::kStopped) +
                           ", rung = ?, reason = ?, finished_at = ?" + KeepResults() +
                           " WHERE id = ?");
  s.Int(1, rung);
  s.Text(2, reason);
  s.Real(3, now);
  s.Int(4, job_id);
  if (s.Step() != SQLITE_DONE) return Error("mark stopped");
  return Ended(job_id);
}

Status Store::Ended(int64_t job_id, bool keep_checkpoint) {
  if (!keep_checkpoint) {
    Stmt drop(*statements_, "DELETE FROM checkpoints WHERE job_id = ?");
    drop.Int(1, job_id);
    if (drop.Step() != SQLITE_DONE) return Error("drop checkpoint");
  }
  // A sweep whose jobs have all ended is done.
  Stmt sweep(*statements_,
             "UPDATE sweeps SET status = " + SqlName(SweepStatus::kDone) +
                 " WHERE id = (SELECT sweep_id FROM jobs WHERE id = ?) AND status = " +
                 SqlName(SweepStatus::kActive) +
                 " AND NOT EXISTS (SELECT 1 FROM jobs WHERE sweep_id = sweeps.id AND status IN " +
                 SqlUnendedJobStatuses() +
                 ") AND (SELECT COUNT(*) FROM jobs WHERE sweep_id = sweeps.id) >= sweeps.jobs");
  sweep.Int(1, job_id);
  return sweep.Step() == SQLITE_DONE ? Status::Ok() : Error("mark sweep done");
}

Status Store::MarkSweepCancelled(int64_t sweep_id) {
  MCSWEEP_RETURN_IF_ERROR(Injected("mark sweep cancelled"));
  Stmt s(*statements_, "UPDATE sweeps SET status = " + SqlName(SweepStatus::kCancelled) +
                           " WHERE id = ? AND status = " + SqlName(SweepStatus::kActive));
  s.Int(1, sweep_id);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("cancel sweep");
}

StatusOr<int64_t> Store::InsertEpisodes(int64_t job_id, const std::vector<EpisodeResult>& rows) {
  MCSWEEP_RETURN_IF_ERROR(Injected("insert episodes"));
  // A batch's episodes are one run of indices (the claim checks hold it to that); each run is
  // stored apart from what is stored of it already (a batch sent again).
  int64_t inserted = 0;
  for (size_t begin = 0; begin < rows.size();) {
    size_t end = begin + 1;
    while (end < rows.size() && rows[end].episode == rows[end - 1].episode + 1) ++end;
    if (end < rows.size() && rows[end].episode <= rows[end - 1].episode) {
      return Status::InvalidArgument(fmt::format("job {}: episode {} follows episode {}", job_id,
                                                 rows[end].episode, rows[end - 1].episode));
    }
    auto n = InsertRun(job_id, rows.data() + begin, end - begin);
    if (!n.ok()) return n.status();
    inserted += *n;
    begin = end;
  }
  if (inserted > 0) {
    sqlite3_reset(add_episode_count_);
    sqlite3_bind_int64(add_episode_count_, 1, inserted);
    sqlite3_bind_int64(add_episode_count_, 2, job_id);
    if (sqlite3_step(add_episode_count_) != SQLITE_DONE) return Error("count episodes");
  }
  return inserted;
}

StatusOr<int64_t> Store::InsertRun(int64_t job_id, const EpisodeResult* rows, size_t n) {
  const int64_t first = rows[0].episode;
  const int64_t last = rows[n - 1].episode;
  // What is stored of [first, last], newest first: blocks never overlap, so the walk back ends
  // at the first that ends before `first` (at once, for a job's next batch).
  std::vector<std::pair<int64_t, int64_t>> stored;  // [from, to) each, descending
  sqlite3_reset(blocks_before_);
  sqlite3_bind_int64(blocks_before_, 1, job_id);
  sqlite3_bind_int64(blocks_before_, 2, last);
  int rc = SQLITE_ROW;
  while ((rc = sqlite3_step(blocks_before_)) == SQLITE_ROW) {
    const int64_t from = sqlite3_column_int64(blocks_before_, 0);
    const int64_t to = from + sqlite3_column_int64(blocks_before_, 1);
    if (to <= first) break;
    stored.emplace_back(from, to);
  }
  sqlite3_reset(blocks_before_);
  if (rc != SQLITE_ROW && rc != SQLITE_DONE) return Error("read stored episodes");
  int64_t inserted = 0;
  int64_t at = first;                                   // the next episode not known to be stored
  const auto store_until = [&](int64_t to) -> Status {  // stores [at, to)
    for (; at < to; at = std::min(to, at + kMaxBlockEpisodes)) {
      const int64_t count = std::min(to - at, kMaxBlockEpisodes);
      MCSWEEP_RETURN_IF_ERROR(
          EncodeEpisodeBlock(rows + (at - first), static_cast<size_t>(count), &block_text_));
      sqlite3_stmt* s = insert_block_;
      sqlite3_reset(s);
      sqlite3_bind_int64(s, 1, job_id);
      sqlite3_bind_int64(s, 2, at);
      sqlite3_bind_int64(s, 3, count);
      BindEpisodeBlock(s, 4, block_text_);
      if (sqlite3_step(s) != SQLITE_DONE) return Error("insert episodes");
      inserted += count;
    }
    return Status::Ok();
  };
  for (auto it = stored.rbegin(); it != stored.rend(); ++it) {
    MCSWEEP_RETURN_IF_ERROR(store_until(std::min(it->first, last + 1)));
    at = std::max(at, it->second);
  }
  MCSWEEP_RETURN_IF_ERROR(store_until(last + 1));
  return inserted;
}

}  // namespace mcsweep
