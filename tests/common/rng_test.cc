#include "common/rng.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

namespace mcsweep {
namespace {

TEST(RngTest, MatchesTheXoshiroReferenceStream) {
  // splitmix64(0) expansion then xoshiro256**: first outputs pinned so any change to the
  // generator or its seeding (which would change every stored result) fails here.
  Rng a(0);
  uint64_t sm = 0;
  uint64_t s[4];
  for (auto& w : s) w = SplitMix64(sm);
  // Reference transcription of xoshiro256** next().
  auto rotl = [](uint64_t x, int k) { return (x << k) | (x >> (64 - k)); };
  for (int i = 0; i < 100; ++i) {
    const uint64_t expected = rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    ASSERT_EQ(a.NextU64(), expected) << i;
  }
}

TEST(RngTest, SplitMixMatchesPublishedFirstValue) {
  uint64_t state = 1234567;
  EXPECT_EQ(SplitMix64(state), 6457827717110365317ULL);
  EXPECT_EQ(SplitMix64(state), 3203168211198807973ULL);
}

TEST(RngTest, SameSeedSameStreamDifferentSeedDifferentStream) {
  Rng a(99), b(99), c(100);
  bool differs = false;
  for (int i = 0; i < 16; ++i) {
    const uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    differs |= x != c.NextU64();
  }
  EXPECT_TRUE(differs);
}

TEST(RngTest, NextDoubleIsInUnitIntervalWithMeanHalf) {
  Rng r(1);
  double sum = 0;
  constexpr int kN = 100000;
  for (int i = 0; i < kN; ++i) {
    const double x = r.NextDouble();
    ASSERT_GE(x, 0.0);
    ASSERT_LT(x, 1.0);
    sum += x;
  }
  EXPECT_NEAR(sum / kN, 0.5, 0.005);
}

TEST(RngTest, UniformIntCoversEveryValueEvenly) {
  Rng r(2);
  std::array<int, 3> counts{};
  constexpr int kN = 30000;
  for (int i = 0; i < kN; ++i) {
    const uint64_t v = r.UniformInt(3);
    ASSERT_LT(v, 3u);
    ++counts[v];
  }
  for (int c : counts) EXPECT_NEAR(c, kN / 3, 500);
}

TEST(RngTest, NormalHasZeroMeanUnitVariance) {
  Rng r(3);
  double sum = 0, sq = 0;
  constexpr int kN = 100000;
  for (int i = 0; i < kN; ++i) {
    const double x = r.Normal();
    sum += x;
    sq += x * x;
  }
  EXPECT_NEAR(sum / kN, 0.0, 0.02);
  EXPECT_NEAR(sq / kN, 1.0, 0.02);
}

}  // namespace
}  // namespace mcsweep
