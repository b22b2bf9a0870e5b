// Episode blocks (schema 8): what is written reads back to the bit, through the decoder and
// through SQLite's views, and what is not ours is refused.
#include "common/database/episode_blocks.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <tuple>

namespace mcsweep {
namespace {

uint64_t Bits(double v) {
  uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// Any finite double, from random bits (subnormals, huge and tiny ones among them), or one of the
// awkward ones.
double AnyDouble(std::mt19937_64& rng) {
  static const double kAwkward[] = {0.0,
                                    -0.0,
                                    -200.0,
                                    1e15,
                                    -1e15 - 1,
                                    0.1,
                                    4.9e-324,
                                    1e300,
                                    -1.7976931348623157e308,
                                    123456789012345678.0};
  if (rng() % 4 == 0) return kAwkward[rng() % (sizeof kAwkward / sizeof kAwkward[0])];
  for (;;) {
    const uint64_t b = rng();
    double v = 0;
    std::memcpy(&v, &b, sizeof v);
    if (std::isfinite(v)) return v;
  }
}

std::vector<EpisodeResult> RandomRun(std::mt19937_64& rng, int64_t first, size_t n) {
  std::vector<EpisodeResult> rows(n);
  for (size_t i = 0; i < n; ++i) {
    EpisodeResult& r = rows[i];
    r.episode = first + static_cast<int64_t>(i);
    r.total_reward = AnyDouble(rng);
    r.steps = static_cast<int64_t>(rng() % 1000000);
    r.reached_goal = rng() % 2 == 0;
    r.epsilon = rng() % 3 == 0 ? std::nan("") : AnyDouble(rng);
    r.seconds = std::fabs(AnyDouble(rng));
    r.eval_reward = rng() % 5 == 0 ? AnyDouble(rng) : std::nan("");
    if (rng() % 2 == 0) r.metrics.emplace_back("loss", AnyDouble(rng));
    if (rng() % 3 == 0) r.metrics.emplace_back("kl.div-2", AnyDouble(rng));
  }
  return rows;
}

void ExpectSame(const EpisodeResult& a, const EpisodeResult& b) {
  EXPECT_EQ(a.episode, b.episode);
  EXPECT_EQ(Bits(a.total_reward), Bits(b.total_reward)) << a.total_reward << " " << b.total_reward;
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.reached_goal, b.reached_goal);
  EXPECT_EQ(std::isnan(a.epsilon), std::isnan(b.epsilon));
  if (!std::isnan(a.epsilon)) {
    EXPECT_EQ(Bits(a.epsilon), Bits(b.epsilon));
  }
  EXPECT_EQ(Bits(a.seconds), Bits(b.seconds));
  EXPECT_EQ(std::isnan(a.eval_reward), std::isnan(b.eval_reward));
  if (!std::isnan(a.eval_reward)) {
    EXPECT_EQ(Bits(a.eval_reward), Bits(b.eval_reward));
  }
  ASSERT_EQ(a.metrics.size(), b.metrics.size());
  for (const auto& [name, value] : a.metrics) {
    const auto it = std::find_if(b.metrics.begin(), b.metrics.end(),
                                 [&](const auto& m) { return m.first == name; });
    ASSERT_NE(it, b.metrics.end()) << name;
    EXPECT_EQ(Bits(value), Bits(it->second)) << name;
  }
}

TEST(EpisodeBlocksTest, EveryFieldReadsBackToTheBit) {
  std::mt19937_64 rng(7);
  EpisodeBlockText text;
  for (int round = 0; round < 200; ++round) {
    const size_t n = 1 + rng() % static_cast<uint64_t>(kMaxBlockEpisodes);
    const auto rows = RandomRun(rng, static_cast<int64_t>(rng() % 100000), n);
    ASSERT_TRUE(EncodeEpisodeBlock(rows.data(), n, &text).ok());
    EpisodeBlockView view;
    view.first_episode = rows[0].episode;
    view.episodes = static_cast<int64_t>(n);
    view.total_reward = text.total_reward;
    view.steps = text.steps;
    view.reached_goal = text.reached_goal;
    view.seconds = text.seconds;
    if (text.epsilon) view.epsilon = *text.epsilon;
    if (text.eval_reward) view.eval_reward = *text.eval_reward;
    if (text.metrics) view.metrics = *text.metrics;
    std::vector<EpisodeResult> back = {EpisodeResult()};  // appended after what is there
    ASSERT_TRUE(DecodeEpisodeBlock(view, &back).ok()) << text.total_reward;
    ASSERT_EQ(back.size(), n + 1);
    for (size_t i = 0; i < n; ++i) ExpectSame(rows[i], back[i + 1]);
  }
}

TEST(EpisodeBlocksTest, AFieldNoEpisodeHasIsNullAndWholeRewardsAreStillReals) {
  std::vector<EpisodeResult> rows(3);
  for (int i = 0; i < 3; ++i) {
    rows[i].episode = 10 + i;
    rows[i].total_reward = -200 + i;
    rows[i].steps = 200 - i;
    rows[i].seconds = 0.25;
  }
  EpisodeBlockText text;
  ASSERT_TRUE(EncodeEpisodeBlock(rows.data(), rows.size(), &text).ok());
  EXPECT_EQ(text.total_reward, "[-200.0,-199.0,-198.0]");
  EXPECT_EQ(text.steps, "[200,199,198]");
  EXPECT_EQ(text.reached_goal, "[0,0,0]");
  EXPECT_FALSE(text.epsilon.has_value());
  EXPECT_FALSE(text.eval_reward.has_value());
  EXPECT_FALSE(text.metrics.has_value());
  rows[1].eval_reward = -150.5;
  rows[2].metrics = {{"loss", 2}};
  ASSERT_TRUE(EncodeEpisodeBlock(rows.data(), rows.size(), &text).ok());
  EXPECT_EQ(*text.eval_reward, "[null,-150.5,null]");
  EXPECT_EQ(*text.metrics, "{\"loss\":[null,null,2.0]}");
  // What JSON cannot hold is refused, not written as something else.
  rows[0].total_reward = INFINITY;
  EXPECT_FALSE(EncodeEpisodeBlock(rows.data(), rows.size(), &text).ok());
  rows[0].total_reward = 0;
  rows[0].metrics = {{"a\"b", 1}};
  EXPECT_FALSE(EncodeEpisodeBlock(rows.data(), rows.size(), &text).ok());
  EXPECT_FALSE(EncodeEpisodeBlock(rows.data(), 0, &text).ok());
}

TEST(EpisodeBlocksTest, ABlockNotAsWrittenIsRefusedAndNothingIsAppended) {
  const auto decode = [](std::string_view reward, int64_t count) {
    EpisodeBlockView v;
    v.episodes = count;
    v.total_reward = reward;
    v.steps = "[1,2]";
    v.reached_goal = "[0,1]";
    v.seconds = "[0.5,0.5]";
    std::vector<EpisodeResult> out;
    const bool ok = DecodeEpisodeBlock(v, &out).ok();
    EXPECT_EQ(out.size(), ok ? static_cast<size_t>(count) : 0u);
    return ok;
  };
  EXPECT_TRUE(decode("[-1.0,-2.5]", 2));
  EXPECT_FALSE(decode("[-1.0,-2.5]", 3));   // shorter than its count
  EXPECT_FALSE(decode("[-1.0]", 2));        // shorter than the others
  EXPECT_FALSE(decode("[-1.0,-2.5]x", 2));  // trailing text
  EXPECT_FALSE(decode("[-1.0;-2.5]", 2));
  EXPECT_FALSE(decode("-1.0,-2.5", 2));
  EXPECT_FALSE(decode("[-1.0,-2.5]", 0));
  EXPECT_FALSE(decode("[-1.0,-2.5]", kMaxBlockEpisodes + 1));
}

// The views give SQL what the decoder gives, as REALs where the tables of old had REALs.
TEST(EpisodeBlocksTest, TheViewsGiveEachEpisodeAndMetricAsTheDecoderDoes) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(":memory:", &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, kEpisodeBlocksSql, nullptr, nullptr, nullptr), SQLITE_OK);
  std::mt19937_64 rng(11);
  const auto rows = RandomRun(rng, 5, 100);
  EpisodeBlockText t;
  ASSERT_TRUE(EncodeEpisodeBlock(rows.data(), rows.size(), &t).ok());
  sqlite3_stmt* ins = nullptr;
  ASSERT_EQ(
      sqlite3_prepare_v2(db, "INSERT INTO episode_blocks VALUES (3, 5, 100, ?, ?, ?, ?, ?, ?, ?)",
                         -1, &ins, nullptr),
      SQLITE_OK);
  BindEpisodeBlock(ins, 1, t);
  ASSERT_EQ(sqlite3_step(ins), SQLITE_DONE);
  sqlite3_finalize(ins);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "SELECT job_id, episode, total_reward, steps, reached_goal, "
                               "epsilon, seconds, eval_reward, typeof(total_reward) FROM "
                               "episodes ORDER BY episode",
                               -1, &s, nullptr),
            SQLITE_OK);
  const auto real = [&s](int i) {
    return sqlite3_column_type(s, i) == SQLITE_NULL ? std::nan("") : sqlite3_column_double(s, i);
  };
  size_t i = 0;
  for (; sqlite3_step(s) == SQLITE_ROW; ++i) {
    ASSERT_LT(i, rows.size());
    EpisodeResult r;
    EXPECT_EQ(sqlite3_column_int64(s, 0), 3);
    r.episode = sqlite3_column_int64(s, 1);
    r.total_reward = real(2);
    r.steps = sqlite3_column_int64(s, 3);
    r.reached_goal = sqlite3_column_int64(s, 4) != 0;
    r.epsilon = real(5);
    r.seconds = real(6);
    r.eval_reward = real(7);
    EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 8)), "real");
    r.metrics = rows[i].metrics;  // compared below
    ExpectSame(rows[i], r);
  }
  EXPECT_EQ(i, rows.size());
  sqlite3_finalize(s);
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "SELECT episode, name, value FROM episode_metrics WHERE job_id = 3 "
                               "ORDER BY episode, name",
                               -1, &s, nullptr),
            SQLITE_OK);
  std::vector<std::tuple<int64_t, std::string, double>> metrics, expected;
  while (sqlite3_step(s) == SQLITE_ROW) {
    metrics.emplace_back(sqlite3_column_int64(s, 0),
                         reinterpret_cast<const char*>(sqlite3_column_text(s, 1)), real(2));
  }
  sqlite3_finalize(s);
  for (const EpisodeResult& r : rows) {
    auto m = r.metrics;
    std::sort(m.begin(), m.end());
    for (const auto& [name, value] : m) expected.emplace_back(r.episode, name, value);
  }
  ASSERT_EQ(metrics.size(), expected.size());
  for (size_t k = 0; k < metrics.size(); ++k) {
    EXPECT_EQ(std::get<0>(metrics[k]), std::get<0>(expected[k]));
    EXPECT_EQ(std::get<1>(metrics[k]), std::get<1>(expected[k]));
    EXPECT_EQ(Bits(std::get<2>(metrics[k])), Bits(std::get<2>(expected[k])));
  }
  sqlite3_close(db);
}

}  // namespace
}  // namespace mcsweep
