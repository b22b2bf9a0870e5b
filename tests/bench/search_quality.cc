// How good a front mcsweep's searches for several objectives find: MOTPE (method: tpe with
// objectives:, one proposal at a time as Optuna proposes, and in batches of 8 as a sweep runs
// them in parallel), NSGA-II (method: nsga2, population 20) and random draws, on ZDT1, ZDT2 and
// ZDT3 (Zitzler, Deb and Thiele 2000; 10 variables in [0, 1], both objectives minimised) at a
// budget of TRIALS configurations. Prints one line per run, FUNCTION SAMPLER SEED HYPERVOLUME
// (below (1.1, 11) in the minimised objectives: every point ZDT gives there counts), as
// tests/bench/optuna_zdt.py prints Optuna's; docs/search.md reports
// the medians of both.
//
// usage: mcsweep_search_quality [TRIALS=200] [SEEDS=10]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "common/nsga2.h"
#include "common/pareto.h"
#include "common/tpe.h"

namespace {

using mcsweep::ParamValue;
using mcsweep::Point;

constexpr int kVariables = 10;

Point Zdt(const std::string& name, const std::vector<ParamValue>& v) {
  const double f1 = std::get<double>(v[0]);
  double sum = 0;
  for (size_t i = 1; i < v.size(); ++i) sum += std::get<double>(v[i]);
  const double g = 1 + 9 * sum / static_cast<double>(v.size() - 1);
  if (name == "zdt1") return {f1, g * (1 - std::sqrt(f1 / g))};
  if (name == "zdt2") return {f1, g * (1 - (f1 / g) * (f1 / g))};
  return {f1, g * (1 - std::sqrt(f1 / g) - f1 / g * std::sin(10 * M_PI * f1))};
}

using Propose = std::function<std::vector<std::vector<ParamValue>>(
    const std::vector<mcsweep::TpeTrial>&, int64_t count, int64_t batch)>;

// The hypervolume of everything `propose` tried in `trials`, `batch` at a time.
double Run(const std::string& name, int64_t trials, int64_t batch, const Propose& propose) {
  std::vector<mcsweep::TpeTrial> history;
  std::vector<Point> found;
  for (int64_t b = 0; static_cast<int64_t>(history.size()) < trials; ++b) {
    const int64_t n = std::min(batch, trials - static_cast<int64_t>(history.size()));
    for (const std::vector<ParamValue>& v : propose(history, n, b)) {
      const Point f = Zdt(name, v);
      mcsweep::TpeTrial t;
      t.values = v;
      t.objectives = {-f[0], -f[1]};
      history.push_back(t);
      found.push_back(t.objectives);
    }
  }
  return mcsweep::Hypervolume(found, {-1.1, -11.0});
}

}  // namespace

int main(int argc, char** argv) {
  const int64_t trials = argc > 1 ? std::atoll(argv[1]) : 200;
  const int64_t seeds = argc > 2 ? std::atoll(argv[2]) : 10;
  std::vector<mcsweep::ParamDistribution> distributions;
  std::vector<mcsweep::ParamSpec> specs;
  for (int i = 0; i < kVariables; ++i) {
    mcsweep::ParamDistribution d;
    d.name = "x" + std::to_string(i);
    d.draw = mcsweep::ParamDraw::kUniform;
    d.lo = 0;
    d.hi = 1;
    distributions.push_back(d);
    specs.push_back(mcsweep::DoubleParam(d.name, 0, mcsweep::Interval::Closed(0, 1), ""));
  }
  std::vector<const mcsweep::ParamSpec*> spec_ptrs;
  for (const mcsweep::ParamSpec& s : specs) spec_ptrs.push_back(&s);
  for (const std::string name : {"zdt1", "zdt2", "zdt3"}) {
    for (uint64_t seed = 1; seed <= static_cast<uint64_t>(seeds); ++seed) {
      const mcsweep::TpeOptions options;  // Optuna's defaults: 10 random, 24 candidates
      const auto tpe = [&](const auto& h, int64_t n, int64_t b) {
        return mcsweep::ProposeTpeBatch(distributions, spec_ptrs, h, n, seed, b, options);
      };
      const auto nsga2 = [&](const auto& h, int64_t n, int64_t b) {
        return mcsweep::ProposeNsga2Batch(distributions, spec_ptrs, h, n, seed, b, 20);
      };
      const auto random = [&](const auto& h, int64_t n, int64_t b) {
        return mcsweep::ProposeNsga2Batch(distributions, spec_ptrs, h, n, seed, b, trials + 1);
      };
      std::printf("%s random %llu %.6f\n", name.c_str(), static_cast<unsigned long long>(seed),
                  Run(name, trials, 20, random));
      std::printf("%s tpe %llu %.6f\n", name.c_str(), static_cast<unsigned long long>(seed),
                  Run(name, trials, 1, tpe));
      std::printf("%s tpe-batch8 %llu %.6f\n", name.c_str(), static_cast<unsigned long long>(seed),
                  Run(name, trials, 8, tpe));
      std::printf("%s nsga2 %llu %.6f\n", name.c_str(), static_cast<unsigned long long>(seed),
                  Run(name, trials, 20, nsga2));
      std::fflush(stdout);
    }
  }
  return 0;
}
