#include "common/distribution.h"

#include <algorithm>
#include <cmath>

#include "common/rng.h"

namespace mcsweep {

ParamValue SampleDistribution(const ParamDistribution& d, const ParamSpec& p, Rng& rng) {
  if (d.draw == ParamDraw::kChoice) return d.choices[rng.UniformInt(d.choices.size())];
  if (p.type == ParamType::kInt) {
    if (d.draw == ParamDraw::kUniform) {
      const auto lo = static_cast<int64_t>(std::ceil(d.lo)), hi = static_cast<int64_t>(d.hi);
      return lo + static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(hi - lo + 1)));
    }
    const double x = std::exp(rng.Uniform(std::log(d.lo), std::log(d.hi)));
    return std::clamp(static_cast<int64_t>(std::llround(x)), static_cast<int64_t>(std::ceil(d.lo)),
                      static_cast<int64_t>(d.hi));
  }
  if (d.draw == ParamDraw::kUniform) return rng.Uniform(d.lo, d.hi);
  return std::exp(rng.Uniform(std::log(d.lo), std::log(d.hi)));
}

bool DistributionHolds(const ParamDistribution& d, const ParamValue& v) {
  if (d.draw == ParamDraw::kChoice) {
    return std::find(d.choices.begin(), d.choices.end(), v) != d.choices.end();
  }
  double x = NAN;
  if (const auto* i = std::get_if<int64_t>(&v)) x = static_cast<double>(*i);
  if (const auto* r = std::get_if<double>(&v)) x = *r;
  return x >= d.lo && x <= d.hi;
}

}  // namespace mcsweep
