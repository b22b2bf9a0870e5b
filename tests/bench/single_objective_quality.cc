// How close mcsweep's searches for one objective get to a known minimum, through the same path a
// sweep takes (its file parsed, each batch expanded from the history of those before): random
// search, TPE one proposal at a time (as Optuna proposes) and in batches of 8 (as a sweep runs on 8
// workers), and CMA-ES (a generation a batch), on Branin (2-D), Hartmann-6 (6-D) and a
// log-scaled learning rate with an integer width. Prints one line per run, FUNCTION SAMPLER SEED
// REGRET (the best value found minus the minimum), as deploy/search/optuna_single.py prints
// Optuna's; deploy/search/compare_optuna.sh makes docs/search.md's table of medians.
//
// usage: mcsweep_single_quality [TRIALS=60] [SEEDS=10] [STARTUP=10]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/sweep_expansion.h"
#include "common/sweep_spec.h"
#include "common/tpe.h"

namespace {

using mcsweep::ParamSet;

struct Function {
  std::string name;
  std::string parameters;  // the sweep file's parameters: section
  double minimum;
  std::function<double(const ParamSet&)> f;
};

double Branin(const ParamSet& p) {
  const double x1 = p.Double("x1"), x2 = p.Double("x2");
  const double b = 5.1 / (4 * M_PI * M_PI), c = 5 / M_PI, t = 1 / (8 * M_PI);
  return std::pow(x2 - b * x1 * x1 + c * x1 - 6, 2) + 10 * (1 - t) * std::cos(x1) + 10;
}

double Hartmann6(const ParamSet& p) {
  static const double a[4][6] = {{10, 3, 17, 3.5, 1.7, 8},
                                 {0.05, 10, 17, 0.1, 8, 14},
                                 {3, 3.5, 1.7, 10, 17, 8},
                                 {17, 8, 0.05, 10, 0.1, 14}};
  static const double pm[4][6] = {{0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886},
                                  {0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991},
                                  {0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650},
                                  {0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381}};
  static const double alpha[4] = {1.0, 1.2, 3.0, 3.2};
  double sum = 0;
  for (int i = 0; i < 4; ++i) {
    double inner = 0;
    for (int j = 0; j < 6; ++j) {
      const double x = p.Double("x" + std::to_string(j + 1));
      inner += a[i][j] * (x - pm[i][j]) * (x - pm[i][j]);
    }
    sum += alpha[i] * std::exp(-inner);
  }
  return -sum;
}

// A learning rate on a log scale (best 1e-3) and an integer width (best 37).
double LearningRate(const ParamSet& p) {
  return std::pow(std::log10(p.Double("lr")) + 3, 2) +
         std::pow(static_cast<double>(p.Int("width")) - 37, 2) / 100;
}

std::vector<Function> Functions() {
  std::string six;
  for (int j = 1; j <= 6; ++j) six += "  x" + std::to_string(j) + ": {uniform: [0.0, 1.0]}\n";
  return {{"branin", "  x1: {uniform: [-5.0, 10.0]}\n  x2: {uniform: [0.0, 15.0]}\n", 0.397887,
           Branin},
          {"hartmann6", six, -3.32237, Hartmann6},
          {"lr_width", "  lr: {log_uniform: [0.00001, 0.1]}\n  width: {uniform: [1, 100]}\n", 0,
           LearningRate}};
}

mcsweep::AlgorithmParams Algorithms() {
  using mcsweep::DoubleParam;
  using mcsweep::Interval;
  std::vector<mcsweep::ParamSpec> params = {
      DoubleParam("x1", 0, Interval::Unbounded(), ""), DoubleParam("x2", 0, Interval::Unbounded(), ""),
      DoubleParam("lr", 0.1, Interval::OpenClosed(0, 1), ""),
      mcsweep::IntParam("width", 1, 1, 1000, ""), mcsweep::IntParam("episodes", 1, 1, 10, "")};
  for (int j = 3; j <= 6; ++j) {
    params.push_back(DoubleParam("x" + std::to_string(j), 0, Interval::Unbounded(), ""));
  }
  return {{"f", params}};
}

// The regret of one search of `f` by `method` (its file's extra lines `extra`).
double Regret(const Function& f, const std::string& method, const std::string& extra, int trials,
              int seed) {
  const mcsweep::AlgorithmParams algorithms = Algorithms();
  const std::string text = "name: q\nalgorithm: f\nepisodes: 1\nmethod: " + method +
                           "\ncount: " + std::to_string(trials) + "\nseed: " +
                           std::to_string(seed) + "\nparameters:\n" + f.parameters + extra;
  auto spec = mcsweep::ParseSweepSpec(text, "q.yaml", algorithms);
  if (!spec.ok()) {
    std::fprintf(stderr, "%s\n", spec.status().message().c_str());
    std::exit(2);
  }
  double best = INFINITY;
  std::vector<mcsweep::TpeTrial> history;
  const auto tell = [&](const std::vector<mcsweep::JobSpec>& jobs) {
    for (const mcsweep::JobSpec& j : jobs) {
      const double value = f.f(j.params);
      best = std::min(best, value);
      mcsweep::TpeTrial t;
      for (const auto& d : spec->distributions) t.values.push_back(j.params.values().at(d.name));
      t.score = -value;  // the searches take higher as better
      history.push_back(t);
    }
  };
  if (!spec->batched()) {
    tell(*mcsweep::ExpandSweep(*spec, "q.yaml", algorithms, 1000000));
  } else {
    for (int64_t b = 0; static_cast<int>(history.size()) < trials; ++b) {
      auto jobs = mcsweep::ExpandTpeBatch(*spec, "q.yaml", algorithms, history, b);
      if (!jobs.ok() || jobs->empty()) break;
      tell(*jobs);
    }
  }
  return best - f.minimum;
}

}  // namespace

int main(int argc, char** argv) {
  const int trials = argc > 1 ? std::atoi(argv[1]) : 60;
  const int seeds = argc > 2 ? std::atoi(argv[2]) : 10;
  const std::string startup = argc > 3 ? argv[3] : "10";
  const std::vector<std::pair<std::string, std::pair<std::string, std::string>>> samplers = {
      {"random", {"random", ""}},
      {"tpe_1", {"tpe", "tpe: {batch: 1, startup: " + startup + "}\n"}},
      {"tpe_8", {"tpe", "tpe: {batch: 8, startup: " + startup + "}\n"}},
      {"cmaes", {"cmaes", ""}}};
  for (const Function& f : Functions()) {
    for (const auto& [name, method] : samplers) {
      for (int seed = 1; seed <= seeds; ++seed) {
        std::printf("%s\t%s\t%d\t%.17g\n", f.name.c_str(), name.c_str(), seed,
                    Regret(f, method.first, method.second, trials, seed));
      }
    }
  }
  return 0;
}
