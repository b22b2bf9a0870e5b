// Population-based training in the store: its lineage, and the checkpoints and parameters a
// generation's decisions hand from one job to another.
#include <sqlite3.h>

#include <cmath>

#include "common/database/statement.h"
#include "coordinator/store.h"

namespace mcsweep {

StatusOr<std::map<int64_t, int64_t>> Store::CheckpointEpisodes(int64_t sweep_id) {
  Stmt s(db_,
         "SELECT c.job_id, c.episodes FROM checkpoints c JOIN jobs j ON j.id = c.job_id "
         "WHERE j.sweep_id = ?");
  if (!s.ok()) return Error("checkpoint episodes");
  s.Int(1, sweep_id);
  std::map<int64_t, int64_t> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out[s.ColInt(0)] = s.ColInt(1);
  if (rc != SQLITE_DONE) return Error("checkpoint episodes");
  return out;
}

StatusOr<std::map<int64_t, int64_t>> Store::LineageReached(int64_t sweep_id) {
  Stmt s(db_, "SELECT job_id, MAX(generation) FROM pbt_lineage WHERE sweep_id = ? GROUP BY job_id");
  if (!s.ok()) return Error("lineage reached");
  s.Int(1, sweep_id);
  std::map<int64_t, int64_t> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out[s.ColInt(0)] = s.ColInt(1);
  if (rc != SQLITE_DONE) return Error("lineage reached");
  return out;
}

Status Store::PutPbtGeneration(const std::vector<LineageStep>& steps, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("put pbt generation"));
  MCSWEEP_RETURN_IF_ERROR(Begin());
  Stmt insert(db_,
              "INSERT OR IGNORE INTO pbt_lineage (sweep_id, job_id, generation, episode, member, "
              "parent_job_id, parent_member, params, score) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
  Stmt params(db_, "UPDATE jobs SET params = ? WHERE id = ?");
  Stmt copy(db_,
            "INSERT OR REPLACE INTO checkpoints (job_id, episodes, data, saved_at) "
            "SELECT ?, episodes, data, ? FROM checkpoints WHERE job_id = ? AND episodes = ?");
  const auto fail = [&](Status s) {
    Rollback();
    return s;
  };
  for (const LineageStep& step : steps) {
    insert.Reset();
    insert.Int(1, step.sweep_id);
    insert.Int(2, step.job_id);
    insert.Int(3, step.generation);
    insert.Int(4, step.episode);
    insert.Int(5, step.member);
    if (step.parent_job_id != 0) {
      insert.Int(6, step.parent_job_id);
      insert.Int(7, step.parent_member);
    } else {
      sqlite3_bind_null(insert.get(), 6);
      sqlite3_bind_null(insert.get(), 7);
    }
    insert.Text(8, step.params_json);
    if (std::isfinite(step.score)) {
      insert.Real(9, step.score);
    } else {
      sqlite3_bind_null(insert.get(), 9);
    }
    if (insert.Step() != SQLITE_DONE) return fail(Error("put pbt generation"));
    if (!step.exploited()) continue;
    params.Reset();
    params.Text(1, step.params_json);
    params.Int(2, step.job_id);
    if (params.Step() != SQLITE_DONE) return fail(Error("put pbt generation"));
    copy.Reset();
    copy.Int(1, step.job_id);
    copy.Real(2, now);
    copy.Int(3, step.parent_job_id);
    copy.Int(4, step.episode);
    if (copy.Step() != SQLITE_DONE) return fail(Error("put pbt generation"));
    if (sqlite3_changes(db_) != 1) {
      return fail(Status::InvalidArgument(
          "job " + std::to_string(step.parent_job_id) + " has no checkpoint at episode " +
          std::to_string(step.episode) + " for job " + std::to_string(step.job_id) + " to take"));
    }
  }
  return Commit();
}

}  // namespace mcsweep
