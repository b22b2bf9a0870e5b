#include "common/eta.h"

#include <algorithm>

namespace mcsweep {

double UpdateRecentSteps(double recent, int64_t steps) {
  const double s = static_cast<double>(steps);
  return std::isnan(recent) ? s : recent + 0.1 * (s - recent);
}

namespace {

bool Known(const JobSteps& j) { return j.seen >= kEtaMinSeen && std::isfinite(j.recent); }

// What a whole job costs: the mean of the whole jobs seen; else, from the running jobs seen
// enough, the steps they ran (scaled to all their episodes) and their remaining episodes at
// their recent cost.
std::optional<double> WholeJobSteps(const std::vector<JobSteps>& jobs,
                                    const std::vector<int64_t>& finished_steps) {
  double sum = 0;
  int n = 0;
  for (const int64_t s : finished_steps) sum += static_cast<double>(s), ++n;
  if (n > 0) return sum / n;
  for (const JobSteps& j : jobs) {
    if (!Known(j) || j.planned <= 0) continue;
    const double ran =
        static_cast<double>(j.steps) * static_cast<double>(j.done) / static_cast<double>(j.seen);
    sum += ran + static_cast<double>(std::max<int64_t>(j.planned - j.done, 0)) * j.recent;
    ++n;
  }
  if (n > 0) return sum / n;
  return std::nullopt;
}

}  // namespace

std::optional<double> RemainingSteps(const std::vector<JobSteps>& jobs,
                                     const std::vector<int64_t>& finished_steps) {
  const std::optional<double> whole = WholeJobSteps(jobs, finished_steps);
  double left = 0;
  for (const JobSteps& j : jobs) {
    const int64_t episodes_left = std::max<int64_t>(j.planned - j.done, 0);
    if (episodes_left == 0) continue;
    const double alike = static_cast<double>(j.count);
    if (Known(j)) {
      left += alike * static_cast<double>(episodes_left) * j.recent;
    } else if (whole && j.planned > 0) {
      // Not seen enough yet: its share of a whole job, its early (dear) episodes included.
      left += alike * *whole * static_cast<double>(episodes_left) / static_cast<double>(j.planned);
    } else {
      return std::nullopt;
    }
  }
  return left;
}

}  // namespace mcsweep
