// RatioReporter: Google Benchmark's console output plus, at the end, the ratios between pairs of
// benchmarks measured in the same run (ours against its physical limit), since absolute times on
// shared machines drift but ratios measured together do not.
#ifndef MCSWEEP_TESTS_BENCH_RATIO_REPORTER_H_
#define MCSWEEP_TESTS_BENCH_RATIO_REPORTER_H_

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace mcsweep::bench {

struct Ratio {
  std::string label;
  std::string numerator;    // benchmark name
  std::string denominator;  // benchmark name
};

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  explicit RatioReporter(std::vector<Ratio> ratios) : ratios_(std::move(ratios)) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      const auto it = run.counters.find("items_per_second");
      if (it != run.counters.end()) rates_[run.benchmark_name()] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }

  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\nRatios (items/s of the first over the second, same run):\n");
    for (const Ratio& r : ratios_) {
      const auto n = rates_.find(r.numerator), d = rates_.find(r.denominator);
      if (n == rates_.end() || d == rates_.end() || d->second == 0) continue;
      std::printf("  %-48s %.3f  (%.4g / %.4g items/s)\n", r.label.c_str(), n->second / d->second,
                  n->second, d->second);
    }
  }

 private:
  std::vector<Ratio> ratios_;
  std::map<std::string, double> rates_;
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
