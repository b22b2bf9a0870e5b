// A population-based training sweep's lineage drawn for the report: each member a line of its
// score at every generation, with a jump where it took another member's state (to that member's
// score there), ending at its final score. Pure.
#ifndef MCSWEEP_CLIENT_REPORT_LINEAGE_PLOT_H_
#define MCSWEEP_CLIENT_REPORT_LINEAGE_PLOT_H_

#include <string>
#include <vector>

#include "common/records.h"

namespace mcsweep {

// The report's section for `lineage` (empty: "") with `jobs`' final scores (drawn at the most
// episodes a job has): the plot, and how many members took another's state at each generation.
std::string LineageSection(const std::vector<LineageStep>& lineage,
                           const std::vector<JobResult>& jobs, const Objective& objective);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_REPORT_LINEAGE_PLOT_H_
