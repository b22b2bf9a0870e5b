#include "client/report/stats.h"

#include <algorithm>
#include <boost/math/distributions/binomial.hpp>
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

MedianInterval Median95(const std::vector<double>& x) {
  std::vector<double> v;
  v.reserve(x.size());
  for (const double d : x) {
    if (!std::isnan(d)) v.push_back(d);
  }
  std::sort(v.begin(), v.end());
  MedianInterval r;
  r.n = static_cast<int>(v.size());
  const size_t n = v.size();
  if (n == 0) {
    r.median = r.low = r.high = NAN;
    return r;
  }
  r.median = n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
  // j = k - 1: the most values below the interval whose chance is at most 2.5%. From the normal
  // approximation's guess, stepped to the exact binomial bound.
  const boost::math::binomial_distribution<double> b(static_cast<double>(n), 0.5);
  const auto tail = [&b](int64_t j) { return boost::math::cdf(b, static_cast<double>(j)); };
  int64_t j = std::max<int64_t>(
      -1, static_cast<int64_t>(std::floor(n / 2.0 - 0.98 * std::sqrt(static_cast<double>(n)))) - 2);
  while (j + 1 < static_cast<int64_t>(n) && tail(j + 1) <= 0.025) ++j;
  while (j >= 0 && tail(j) > 0.025) --j;
  if (j < 0) {
    r.low = r.high = NAN;
    return r;
  }
  r.low = v[static_cast<size_t>(j)];
  r.high = v[n - 1 - static_cast<size_t>(j)];
  return r;
}

}  // namespace mcsweep
