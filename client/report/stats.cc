#include "client/report/stats.h"

#include <boost/math/distributions/students_t.hpp>

#include <cmath>

namespace mcsweep {

std::vector<double> MovingAverage(const std::vector<double>& x, int window) {
  std::vector<double> out(x.size());
  double sum = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sum += x[i];
    if (i >= static_cast<size_t>(window)) sum -= x[i - window];
    const size_t n = i + 1 < static_cast<size_t>(window) ? i + 1 : static_cast<size_t>(window);
    out[i] = sum / static_cast<double>(n);
  }
  return out;
}

double StudentT975(int df) {
  if (df < 1) return NAN;
  return boost::math::quantile(boost::math::students_t_distribution<double>(df), 0.975);
}

MeanInterval Mean95(const std::vector<double>& x) {
  MeanInterval r;
  double sum = 0;
  for (const double v : x) {
    if (std::isnan(v)) continue;
    sum += v;
    ++r.n;
  }
  if (r.n == 0) {
    r.mean = NAN;
    return r;
  }
  r.mean = sum / r.n;
  if (r.n < 2) return r;
  double ss = 0;
  for (const double v : x) {
    if (!std::isnan(v)) ss += (v - r.mean) * (v - r.mean);
  }
  const double sd = std::sqrt(ss / (r.n - 1));
  r.half_width = StudentT975(r.n - 1) * sd / std::sqrt(static_cast<double>(r.n));
  return r;
}

}  // namespace mcsweep
