// What a query ranks a sweep's configurations by: the sweep's objective, or what `--metric`
// names instead, and the sweep's jobs scored by it (through the one formula the database
// holds, common/database/objective_sql.h).
#ifndef MCSWEEP_CLIENT_QUERY_RANKING_H_
#define MCSWEEP_CLIENT_QUERY_RANKING_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "client/query/source.h"
#include "common/objective.h"
#include "common/records.h"
#include "common/status.h"

namespace mcsweep {

struct Ranked {
  Objective objective;                // what ranks them (the first of several)
  std::vector<Objective> objectives;  // all of the sweep's (`objective` alone with --metric)
  std::vector<JobResult> jobs;        // each one's scores: its values of `objectives`
};

// The sweep's jobs (those `where` keeps) ranked by its objective (`metric` "auto") or by the
// metric `metric` names: reward, eval, steps or a program's metric, each with :min or :max
// to say which way (by default the objective's way for its own metric, min for steps, max
// otherwise), averaged over the objective's window and aggregated over seeds as it says.
// InvalidArgument for a metric the sweep's jobs do not have, naming those it has.
// `read`: the sweep's jobs as `where` keeps them, when the caller has them already (read again
// only for another metric).
StatusOr<Ranked> RankedResults(Source& source, int64_t sweep_id, const std::string& metric,
                               const std::vector<std::pair<std::string, std::string>>& where = {},
                               std::optional<std::vector<JobResult>> read = std::nullopt);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_QUERY_RANKING_H_
