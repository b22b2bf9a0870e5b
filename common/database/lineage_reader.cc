// The read side of population-based training's lineage (the pbt_lineage table).
#include <sqlite3.h>

#include "common/database/results_reader.h"
#include "common/database/statement.h"

namespace mcsweep {

StatusOr<std::vector<LineageStep>> ResultsReader::Lineage(int64_t sweep_id, int64_t offset,
                                                          int64_t limit) {
  std::vector<LineageStep> out;
  if (!HasTable("pbt_lineage")) return out;
  Stmt s(db_,
         "SELECT sweep_id, job_id, generation, episode, member, parent_job_id, parent_member, "
         "params, score FROM pbt_lineage WHERE sweep_id = ? ORDER BY generation, job_id "
         "LIMIT ? OFFSET ?");
  if (!s.ok()) return Error("lineage");
  s.Int(1, sweep_id);
  s.Int(2, limit);
  s.Int(3, offset);
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    LineageStep step;
    step.sweep_id = s.ColInt(0);
    step.job_id = s.ColInt(1);
    step.generation = s.ColInt(2);
    step.episode = s.ColInt(3);
    step.member = s.ColInt(4);
    const bool root = sqlite3_column_type(s.get(), 5) == SQLITE_NULL;
    step.parent_job_id = root ? 0 : s.ColInt(5);
    step.parent_member = root ? -1 : s.ColInt(6);
    step.params_json = s.ColText(7);
    step.score = s.ColReal(8);
    out.push_back(std::move(step));
  }
  if (rc != SQLITE_DONE) return Error("lineage");
  return out;
}

}  // namespace mcsweep
