// CMA-ES: it converges on a quadratic where random search does not, in 2 and 6 dimensions; the
// same history gives the same generation, and a generation cut short goes on with exactly the
// members the whole one had; a search that stops improving restarts with twice the population.
#include "common/cmaes.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/rng.h"

namespace mcsweep {
namespace {

// -(sum of (x_i - 0.3)^2): best 0 at x = 0.3.
double Sphere(const std::vector<double>& x) {
  double s = 0;
  for (const double v : x) s += (v - 0.3) * (v - 0.3);
  return -s;
}

// The best score after `evaluations` configurations, each generation told before the next.
double BestFound(size_t dims, int evaluations, uint64_t seed, std::vector<CmaTrial>* tried) {
  double best = -INFINITY;
  while (static_cast<int>(tried->size()) < evaluations) {
    const CmaProposal next = ProposeCmaGeneration(dims, *tried, seed, {});
    EXPECT_EQ(next.first, 0);
    for (const auto& x : next.points) {
      for (const double v : x) EXPECT_TRUE(v >= 0 && v <= 1);
      tried->push_back({x, Sphere(x)});
      best = std::max(best, Sphere(x));
    }
  }
  return best;
}

TEST(CmaesTest, ItConvergesOnAQuadraticWhereRandomSearchDoesNot) {
  for (const size_t dims : {size_t{2}, size_t{6}}) {
    std::vector<CmaTrial> tried;
    const double cma = BestFound(dims, 300, 11, &tried);
    Rng rng(11);
    double random = -INFINITY;
    for (int i = 0; i < 300; ++i) {
      std::vector<double> x(dims);
      for (double& v : x) v = rng.NextDouble();
      random = std::max(random, Sphere(x));
    }
    EXPECT_GT(cma, -1e-3) << dims;
    EXPECT_GT(cma, random * 1e-2) << dims;  // a hundred times closer than random search
  }
  EXPECT_EQ(CmaDefaultPopulation(2), 6);
  EXPECT_EQ(CmaDefaultPopulation(6), 9);
}

TEST(CmaesTest, TheSameHistoryGivesTheSameGenerationAndACutOneGoesOnAsTheWhole) {
  std::vector<CmaTrial> tried;
  BestFound(3, 40, 5, &tried);
  const CmaProposal a = ProposeCmaGeneration(3, tried, 5, {});
  const CmaProposal b = ProposeCmaGeneration(3, tried, 5, {});
  ASSERT_EQ(a.points, b.points);
  // Cut after two of its members: the rest are the whole generation's others.
  std::vector<CmaTrial> cut = tried;
  cut.push_back({a.points[0], Sphere(a.points[0])});
  cut.push_back({a.points[1], Sphere(a.points[1])});
  const CmaProposal rest = ProposeCmaGeneration(3, cut, 5, {});
  EXPECT_EQ(rest.generation, a.generation);
  EXPECT_EQ(rest.first, 2);
  ASSERT_EQ(rest.points.size(), a.points.size() - 2);
  for (size_t j = 0; j < rest.points.size(); ++j) EXPECT_EQ(rest.points[j], a.points[j + 2]);
  // Another seed, another generation.
  EXPECT_NE(ProposeCmaGeneration(3, tried, 6, {}).points, a.points);
}

TEST(CmaesTest, ASearchThatStopsImprovingRestartsWithTwiceThePopulation) {
  // A flat function: nothing improves, so it restarts once its window of generations is flat.
  std::vector<CmaTrial> tried;
  size_t doubled_at = 0;
  for (int g = 0; g < 60 && doubled_at == 0; ++g) {
    const CmaProposal next = ProposeCmaGeneration(2, tried, 3, {});
    if (next.points.size() == 12) doubled_at = tried.size();
    for (const auto& x : next.points) tried.push_back({x, 1.0});
  }
  EXPECT_GT(doubled_at, 0u);
  EXPECT_EQ(doubled_at % 6, 0u);
  // Without restarts it keeps its population.
  CmaOptions none;
  none.restarts = false;
  EXPECT_EQ(ProposeCmaGeneration(2, tried, 3, none).points.size(), 6u);
}

}  // namespace
}  // namespace mcsweep
