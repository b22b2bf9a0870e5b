// A job's latest checkpoint in the store, kept until the job ends (Store::Ended drops it), and
// its trained model, kept as its sweep's `models:` rule says.
#include <sqlite3.h>

#include "common/database/statement.h"
#include "coordinator/store.h"

namespace mcsweep {

Status Store::PutCheckpoint(int64_t job_id, int64_t episodes, const std::string& data, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("put checkpoint"));
  Stmt s(*statements_,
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

Status Store::PutModel(int64_t job_id, int64_t episodes, const std::string& data, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("put model"));
  Stmt s(*statements_,
         "INSERT OR REPLACE INTO models (job_id, episodes, data, saved_at) VALUES (?, ?, ?, ?)");
  s.Int(1, job_id);
  s.Int(2, episodes);
  s.Blob(3, data);
  s.Real(4, now);
  return s.Step() == SQLITE_DONE ? Status::Ok() : Error("put model");
}

Status Store::DropModels(const std::vector<int64_t>& job_ids) {
  if (job_ids.empty()) return Status::Ok();
  MCSWEEP_RETURN_IF_ERROR(Begin());
  Stmt s(*statements_, "DELETE FROM models WHERE job_id = ?");
  for (const int64_t id : job_ids) {
    s.Reset();
    s.Int(1, id);
    if (s.Step() != SQLITE_DONE) {
      const Status e = Error("drop models");
      Rollback();
      return e;
    }
  }
  return Commit();
}

}  // namespace mcsweep
