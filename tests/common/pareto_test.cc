// Pareto fronts, crowding, hypervolume against values worked by hand, and the two searches for
// several objectives (MOTPE's split in TPE, NSGA-II) against random draws on ZDT1 at the same
// budget: a front that covers more of the space, replayed exactly.
#include "common/pareto.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/nsga2.h"
#include "common/objective.h"
#include "common/score.h"
#include "common/tpe.h"

namespace mcsweep {
namespace {

TEST(ParetoTest, FrontsAreTheNondominatedSortsLayers) {
  // Higher is better in both: (3,1), (2,2), (1,3) trade off; (1,1) is dominated by all of them;
  // (2,2) again ties with itself and is dominated by neither copy.
  const std::vector<Point> points = {{3, 1}, {1, 1}, {2, 2}, {1, 3}, {2, 2}, {0, 0}};
  EXPECT_TRUE(Dominates({2, 2}, {1, 1}));
  EXPECT_FALSE(Dominates({2, 2}, {2, 2}));
  EXPECT_FALSE(Dominates({3, 1}, {1, 3}));
  EXPECT_EQ(NondominatedRanks(points), (std::vector<int>{0, 1, 0, 0, 0, 2}));
  // Crowding: the extremes of front 0 infinite, the middle ones by their neighbours' gaps.
  const std::vector<double> d = CrowdingDistances(points, {0, 2, 3, 4});
  EXPECT_TRUE(std::isinf(d[0]) && std::isinf(d[2]));
  EXPECT_DOUBLE_EQ(d[1], 0.0 + 1.0 / 2 + 1.0 / 2);  // (2,2) first of its copies: 0 then 1 ahead
  EXPECT_EQ(Nsga2Order(points).front(), 0u);
  EXPECT_EQ(Nsga2Order(points).back(), 5u);
}

TEST(ParetoTest, HypervolumeIsTheUnionOfTheBoxesAboveTheReference) {
  EXPECT_DOUBLE_EQ(Hypervolume({{1, 3}, {2, 2}, {3, 1}}, {0, 0}), 3 + 2 + 1);
  EXPECT_DOUBLE_EQ(Hypervolume({{1, 3}, {2, 2}, {3, 1}, {1, 1}}, {0, 0}), 6);  // dominated: nothing
  EXPECT_DOUBLE_EQ(Hypervolume({{2, 1, 1}, {1, 2, 1}}, {0, 0, 0}), 2 + 2 - 1);
  EXPECT_DOUBLE_EQ(Hypervolume({{-1, 5}}, {0, 0}), 0);  // not above the reference
  EXPECT_DOUBLE_EQ(Hypervolume({}, {0, 0}), 0);
  // MOTPE's good ones: a whole first front, then of the second the point adding the most.
  const std::vector<Point> points = {{4, 4}, {1, 3.5}, {3.5, 1}, {2.5, 2.5}, {0.5, 0.5}};
  EXPECT_EQ(BestByHypervolume(points, {0, 0}, 2), (std::vector<size_t>{0, 3}));
  EXPECT_EQ(BestByHypervolume(points, {0, 0}, 1), (std::vector<size_t>{0}));
  EXPECT_EQ(ReferenceBelow({{1, 10}, {3, 10}}), (Point{0.8, 9}));
}

// ZDT1 (Zitzler, Deb and Thiele 2000) over [0, 1]^5, both objectives minimised; a front's
// hypervolume above (1.1, 1.1) in the minimised space (at most 1.21 - 1/3).
struct Zdt1 {
  std::vector<ParamDistribution> distributions;
  std::vector<ParamSpec> specs;
  Zdt1() {
    for (int i = 0; i < 5; ++i) {
      ParamDistribution d;
      d.name = "x" + std::to_string(i);
      d.draw = ParamDraw::kUniform;
      d.lo = 0;
      d.hi = 1;
      distributions.push_back(d);
      specs.push_back(DoubleParam(d.name, 0, Interval::Closed(0, 1), ""));
    }
  }
  std::vector<const ParamSpec*> Specs() const {
    std::vector<const ParamSpec*> out;
    for (const ParamSpec& s : specs) out.push_back(&s);
    return out;
  }
  static Point Minimised(const std::vector<ParamValue>& v) {
    const double f1 = std::get<double>(v[0]);
    double sum = 0;
    for (size_t i = 1; i < v.size(); ++i) sum += std::get<double>(v[i]);
    const double g = 1 + 9 * sum / static_cast<double>(v.size() - 1);
    return {f1, g * (1 - std::sqrt(f1 / g))};
  }
};

// Runs `batches` of `batch` proposals from `propose` and gives the hypervolume of all scored.
template <typename Propose>
double SearchHypervolume(int64_t batches, int64_t batch, Propose propose) {
  std::vector<TpeTrial> history;
  std::vector<Point> found;
  for (int64_t b = 0; b < batches; ++b) {
    for (const std::vector<ParamValue>& v : propose(history, batch, b)) {
      const Point f = Zdt1::Minimised(v);
      TpeTrial t;
      t.values = v;
      t.objectives = {-f[0], -f[1]};  // higher better
      history.push_back(t);
      found.push_back(t.objectives);
    }
  }
  return Hypervolume(found, {-1.1, -1.1});
}

TEST(ParetoTest, MotpeAndNsga2FindAFrontRandomDrawsDoNotAndReplayIt) {
  const Zdt1 z;
  double tpe = 0, nsga2 = 0, random = 0;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    TpeOptions options;
    tpe += SearchHypervolume(12, 8, [&](const auto& h, int64_t n, int64_t b) {
      return ProposeTpeBatch(z.distributions, z.Specs(), h, n, seed, b, options);
    });
    nsga2 += SearchHypervolume(12, 8, [&](const auto& h, int64_t n, int64_t b) {
      return ProposeNsga2Batch(z.distributions, z.Specs(), h, n, seed, b, 8);
    });
    random += SearchHypervolume(12, 8, [&](const auto& h, int64_t n, int64_t b) {
      return ProposeNsga2Batch(z.distributions, z.Specs(), h, n, seed, b, 1000);  // all random
    });
  }
  EXPECT_GT(tpe, random * 1.1) << "MOTPE " << tpe / 3 << ", random " << random / 3;
  EXPECT_GT(nsga2, random * 1.05) << "NSGA-II " << nsga2 / 3 << ", random " << random / 3;
  // The same history and seed give the same generation, bit for bit.
  const auto once = [&] {
    return SearchHypervolume(4, 8, [&](const auto& h, int64_t n, int64_t b) {
      return ProposeNsga2Batch(z.distributions, z.Specs(), h, n, 7, b, 8);
    });
  };
  EXPECT_EQ(once(), once());
}

// Several objectives rank configurations front by front, the finished ones first.
TEST(ParetoTest, ConfigurationsRankByFrontFinishedOnesFirst) {
  const Objective reward;
  const Objective cost = ObjectiveOf(Objective::Kind::kEnvSteps, "", true);
  std::vector<JobResult> jobs;
  const auto add = [&](int64_t id, double r, double c, JobStatus status = JobStatus::kDone) {
    JobResult j;
    j.job_id = id;
    j.params_json = "{\"x\":" + std::to_string(id) + "}";
    j.status = status;
    j.episodes = 10;
    j.scores = {r, c};
    jobs.push_back(j);
  };
  add(1, -100, 5000);                      // front 0: the best reward
  add(2, -150, 3000);                      // front 0: the cheapest
  add(3, -160, 6000);                      // dominated by both
  add(4, -90, 1000, JobStatus::kStopped);  // better than all, but stopped: after them
  const std::vector<ParetoConfig> fronts = ParetoFronts(jobs, {reward, cost});
  ASSERT_EQ(fronts.size(), 4u);
  EXPECT_EQ(fronts[0].config.first_job, 1);
  EXPECT_EQ(fronts[0].front, 0);
  EXPECT_EQ(fronts[1].config.first_job, 2);
  EXPECT_EQ(fronts[1].front, 0);
  EXPECT_EQ(fronts[2].config.first_job, 3);
  EXPECT_EQ(fronts[2].front, 1);
  EXPECT_EQ(fronts[3].config.first_job, 4);
  EXPECT_EQ(fronts[3].front, 2);
  EXPECT_EQ(fronts[1].scores, (std::vector<double>{-150, 3000}));
}

}  // namespace
}  // namespace mcsweep
