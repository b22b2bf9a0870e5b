#include "client/agents/evaluation_store.h"

#include <sqlite3.h>

#include "common/database/database_file.h"
#include "common/database/statement.h"

namespace mcsweep {
namespace {

// The database's handle, closed at scope exit.
struct Handle {
  sqlite3* db = nullptr;
  ~Handle() { sqlite3_close(db); }
};

Status Failed(sqlite3* db, const std::string& path, const std::string& what) {
  return Status::IoError("cannot " + what + " in '" + path + "': " + sqlite3_errmsg(db));
}

Status Exec(sqlite3* db, const std::string& path, const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) == SQLITE_OK) return Status::Ok();
  const std::string msg = err != nullptr ? err : sqlite3_errmsg(db);
  sqlite3_free(err);
  return Status::IoError("cannot write '" + path + "': " + msg);
}

Status Insert(sqlite3* db, const std::string& path, const StoredEvaluation& e, double now) {
  Stmt old(db,
           "DELETE FROM evaluation_episodes WHERE evaluation_id IN (SELECT id FROM evaluations "
           "WHERE job_id = ? AND first_seed = ? AND last_seed = ? AND episodes = ? AND "
           "max_steps = ?)");
  Stmt old_row(db,
               "DELETE FROM evaluations WHERE job_id = ? AND first_seed = ? AND last_seed = ? "
               "AND episodes = ? AND max_steps = ?");
  for (Stmt* s : {&old, &old_row}) {
    s->Int(1, e.job_id);
    s->Int(2, static_cast<int64_t>(e.first_seed));
    s->Int(3, static_cast<int64_t>(e.last_seed));
    s->Int(4, e.episodes);
    s->Int(5, e.max_steps);
    if (s->Step() != SQLITE_DONE) return Failed(db, path, "replace an evaluation");
  }
  Stmt row(db,
           "INSERT INTO evaluations (job_id, model_episodes, first_seed, last_seed, episodes, "
           "max_steps, created_at) VALUES (?, ?, ?, ?, ?, ?, ?)");
  row.Int(1, e.job_id);
  row.Int(2, e.model_episodes);
  row.Int(3, static_cast<int64_t>(e.first_seed));
  row.Int(4, static_cast<int64_t>(e.last_seed));
  row.Int(5, e.episodes);
  row.Int(6, e.max_steps);
  row.Real(7, now);
  if (row.Step() != SQLITE_DONE) return Failed(db, path, "store an evaluation");
  const int64_t id = sqlite3_last_insert_rowid(db);
  Stmt episode(db,
               "INSERT INTO evaluation_episodes (evaluation_id, seed, episode, total_reward, "
               "steps, reached_goal) VALUES (?, ?, ?, ?, ?, ?)");
  for (const EvaluationEpisode& r : e.rows) {
    episode.Reset();
    episode.Int(1, id);
    episode.Int(2, static_cast<int64_t>(r.seed));
    episode.Int(3, r.episode);
    episode.Real(4, r.total_reward);
    episode.Int(5, r.steps);
    episode.Int(6, r.reached_goal ? 1 : 0);
    if (episode.Step() != SQLITE_DONE) return Failed(db, path, "store an evaluation's episodes");
  }
  return Status::Ok();
}

}  // namespace

Status SaveEvaluations(const std::string& path, const std::vector<StoredEvaluation>& evaluations,
                       double now) {
  auto file = OpenDatabaseFile(path, /*read_only=*/false);
  if (!file.ok()) return file.status();
  Handle h{file->db};
  if (file->empty) {
    return Status::InvalidArgument("'" + path + "' is not an mcsweep database (no tables)");
  }
  // A running coordinator holds the lock for a round at a time: wait for it longer than it does.
  sqlite3_busy_timeout(h.db, 10000);
  MCSWEEP_RETURN_IF_ERROR(Exec(h.db, path, kModelTablesSql));
  MCSWEEP_RETURN_IF_ERROR(Exec(h.db, path, "BEGIN IMMEDIATE"));
  for (const StoredEvaluation& e : evaluations) {
    if (const Status s = Insert(h.db, path, e, now); !s.ok()) {
      sqlite3_exec(h.db, "ROLLBACK", nullptr, nullptr, nullptr);
      return s;
    }
  }
  return Exec(h.db, path, "COMMIT");
}

}  // namespace mcsweep
