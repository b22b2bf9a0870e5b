// The HTML report of a sweep: one self-contained file (inline SVG and CSS, no network) with the
// paper-style learning curves (each run faint, the mean over seeds of the moving average bold,
// its 95% confidence band shaded), an optional zoom, steps per episode for A2C, a summary table
// sorted by final score, and a sensitivity plot per swept parameter. Pure: reads the store only.
#ifndef MCSWEEP_CLIENT_REPORT_H_
#define MCSWEEP_CLIENT_REPORT_H_

#include <cstdint>
#include <string>

#include "common/status.h"
#include "coordinator/store.h"

namespace mcsweep {

struct ReportOptions {
  int window = 100;        // moving-average window, and the "final" tail
  int64_t zoom_from = -1;  // >= 0: a second plot of the moving averages from this episode on
};

// The report's HTML. NotFound for an unknown sweep.
StatusOr<std::string> BuildReport(Store& store, int64_t sweep_id, const ReportOptions& options);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_REPORT_H_
