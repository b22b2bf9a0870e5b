// A sampled parameter's distribution, as a search draws it: uniform or log-uniform over a range,
// or a choice among values. Random search draws from it with the sweep's seed; TPE (tpe.h) fits
// its estimators within it. Pure functions; safe from any thread.
#ifndef MCSWEEP_COMMON_DISTRIBUTION_H_
#define MCSWEEP_COMMON_DISTRIBUTION_H_

#include <string>
#include <vector>

#include "common/params.h"

namespace mcsweep {

class Rng;

enum class ParamDraw { kUniform, kLogUniform, kChoice };

struct ParamDistribution {  // one sampled parameter
  std::string name;
  ParamDraw draw = ParamDraw::kUniform;
  double lo = 0, hi = 0;            // uniform, log_uniform
  std::vector<ParamValue> choices;  // choice
};

// A value drawn from `d` for parameter `p`, in `p`'s type (random search's draw).
ParamValue SampleDistribution(const ParamDistribution& d, const ParamSpec& p, Rng& rng);

// Whether `v` is a value `d` can give: within its range (a number), or one of its choices.
bool DistributionHolds(const ParamDistribution& d, const ParamValue& v);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_DISTRIBUTION_H_
