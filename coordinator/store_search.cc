// A search's own rows in the store: the history it started from (`start_from:`) and the end its
// budget put to it (`budget:`).
#include <sqlite3.h>

#include <sstream>

#include "common/database/statement.h"
#include "common/job_status.h"
#include "common/text.h"
#include "coordinator/store.h"

namespace mcsweep {

Status Store::InsertWarmTrials(int64_t sweep_id, const std::vector<WarmTrial>& trials) {
  Stmt ins(db_, "INSERT INTO warm_trials (sweep_id, idx, params, scores) VALUES (?, ?, ?, ?)");
  if (!ins.ok()) return Error("insert warm trial");
  for (size_t i = 0; i < trials.size(); ++i) {
    std::string scores;
    for (const double v : trials[i].scores) {
      scores += (scores.empty() ? "" : " ") + FormatDouble17(v);
    }
    ins.Reset();
    ins.Int(1, sweep_id);
    ins.Int(2, static_cast<int64_t>(i));
    ins.Text(3, trials[i].params_json);
    ins.Text(4, scores);
    if (ins.Step() != SQLITE_DONE) return Error("insert warm trial");
  }
  return Status::Ok();
}

StatusOr<std::vector<WarmTrial>> Store::WarmTrials(int64_t sweep_id) {
  MCSWEEP_RETURN_IF_ERROR(Injected("warm trials"));
  Stmt s(db_, "SELECT params, scores FROM warm_trials WHERE sweep_id = ? ORDER BY idx");
  if (!s.ok()) return Error("warm trials");
  s.Int(1, sweep_id);
  std::vector<WarmTrial> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    WarmTrial t;
    t.params_json = s.ColText(0);
    std::istringstream words(s.ColText(1));
    for (std::string word; words >> word;) t.scores.push_back(ParseDouble(word).value_or(NAN));
    out.push_back(std::move(t));
  }
  if (rc != SQLITE_DONE) return Error("warm trials");
  return out;
}

Status Store::SetSpecText(int64_t sweep_id, const std::string& spec_text) {
  MCSWEEP_RETURN_IF_ERROR(Injected("set spec text"));
  Stmt s(db_, "UPDATE sweeps SET spec = ? WHERE id = ?");
  s.Text(1, spec_text);
  s.Int(2, sweep_id);
  if (!s.ok() || s.Step() != SQLITE_DONE) return Error("set spec text");
  return Status::Ok();
}

Status Store::EndSearch(int64_t sweep_id, const std::string& reason, double now) {
  MCSWEEP_RETURN_IF_ERROR(Injected("end search"));
  MCSWEEP_RETURN_IF_ERROR(Begin());
  Stmt end(db_, "INSERT OR IGNORE INTO search_ends (sweep_id, reason, at) VALUES (?, ?, ?)");
  end.Int(1, sweep_id);
  end.Text(2, reason);
  end.Real(3, now);
  Stmt planned(db_,
               "UPDATE sweeps SET jobs = (SELECT COUNT(*) FROM jobs WHERE sweep_id = sweeps.id) "
               "WHERE id = ?");
  planned.Int(1, sweep_id);
  Stmt done(db_, "UPDATE sweeps SET status = " + SqlName(SweepStatus::kDone) +
                     " WHERE id = ? AND status = " + SqlName(SweepStatus::kActive) +
                     " AND NOT EXISTS (SELECT 1 FROM jobs WHERE sweep_id = sweeps.id AND "
                     "status IN " +
                     SqlUnendedJobStatuses() + ")");
  done.Int(1, sweep_id);
  if (end.Step() != SQLITE_DONE || planned.Step() != SQLITE_DONE || done.Step() != SQLITE_DONE) {
    const Status s = Error("end search");
    Rollback();
    return s;
  }
  return Commit();
}

}  // namespace mcsweep
