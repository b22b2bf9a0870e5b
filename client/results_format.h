// Renders sweep status and job results as a table, CSV or JSON for `mcsweep status`, `results`
// and the summary of `mcsweep run`. Pure functions, safe from any thread.
#ifndef MCSWEEP_CLIENT_RESULTS_FORMAT_H_
#define MCSWEEP_CLIENT_RESULTS_FORMAT_H_

#include <string>
#include <vector>

#include "coordinator/store.h"

namespace mcsweep {

// The parameters whose values differ between `jobs` (the swept ones), in first-seen order.
std::vector<std::string> SweptParameters(const std::vector<JobResult>& jobs);

// `format` is table, csv or json. Tables show the swept parameters only; CSV and JSON show every
// parameter of the job (JSON keeps them as one object).
std::string FormatResults(const std::vector<JobResult>& jobs, const std::string& format);

std::string FormatStatus(const std::vector<SweepCounts>& sweeps);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_RESULTS_FORMAT_H_
