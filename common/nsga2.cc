#include "common/nsga2.h"

#include <algorithm>
#include <cmath>

#include "common/pareto.h"
#include "common/rng.h"

namespace mcsweep {

std::vector<std::vector<ParamValue>> ProposeNsga2Batch(
    const std::vector<ParamDistribution>& distributions, const std::vector<const ParamSpec*>& specs,
    const std::vector<TpeTrial>& history, int64_t count, uint64_t seed, int64_t generation,
    int64_t population) {
  // The scored trials and their objectives.
  std::vector<const TpeTrial*> scored;
  std::vector<Point> points;
  for (const TpeTrial& t : history) {
    const Point p = t.objectives.empty() ? Point{t.score} : t.objectives;
    if (t.values.size() != distributions.size() ||
        std::any_of(p.begin(), p.end(), [](double v) { return !std::isfinite(v); })) {
      continue;
    }
    scored.push_back(&t);
    points.push_back(p);
  }
  const bool random = static_cast<int64_t>(scored.size()) < population;
  // The elite, best first: a lower position wins a tournament.
  std::vector<size_t> elite = Nsga2Order(points);
  if (static_cast<int64_t>(elite.size()) > population)
    elite.resize(static_cast<size_t>(population));
  const double mutation = 1.0 / static_cast<double>(std::max<size_t>(1, distributions.size()));

  std::vector<std::vector<ParamValue>> out;
  for (int64_t j = 0; j < count; ++j) {
    Rng rng = ProposalRng(seed, generation, j);
    std::vector<ParamValue> child;
    if (random) {
      for (size_t p = 0; p < distributions.size(); ++p) {
        child.push_back(SampleDistribution(distributions[p], *specs[p], rng));
      }
      out.push_back(std::move(child));
      continue;
    }
    const auto tournament = [&]() {
      const size_t a = rng.UniformInt(elite.size()), b = rng.UniformInt(elite.size());
      return scored[elite[std::min(a, b)]];
    };
    const TpeTrial* first = tournament();
    const TpeTrial* second = tournament();
    for (size_t p = 0; p < distributions.size(); ++p) {
      const bool swap = rng.NextDouble() < 0.5;
      child.push_back((swap ? second : first)->values[p]);
      if (rng.NextDouble() < mutation) {
        child.back() = SampleDistribution(distributions[p], *specs[p], rng);
      }
    }
    out.push_back(std::move(child));
  }
  return out;
}

}  // namespace mcsweep
