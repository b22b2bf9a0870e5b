// The HTML report of a sweep: one self-contained file (inline SVG and CSS, no network) with the
// paper-style learning curves (each run faint, the mean over seeds of the moving average bold,
// its 95% confidence band shaded), an optional zoom, steps per episode for A2C, a summary table
// sorted by final score, and a sensitivity plot per swept parameter. Pure: a function of its data.
#ifndef MCSWEEP_CLIENT_REPORT_H_
#define MCSWEEP_CLIENT_REPORT_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/status.h"
#include "coordinator/store.h"

namespace mcsweep {

struct ReportOptions {
  int window = 100;        // moving-average window, and the "final" tail
  int64_t zoom_from = -1;  // >= 0: a second plot of the moving averages from this episode on
  int max_curves = 10;     // configurations drawn per plot, the best by final score
  // The parameter whose values get a set of curves each; "none": one set; "" (the default): the
  // first of two or more swept parameters when it takes at most 10 values.
  std::string facet_by;
};

// What a report is made of, read from a database or a coordinator.
struct ReportData {
  SweepCounts sweep;
  std::vector<JobResult> jobs;
  std::map<int64_t, std::vector<EpisodeRow>> episodes;  // by job id, in episode order
};

// The report's HTML.
std::string BuildReport(const ReportData& data, const ReportOptions& options);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_REPORT_H_
