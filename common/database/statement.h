// A prepared SQLite statement freed at scope exit, with typed binds and columns: how the read
// model and the coordinator's store run their queries. Internal to the database code.
#ifndef MCSWEEP_COMMON_DATABASE_STATEMENT_H_
#define MCSWEEP_COMMON_DATABASE_STATEMENT_H_

#include <sqlite3.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>

#include "common/job_status.h"

namespace mcsweep {

// The statements a connection runs again and again, each prepared once: preparing one with a
// subquery or a trigger behind it costs more than running it (a job's end, before: a quarter of
// the coordinator's time between short jobs). Cleared before its connection closes.
class StatementCache {
 public:
  explicit StatementCache(sqlite3* db) : db_(db) {}
  ~StatementCache() { Clear(); }
  StatementCache(const StatementCache&) = delete;
  StatementCache& operator=(const StatementCache&) = delete;
  // The statement of `sql`, prepared the first time it is asked for; nullptr (and *rc its error)
  // when it does not prepare.
  sqlite3_stmt* Get(const std::string& sql, int* rc) {
    auto it = cache_.find(sql);
    if (it == cache_.end()) {
      sqlite3_stmt* s = nullptr;
      *rc = sqlite3_prepare_v3(db_, sql.c_str(), -1, SQLITE_PREPARE_PERSISTENT, &s, nullptr);
      if (*rc != SQLITE_OK) return nullptr;
      it = cache_.emplace(sql, s).first;
    }
    *rc = SQLITE_OK;
    return it->second;
  }
  void Clear() {
    for (auto& [sql, s] : cache_) sqlite3_finalize(s);
    cache_.clear();
  }

 private:
  sqlite3* db_;
  std::unordered_map<std::string, sqlite3_stmt*> cache_;
};

// For the queries that are not on the hot path; from a StatementCache for those that are (reset
// and unbound at scope exit instead of freed).
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) { rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr); }
  Stmt(sqlite3* db, const std::string& sql) : Stmt(db, sql.c_str()) {}
  Stmt(StatementCache& cache, const std::string& sql) : borrowed_(true) {
    stmt_ = cache.Get(sql, &rc_);
  }
  ~Stmt() {
    if (!borrowed_) {
      sqlite3_finalize(stmt_);
    } else if (stmt_ != nullptr) {
      sqlite3_reset(stmt_);
      sqlite3_clear_bindings(stmt_);
    }
  }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool ok() const { return rc_ == SQLITE_OK; }
  sqlite3_stmt* get() { return stmt_; }
  int Step() {
    const int rc = sqlite3_step(stmt_);
    failed_ = failed_ || (rc != SQLITE_ROW && rc != SQLITE_DONE);
    return rc;
  }
  // Whether a step failed (an I/O error, JSON that is not JSON in a block) rather than ending:
  // a `while (Step() == SQLITE_ROW)` loop stops at either, and only this tells them apart.
  bool failed() const { return failed_; }
  // Ready to step again, with new bindings.
  void Reset() {
    sqlite3_reset(stmt_);
    failed_ = false;
  }
  void Int(int i, int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
  void Real(int i, double v) { sqlite3_bind_double(stmt_, i, v); }
  void Null(int i) { sqlite3_bind_null(stmt_, i); }
  void Text(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  void Blob(int i, const std::string& v) {
    sqlite3_bind_blob(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  int64_t ColInt(int i) { return sqlite3_column_int64(stmt_, i); }
  std::string ColBlob(int i) {
    const auto* bytes = static_cast<const char*>(sqlite3_column_blob(stmt_, i));
    return bytes == nullptr ? std::string() : std::string(bytes, sqlite3_column_bytes(stmt_, i));
  }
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
  int rc_ = SQLITE_OK;
  bool borrowed_ = false;
  bool failed_ = false;
};

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_DATABASE_STATEMENT_H_
