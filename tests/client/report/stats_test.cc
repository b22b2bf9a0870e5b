#include "client/report/stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace mcsweep {
namespace {

TEST(StatsTest, MovingAverageShortensTheWindowAtTheStart) {
  const auto ma = MovingAverage({1, 2, 3, 4, 5}, 3);
  ASSERT_EQ(ma.size(), 5u);
  EXPECT_DOUBLE_EQ(ma[0], 1.0);
  EXPECT_DOUBLE_EQ(ma[1], 1.5);
  EXPECT_DOUBLE_EQ(ma[2], 2.0);
  EXPECT_DOUBLE_EQ(ma[3], 3.0);
  EXPECT_DOUBLE_EQ(ma[4], 4.0);
  EXPECT_TRUE(MovingAverage({}, 100).empty());
}

TEST(StatsTest, Mean95MatchesAHandComputedInterval) {
  // x = 1, 2, 3, 4: mean 2.5, sd sqrt(5/3), t(3) = 3.18245, half = t(3) * sd / 2.
  const MeanInterval r = Mean95({1, 2, 3, 4});
  EXPECT_EQ(r.n, 4);
  EXPECT_DOUBLE_EQ(r.mean, 2.5);
  EXPECT_NEAR(r.half_width, 3.182446305284263 * std::sqrt(5.0 / 3.0) / 2.0, 1e-9);
  // Three seeds, as the paper sweeps use: t(2) = 4.30265.
  const MeanInterval three = Mean95({-150, -140, -160});
  EXPECT_NEAR(three.half_width, 4.302652729911275 * 10.0 / std::sqrt(3.0), 1e-9);
}

TEST(StatsTest, Mean95OfOneValueHasNoWidthAndSkipsNaN) {
  const MeanInterval one = Mean95({5, std::nan("")});
  EXPECT_EQ(one.n, 1);
  EXPECT_EQ(one.mean, 5);
  EXPECT_EQ(one.half_width, 0);
  EXPECT_TRUE(std::isnan(Mean95({}).mean));
}

TEST(StatsTest, StudentQuantilesApproachTheNormal) {
  // Exact quantiles: the closed forms for one and two degrees of freedom, the printed tables'
  // three decimals beyond, the normal's 1.959964 in the limit.
  EXPECT_NEAR(StudentT975(1), std::tan(M_PI * 0.475), 1e-9);
  EXPECT_NEAR(StudentT975(2), 0.95 / std::sqrt(2 * 0.975 * 0.025), 1e-9);
  EXPECT_NEAR(StudentT975(30), 2.042, 5e-4);
  EXPECT_NEAR(StudentT975(45), 2.014, 5e-4);  // between the old table's rows: no interpolation
  EXPECT_NEAR(StudentT975(100000), 1.959964, 1e-4);
  EXPECT_GT(StudentT975(40), StudentT975(50));
  EXPECT_TRUE(std::isnan(StudentT975(0)));
}

TEST(StatsTest, Median95IsTheOrderStatisticsTheBinomialBoundGives) {
  // The published ranks: 6 values give the range, 20 the 6th and 15th, 100 the 40th and 61st;
  // 5 or fewer give no 95% interval.
  const auto ranks = [](int n) {
    std::vector<double> x;
    for (int i = n; i >= 1; --i) x.push_back(i);  // unsorted on purpose; value = rank
    return Median95(x);
  };
  EXPECT_TRUE(std::isnan(ranks(5).low));
  EXPECT_EQ(ranks(5).median, 3);
  EXPECT_EQ(ranks(6).low, 1);
  EXPECT_EQ(ranks(6).high, 6);
  EXPECT_EQ(ranks(20).low, 6);
  EXPECT_EQ(ranks(20).high, 15);
  EXPECT_EQ(ranks(20).median, 10.5);
  EXPECT_EQ(ranks(100).low, 40);
  EXPECT_EQ(ranks(100).high, 61);
  // Every n to 400 against the bound summed here from the binomial's terms.
  for (int n = 1; n <= 400; ++n) {
    long double term = std::pow(0.5L, n), cdf = 0;
    int k = 0;  // values below the interval
    for (int j = 0; j < n; ++j) {
      cdf += term;
      if (cdf > 0.025L) break;
      k = j + 1;
      term = term * (n - j) / (j + 1);
    }
    const MedianInterval r = ranks(n);
    if (k == 0) {
      EXPECT_TRUE(std::isnan(r.low)) << n;
    } else {
      EXPECT_EQ(r.low, k) << n;
      EXPECT_EQ(r.high, n + 1 - k) << n;
    }
  }
  const MedianInterval skips = Median95({std::nan(""), 2, 1});
  EXPECT_EQ(skips.n, 2);
  EXPECT_EQ(skips.median, 1.5);
  EXPECT_TRUE(std::isnan(Median95({}).median));
}

}  // namespace
}  // namespace mcsweep
