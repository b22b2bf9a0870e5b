// What a score can be: the range of an episode's total reward in a sweep's environment, for
// cutting a 95% interval that Student's t stretches past it (three seeds of rewards at most -1
// can give [-1133.6, 632.5]). The report's bands and `results --by-config` cut to it alike.
#ifndef MCSWEEP_CLIENT_QUERY_SCORE_BOUNDS_H_
#define MCSWEEP_CLIENT_QUERY_SCORE_BOUNDS_H_

#include <cmath>
#include <string>
#include <vector>

#include "common/records.h"
#include "common/score.h"

namespace mcsweep {

struct ScoreBounds {
  double low = -INFINITY, high = INFINITY;
  bool Bounded() const { return std::isfinite(low) || std::isfinite(high); }
  double Clip(double v) const { return std::isnan(v) ? v : std::fmax(low, std::fmin(high, v)); }
};

// The bounds of a score under `metric` for `jobs` of `algorithm`'s environment. Mountain Car:
// -1 a step, so a training reward lies in [-max_steps, -1] (the longest max_steps among the
// jobs), a greedy evaluation in [-200, -1] (Gymnasium's limit) and steps in [1, max_steps];
// the continuous variant: a reward at most its goal's. Unbounded for a program's metric or an
// unknown algorithm.
ScoreBounds ScoreBoundsOf(const std::string& algorithm, const std::vector<JobResult>& jobs,
                          const Objective& metric);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_QUERY_SCORE_BOUNDS_H_
