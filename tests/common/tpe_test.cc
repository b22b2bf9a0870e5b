// TPE on known functions against random search at the same budget (the median over 20 search
// seeds of the best score found), and the properties the sweep service relies on: the same
// history gives the same batch, a batch spreads, and startup proposals are random draws.
#include "common/tpe.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>

namespace mcsweep {
namespace {

using Objective = std::function<double(const std::vector<ParamValue>&)>;

double Num(const ParamValue& v) {
  return std::holds_alternative<int64_t>(v) ? static_cast<double>(std::get<int64_t>(v))
                                            : std::get<double>(v);
}

struct Problem {
  std::vector<ParamDistribution> distributions;
  std::vector<ParamSpec> specs;
  Objective score;

  std::vector<const ParamSpec*> Specs() const {
    std::vector<const ParamSpec*> out;
    for (const ParamSpec& s : specs) out.push_back(&s);
    return out;
  }
};

ParamDistribution Uniform(const std::string& name, double lo, double hi,
                                ParamDraw draw = ParamDraw::kUniform) {
  ParamDistribution d;
  d.name = name;
  d.draw = draw;
  d.lo = lo;
  d.hi = hi;
  return d;
}

// A 2-D quadratic, its optimum at (0.3, -0.7).
Problem Quadratic() {
  Problem p;
  p.distributions = {Uniform("x", -5, 5), Uniform("y", -5, 5)};
  p.specs = {DoubleParam("x", 0, Interval::Closed(-5, 5), ""),
             DoubleParam("y", 0, Interval::Closed(-5, 5), "")};
  p.score = [](const std::vector<ParamValue>& v) {
    return -(std::pow(Num(v[0]) - 0.3, 2) + std::pow(Num(v[1]) + 0.7, 2));
  };
  return p;
}

// A choice of four whose best option shifts the score by 3, and a real.
Problem WithACategory() {
  Problem p;
  ParamDistribution c;
  c.name = "kind";
  c.draw = ParamDraw::kChoice;
  c.choices = {std::string("a"), std::string("b"), std::string("c"), std::string("d")};
  p.distributions = {c, Uniform("x", -5, 5)};
  p.specs = {ChoiceParam("kind", "a", {"a", "b", "c", "d"}, ""),
             DoubleParam("x", 0, Interval::Closed(-5, 5), "")};
  p.score = [](const std::vector<ParamValue>& v) {
    const std::string& kind = std::get<std::string>(v[0]);
    const double bonus = kind == "c" ? 3 : kind == "a" ? 1 : 0;
    return bonus - std::pow(Num(v[1]) - 1, 2);
  };
  return p;
}

// A learning rate on a log scale (best at 1e-3) and an integer range (best at 37).
Problem LogScale() {
  Problem p;
  p.distributions = {Uniform("lr", 1e-6, 1, ParamDraw::kLogUniform),
                     Uniform("units", 1, 100)};
  p.specs = {DoubleParam("lr", 1e-3, Interval::OpenClosed(0, 1), ""),
             IntParam("units", 10, 1, 100, "")};
  p.score = [](const std::vector<ParamValue>& v) {
    EXPECT_TRUE(std::holds_alternative<int64_t>(v[1]));
    return -std::pow(std::log10(Num(v[0])) + 3, 2) - std::pow(Num(v[1]) - 37, 2) / 100;
  };
  return p;
}

// The best score `budget` evaluations find, in batches of `batch`; random search when `tpe` is
// false.
double BestFound(const Problem& p, uint64_t seed, bool tpe, int64_t budget = 60,
                 int64_t batch = 4) {
  TpeOptions options;
  if (!tpe) options.startup = budget + 1;  // every proposal a random draw
  std::vector<TpeTrial> history;
  double best = -INFINITY;
  for (int64_t b = 0; static_cast<int64_t>(history.size()) < budget; ++b) {
    const auto proposals =
        ProposeTpeBatch(p.distributions, p.Specs(), history, batch, seed, b, options);
    for (const auto& values : proposals) {
      const double s = p.score(values);
      best = std::max(best, s);
      history.push_back({values, s, {}, {}});
    }
  }
  return best;
}

double MedianBest(const Problem& p, bool tpe) {
  std::vector<double> best;
  for (uint64_t seed = 1; seed <= 20; ++seed) best.push_back(BestFound(p, seed, tpe));
  std::sort(best.begin(), best.end());
  return (best[9] + best[10]) / 2;
}

TEST(TpeTest, BeatsRandomSearchOnAQuadratic) {
  const double tpe = MedianBest(Quadratic(), true), random = MedianBest(Quadratic(), false);
  EXPECT_GT(tpe, random) << "tpe " << tpe << ", random " << random;
}

TEST(TpeTest, BeatsRandomSearchWithACategoricalParameter) {
  const double tpe = MedianBest(WithACategory(), true), random = MedianBest(WithACategory(), false);
  EXPECT_GT(tpe, random) << "tpe " << tpe << ", random " << random;
}

TEST(TpeTest, BeatsRandomSearchOnALogScaleAndAnIntegerRange) {
  const double tpe = MedianBest(LogScale(), true), random = MedianBest(LogScale(), false);
  EXPECT_GT(tpe, random) << "tpe " << tpe << ", random " << random;
}

TEST(TpeTest, MultivariateBeatsRandomSearchToo) {
  const Problem p = Quadratic();
  std::vector<double> best;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    TpeOptions options;
    options.multivariate = true;
    std::vector<TpeTrial> history;
    double b = -INFINITY;
    for (int64_t k = 0; history.size() < 60; ++k) {
      for (const auto& v :
           ProposeTpeBatch(p.distributions, p.Specs(), history, 4, seed, k, options)) {
        b = std::max(b, p.score(v));
        history.push_back({v, p.score(v), {}, {}});
      }
    }
    best.push_back(b);
  }
  std::sort(best.begin(), best.end());
  EXPECT_GT((best[9] + best[10]) / 2, MedianBest(p, false));
}

TEST(TpeTest, TheSameHistoryGivesTheSameBatchAndABatchSpreads) {
  const Problem p = Quadratic();
  std::vector<TpeTrial> history;
  for (int i = 0; i < 20; ++i) {
    const std::vector<ParamValue> v = {-5.0 + 0.5 * i, 5.0 - 0.45 * i};
    history.push_back({v, p.score(v), {}, {}});
  }
  const auto a = ProposeTpeBatch(p.distributions, p.Specs(), history, 8, 7, 3, TpeOptions{});
  const auto b = ProposeTpeBatch(p.distributions, p.Specs(), history, 8, 7, 3, TpeOptions{});
  EXPECT_EQ(a, b);
  std::set<std::vector<ParamValue>> distinct(a.begin(), a.end());
  EXPECT_EQ(distinct.size(), 8u);
  // Another batch index, another seed: other proposals.
  EXPECT_NE(a, ProposeTpeBatch(p.distributions, p.Specs(), history, 8, 7, 4, TpeOptions{}));
  EXPECT_NE(a, ProposeTpeBatch(p.distributions, p.Specs(), history, 8, 8, 3, TpeOptions{}));
  // Every value is inside its range.
  for (const auto& v : a) {
    EXPECT_GE(Num(v[0]), -5);
    EXPECT_LE(Num(v[1]), 5);
  }
}

TEST(TpeTest, BeforeStartupEveryProposalIsARandomDrawAndTheGoodShareIsOptunas) {
  const Problem p = Quadratic();
  std::vector<TpeTrial> history = {{{0.3, -0.7}, 0.0, {}, {}}};  // the optimum, once
  const auto early = ProposeTpeBatch(p.distributions, p.Specs(), history, 9, 1, 0, TpeOptions{});
  // Nine random draws over [-5, 5]^2: not clustered at the optimum.
  double spread = 0;
  for (const auto& v : early) spread = std::max(spread, std::abs(Num(v[0]) - 0.3));
  EXPECT_GT(spread, 1.0);
  EXPECT_EQ(TpeGoodCount(1), 1);
  EXPECT_EQ(TpeGoodCount(10), 1);
  EXPECT_EQ(TpeGoodCount(11), 2);
  EXPECT_EQ(TpeGoodCount(100), 10);
  EXPECT_EQ(TpeGoodCount(1000), 25);
}

}  // namespace
}  // namespace mcsweep
