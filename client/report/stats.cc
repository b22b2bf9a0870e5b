#include "client/report/stats.h"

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
  static const double kTable[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306,
                                  2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
                                  2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
                                  2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  if (df < 1) return NAN;
  if (df <= 30) return kTable[df - 1];
  if (df <= 60) return 2.042 + (2.000 - 2.042) * (df - 30) / 30.0;
  if (df <= 120) return 2.000 + (1.980 - 2.000) * (df - 60) / 60.0;
  return 1.960;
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
