// RatioReporter: Google Benchmark's console output plus, at the end, the ratios between pairs of
// benchmarks measured in the same run (ours against its physical limit), since absolute times on
// shared machines drift but ratios measured together do not.
#ifndef MCSWEEP_TESTS_BENCH_RATIO_REPORTER_H_
#define MCSWEEP_TESTS_BENCH_RATIO_REPORTER_H_

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace mcsweep::bench {

struct Ratio {
  std::string label;
  std::string numerator;                     // benchmark name
  std::string denominator;                   // benchmark name
  std::string counter = "items_per_second";  // or another rate both report, such as "FLOP/s"
};

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  explicit RatioReporter(std::vector<Ratio> ratios) : ratios_(std::move(ratios)) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      for (const auto& [name, counter] : run.counters) {
        rates_[{run.benchmark_name(), name}] = counter.value;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }

  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\nRatios (the first's rate over the second's, same run):\n");
    for (const Ratio& r : ratios_) {
      const auto n = rates_.find({r.numerator, r.counter});
      const auto d = rates_.find({r.denominator, r.counter});
      if (n == rates_.end() || d == rates_.end() || d->second == 0) continue;
      const char* unit = r.counter == "items_per_second" ? "items/s" : r.counter.c_str();
      std::printf("  %-56s %.3f  (%.4g / %.4g %s)\n", r.label.c_str(), n->second / d->second,
                  n->second, d->second, unit);
    }
  }

 private:
  std::vector<Ratio> ratios_;
  std::map<std::pair<std::string, std::string>, double> rates_;  // (benchmark, counter)
};

// The body of every benchmark binary's main(): runs the benchmarks the command line selects and
// prints `ratios` at the end.
inline int RunBenchmarksWithRatios(int argc, char** argv, std::vector<Ratio> ratios) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter(std::move(ratios));
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}

}  // namespace mcsweep::bench

#endif  // MCSWEEP_TESTS_BENCH_RATIO_REPORTER_H_
