// Statistics for reports: trailing moving averages and confidence intervals across seeds.
// Pure functions, safe from any thread.
#ifndef MCSWEEP_CLIENT_REPORT_STATS_H_
#define MCSWEEP_CLIENT_REPORT_STATS_H_

#include <vector>

namespace mcsweep {

// Trailing moving average with the window shortened at the start (pandas'
// rolling(window, min_periods=1).mean()): out[i] = mean(x[max(0, i - window + 1) .. i]).
std::vector<double> MovingAverage(const std::vector<double>& x, int window);

struct MeanInterval {
  double mean = 0;
  double half_width = 0;  // mean +- half_width is the 95% interval; 0 for a single value
  int n = 0;
};

// Mean and 95% confidence interval of the mean (Student's t with n - 1 degrees of freedom).
// NaN values are skipped; an empty input gives n = 0 and a NaN mean.
MeanInterval Mean95(const std::vector<double>& x);

struct MedianInterval {
  double median = 0;
  double low = 0, high = 0;  // the 95% interval; NaN with fewer than 6 values
  int n = 0;
};

// Median and its distribution-free 95% interval: the order statistics k and n + 1 - k (1-based),
// k the largest with P(Binomial(n, 1/2) <= k - 1) <= 0.025, so that the interval holds the true
// median with at least 95% whatever the distribution (for 20 values, the 6th and 15th of them).
// NaN values are skipped; an empty input gives n = 0 and a NaN median.
MedianInterval Median95(const std::vector<double>& x);

// The two-sided 95% quantile of Student's t with `df` degrees of freedom (df >= 1).
double StudentT975(int df);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_REPORT_STATS_H_
