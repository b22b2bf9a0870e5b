// A population-based training sweep's lineage (common/database/results_reader.h LineageStep) as
// `mcsweep results --lineage` prints it, and the line of one job as `mcsweep replay` writes it:
// the jobs whose state it descends from, generation by generation, and the parameters each
// trained with. Pure functions. Internal to client/query/.
#ifndef MCSWEEP_CLIENT_QUERY_LINEAGE_H_
#define MCSWEEP_CLIENT_QUERY_LINEAGE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/database/results_reader.h"
#include "common/status.h"

namespace mcsweep {

// One member at one generation: a row of `results --lineage` (table, csv or json): the
// generation, its first episode, the member, the member whose state it took ("" when it kept
// its own), its score there, and the parameters that differ anywhere in the lineage.
std::string FormatLineage(const std::vector<LineageStep>& steps, const std::string& format);

// A stretch of a job's line: from episode `from` on (to the next stretch's), trained by job
// `job_id` with `params_json`.
struct LineSegment {
  int64_t from = 0;
  int64_t job_id = 0;
  std::string params_json;
};
// The line of job `job_id`: from generation 0 on, the job whose episodes it descends from and
// the parameters of each. NotFound when the job has no lineage.
StatusOr<std::vector<LineSegment>> LineOf(const std::vector<LineageStep>& steps, int64_t job_id);

// A sweep file that trains `line` from scratch: every parameter fixed at its last value but
// those that change along it, which get a schedule; its one seed. `header` goes first, as
// comments.
std::string ReplayFile(const std::string& name, const std::string& algorithm, uint64_t seed,
                       const std::vector<LineSegment>& line, const std::string& header);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_QUERY_LINEAGE_H_
