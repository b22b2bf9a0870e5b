// Population-based training in the store: its lineage, and the checkpoints and parameters a
// generation's decisions hand from one job to another.
#include <sqlite3.h>

#include <cmath>

#include "common/database/statement.h"
#include "coordinator/store.h"

namespace mcsweep {
namespace {

// `step` into pbt_lineage by `insert` (reset and bound here); false on the store's error.
bool InsertStep(Stmt& insert, const LineageStep& step) {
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
  return insert.Step() == SQLITE_DONE;
}

}  // namespace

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

StatusOr<std::map<int64_t, std::vector<int64_t>>> Store::HeldPbtStates(int64_t sweep_id) {
  Stmt s(db_,
         "SELECT h.job_id, h.episode FROM pbt_states h JOIN jobs j ON j.id = h.job_id "
         "WHERE j.sweep_id = ? ORDER BY h.job_id, h.episode");
  if (!s.ok()) return Error("held pbt states");
  s.Int(1, sweep_id);
  std::map<int64_t, std::vector<int64_t>> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out[s.ColInt(0)].push_back(s.ColInt(1));
  if (rc != SQLITE_DONE) return Error("held pbt states");
  return out;
}

StatusOr<std::map<int64_t, std::vector<int64_t>>> Store::PbtTakes(int64_t sweep_id) {
  Stmt s(db_,
         "SELECT job_id, generation FROM pbt_lineage WHERE sweep_id = ? AND generation > 0 AND "
         "parent_job_id != job_id ORDER BY job_id, generation");
  if (!s.ok()) return Error("pbt takes");
  s.Int(1, sweep_id);
  std::map<int64_t, std::vector<int64_t>> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out[s.ColInt(0)].push_back(s.ColInt(1));
  if (rc != SQLITE_DONE) return Error("pbt takes");
  return out;
}

Status Store::DropHeldPbtStates(int64_t sweep_id) {
  Stmt s(db_, "DELETE FROM pbt_states WHERE job_id IN (SELECT id FROM jobs WHERE sweep_id = ?)");
  s.Int(1, sweep_id);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("drop held pbt states");
}

Status Store::PutPbtGeneration(const std::vector<LineageStep>& steps, double now,
                               std::optional<HeldStates> held) {
  MCSWEEP_RETURN_IF_ERROR(Injected("put pbt generation"));
  MCSWEEP_RETURN_IF_ERROR(Begin());
  Stmt insert(db_,
              "INSERT OR IGNORE INTO pbt_lineage (sweep_id, job_id, generation, episode, member, "
              "parent_job_id, parent_member, params, score) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
  Stmt params(db_, "UPDATE jobs SET params = ? WHERE id = ?");
  // The parent's checkpoint at the episode, else (asynchronous) the state held for it there.
  Stmt copy(db_,
            "INSERT OR REPLACE INTO checkpoints (job_id, episodes, data, saved_at) "
            "SELECT ?1, e, d, ?2 FROM (SELECT episodes AS e, data AS d, 0 AS o FROM checkpoints "
            "WHERE job_id = ?3 AND episodes = ?4 UNION ALL SELECT episode, data, 1 FROM "
            "pbt_states WHERE job_id = ?3 AND episode = ?4 ORDER BY o LIMIT 1)");
  Stmt hold(db_,
            "INSERT OR REPLACE INTO pbt_states (job_id, episode, data) "
            "SELECT job_id, episodes, data FROM checkpoints WHERE job_id = ? AND episodes = ?");
  Stmt drop(db_,
            "DELETE FROM pbt_states WHERE episode < ? AND job_id IN "
            "(SELECT id FROM jobs WHERE sweep_id = ?)");
  const auto write = [&](const LineageStep& step) -> Status {
    if (!InsertStep(insert, step)) return Error("put pbt generation");
    if (step.exploited()) {
      params.Reset();
      params.Text(1, step.params_json);
      params.Int(2, step.job_id);
      copy.Reset();
      copy.Int(1, step.job_id);
      copy.Real(2, now);
      copy.Int(3, step.parent_job_id);
      copy.Int(4, step.episode);
      if (params.Step() != SQLITE_DONE || copy.Step() != SQLITE_DONE) {
        return Error("put pbt generation");
      }
      if (sqlite3_changes(db_) != 1) {
        return Status::InvalidArgument(
            "job " + std::to_string(step.parent_job_id) + " has no checkpoint at episode " +
            std::to_string(step.episode) + " for job " + std::to_string(step.job_id) + " to take");
      }
    }
    // A job that took another's state gives none at that generation: nothing to hold.
    if (!held || step.generation == 0 || step.exploited()) return Status::Ok();
    hold.Reset();
    hold.Int(1, step.job_id);
    hold.Int(2, step.episode);
    return hold.Step() == SQLITE_DONE ? Status::Ok() : Error("put pbt generation");
  };
  for (const LineageStep& step : steps) {
    if (Status s = write(step); !s.ok()) {
      Rollback();
      return s;
    }
  }
  if (held) {
    drop.Int(1, held->drop_before);
    drop.Int(2, held->sweep_id);
    if (drop.Step() != SQLITE_DONE) {
      const Status e = Error("put pbt generation");
      Rollback();
      return e;
    }
  }
  return Commit();
}

}  // namespace mcsweep
