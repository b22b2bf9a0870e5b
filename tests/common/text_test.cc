#include "common/text.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace mcsweep {
namespace {

TEST(TextTest, FormatDoubleIsShortestRoundTrip) {
  EXPECT_EQ(FormatDouble(0.1), "0.1");
  EXPECT_EQ(FormatDouble(-200), "-200");
  EXPECT_EQ(FormatDouble(1e-5), "1e-05");
  const double x = 0.1 + 0.2;
  EXPECT_EQ(std::stod(FormatDouble(x)), x);
  EXPECT_EQ(FormatDouble(std::nan("")), "nan");
}

TEST(TextTest, PluralSaysOneThread) {
  EXPECT_EQ(Plural(1, "thread"), "1 thread");
  EXPECT_EQ(Plural(2, "thread"), "2 threads");
  EXPECT_EQ(Plural(0, "job"), "0 jobs");
}

TEST(TextTest, NearestNamesTheLikelyTypoOnlyWhenItIsClearWhich) {
  const std::vector<std::string> names = {"alpha", "batch_size", "gamma", "lr", "hidden"};
  EXPECT_EQ(Nearest("btach_size", names), "batch_size");  // a swap is one edit
  EXPECT_EQ(Nearest("gama", names), "gamma");
  EXPECT_EQ(Nearest("temperature", names), std::nullopt);
  EXPECT_EQ(Nearest("l", {"lr", "l2"}), std::nullopt);  // two as near: no guess
  EXPECT_EQ(Nearest(std::string(1000, 'x'), names), std::nullopt);
}

// A terminal's column: long reals as few digits as tell them apart, everything else untouched.
// Scores by their size: 4 significant digits and a decimal at least, more only where two
// different values would read alike; equal values read alike.
TEST(TextTest, ScoresPrintByTheirSizeAndDifferentOnesNeverReadTheSame) {
  EXPECT_EQ(FormatScores({-171.0633, -25000, -99.53, -0.12341, 1234567.0, NAN}),
            (std::vector<std::string>{"-171.1", "-25000.0", "-99.53", "-0.1234", "1234567.0", ""}));
  // The two best of a small-reward program, and a best that rounded to -0.0.
  EXPECT_EQ(FormatScores({-0.12341, -0.12344, -0.12341, -0.2}),
            (std::vector<std::string>{"-0.12341", "-0.12344", "-0.12341", "-0.2000"}));
  EXPECT_EQ(FormatScores({-171.06, -171.0600001}),
            (std::vector<std::string>{"-171.0600000", "-171.0600001"}));
  EXPECT_EQ(FormatScore(-0.04), "-0.04000");
  EXPECT_EQ(FormatScore(0), "0.0");
  const double a = 0.1 + 0.2, b = 0.3;  // one ulp apart: 17 digits tell them
  const std::vector<std::string> ab = FormatScores({a, b});
  EXPECT_NE(ab[0], ab[1]);
}

TEST(TextTest, ShortNumbersKeepAColumnsValuesApartInFewDigits) {
  EXPECT_EQ(ShortNumbers({"0.07024823179234313", "1.2381701487985965e-05", "0.25", "abc", ""}),
            (std::vector<std::string>{"0.07025", "1.238e-05", "0.25", "abc", ""}));
  // Two values equal to 4 digits need more, and the whole column takes them.
  EXPECT_EQ(ShortNumbers({"0.123456789", "0.123457111", "0.5000000001"}),
            (std::vector<std::string>{"0.1234568", "0.1234571", "0.5"}));
  // Integers stay whole however long; a short real stays as written; no long value may read
  // as a short one's value.
  EXPECT_EQ(ShortNumbers({"1234567890123", "1.0", "1.000000000001"}),
            (std::vector<std::string>{"1234567890123", "1.0", "1.000000000001"}));
  EXPECT_EQ(ShortNumbers({"-268.6129999999999", "-1133.6"}),
            (std::vector<std::string>{"-268.6", "-1133.6"}));
}

TEST(TextTest, FormatDouble17) { EXPECT_EQ(FormatDouble17(0.1), "0.10000000000000001"); }

TEST(TextTest, ParseDoubleRejectsTrailingGarbageAndNonFinite) {
  EXPECT_EQ(ParseDouble("0.25"), 0.25);
  EXPECT_EQ(ParseDouble(" -1e-3 "), -1e-3);
  EXPECT_FALSE(ParseDouble("0.25x"));
  EXPECT_FALSE(ParseDouble(""));
  EXPECT_FALSE(ParseDouble("inf"));
  EXPECT_FALSE(ParseDouble("nan"));
  EXPECT_FALSE(ParseDouble("1e999"));
}

TEST(TextTest, ParseIntRejectsFractionsAndOverflow) {
  EXPECT_EQ(ParseInt("42"), 42);
  EXPECT_EQ(ParseInt("-7"), -7);
  EXPECT_EQ(ParseInt("+7"), 7);
  EXPECT_FALSE(ParseInt("4.2"));
  EXPECT_FALSE(ParseInt("99999999999999999999"));
  EXPECT_FALSE(ParseInt(""));
}

TEST(TextTest, SplitKeepsEmptyFields) {
  EXPECT_EQ(Split("a,,b", ','), (std::vector<std::string>{"a", "", "b"}));
  EXPECT_EQ(Split("", ','), (std::vector<std::string>{""}));
}


TEST(TextTest, FirstNonUtf8FindsTheFirstBadByte) {
  EXPECT_EQ(FirstNonUtf8("plain ascii"), std::nullopt);
  EXPECT_EQ(FirstNonUtf8("\xce\xb1 \xe2\x9c\x93 \xf0\x9f\x9a\x97"), std::nullopt);  // 2, 3, 4 bytes
  EXPECT_EQ(FirstNonUtf8("caf\xe9"), 3u);                   // Latin-1
  EXPECT_EQ(FirstNonUtf8("ab\xc0\xaf"), 2u);               // overlong '/'
  EXPECT_EQ(FirstNonUtf8("\xed\xa0\x80"), 0u);            // a surrogate
  EXPECT_EQ(FirstNonUtf8("\xf4\x90\x80\x80"), 0u);       // past U+10FFFF
  EXPECT_EQ(FirstNonUtf8("ok\xe2\x9c"), 2u);               // cut short
  EXPECT_EQ(FirstNonUtf8(std::string_view("a\0b", 3)), 1u);  // NUL
}

TEST(TextTest, ValidUtf8ReplacesEachStrayByteAndKeepsTheSize) {
  EXPECT_EQ(ValidUtf8("caf\xc3\xa9"), "caf\xc3\xa9");
  EXPECT_EQ(ValidUtf8("caf\xe9!"), "caf?!");
  EXPECT_EQ(ValidUtf8("\xff\xfe\xe2\x96"), "????");
  EXPECT_EQ(ValidUtf8(std::string_view("a\0b", 3)), "a?b");
}

TEST(TextTest, Utf8HeadAndTailNeverSplitACharacter) {
  std::string blocks;  // U+2588, three bytes each
  for (int i = 0; i < 10; ++i) blocks += "\xe2\x96\x88";
  for (size_t max = 0; max <= blocks.size() + 1; ++max) {
    const std::string head = Utf8Head(blocks, max), tail = Utf8Tail(blocks, max);
    EXPECT_EQ(FirstNonUtf8(head), std::nullopt) << max;
    EXPECT_EQ(FirstNonUtf8(tail), std::nullopt) << max;
    EXPECT_EQ(head.size(), std::min(max, blocks.size()) / 3 * 3) << max;
    EXPECT_EQ(tail.size(), head.size()) << max;
  }
  const std::string name = std::string(63, 'a') + "\xc3\xa9";  // 63 letters and an e-acute
  EXPECT_EQ(Utf8Head(name, 64), std::string(63, 'a'));
  EXPECT_EQ(Utf8Tail("\xc3\xa9xy", 3), "xy");
  const std::string stray = std::string("ab\xff\xff") + "cd";
  EXPECT_EQ(Utf8Head(stray, 4), "ab??");  // stray bytes become '?', never a cut
}

}  // namespace
}  // namespace mcsweep
