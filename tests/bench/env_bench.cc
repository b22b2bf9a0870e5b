// Environment and Q-learning throughput: env steps/s for both Mountain Car variants, Q-learning
// steps/s, and Q-learning against the bare env loop (its limit), measured in one run.
#include <benchmark/benchmark.h>

#include "common/rng.h"
#include "tests/bench/ratio_reporter.h"
#include "worker/mountain_car.h"
#include "worker/qlearning.h"

namespace mcsweep {
namespace {

constexpr int64_t kStepsPerIteration = 1 << 16;

// The bare loop Q-learning runs: random action, step, reset at the goal or the paper's limit.
void BM_MountainCarEnvLoop(benchmark::State& state) {
  MountainCar env;
  Rng rng(1);
  env.Reset(rng);
  int64_t t = 0;
  for (auto _ : state) {
    for (int64_t i = 0; i < kStepsPerIteration; ++i) {
      const StepResult r = env.Step(static_cast<int>(rng.UniformInt(3)));
      if (r.terminated || ++t == 25000) {
        env.Reset(rng);
        t = 0;
      }
    }
    benchmark::DoNotOptimize(env.state());
  }
  state.SetItemsProcessed(state.iterations() * kStepsPerIteration);
}
BENCHMARK(BM_MountainCarEnvLoop);

void BM_MountainCarContinuousEnvLoop(benchmark::State& state) {
  MountainCarContinuous env;
  Rng rng(1);
  env.Reset(rng);
  int64_t t = 0;
  for (auto _ : state) {
    for (int64_t i = 0; i < kStepsPerIteration; ++i) {
      const StepResult r = env.Step(rng.Uniform(-1.0, 1.0));
      if (r.terminated || ++t == 999) {
        env.Reset(rng);
        t = 0;
      }
    }
    benchmark::DoNotOptimize(env.state());
  }
  state.SetItemsProcessed(state.iterations() * kStepsPerIteration);
}
BENCHMARK(BM_MountainCarContinuousEnvLoop);

// Q-learning with the paper's baseline settings, one episode per iteration, counting env steps.
void BM_QLearningBaseline(benchmark::State& state) {
  QLearning q(QLearningConfig{}, 1);
  int64_t steps = 0;
  for (auto _ : state) steps += q.TrainEpisode().steps;
  state.SetItemsProcessed(steps);
}
BENCHMARK(BM_QLearningBaseline)->Iterations(5000);

// The whole paper baseline (5,000 episodes) as one timed unit.
void BM_QLearningPaperBaselineRun(benchmark::State& state) {
  int64_t steps = 0;
  for (auto _ : state) {
    QLearning q(QLearningConfig{}, 1);
    for (int i = 0; i < 5000; ++i) steps += q.TrainEpisode().steps;
  }
  state.SetItemsProcessed(steps);
}
BENCHMARK(BM_QLearningPaperBaselineRun)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mcsweep

int main(int argc, char** argv) {
  return mcsweep::bench::RunBenchmarksWithRatios(argc, argv, {
      {"Q-learning steps/s / bare env loop", "BM_QLearningBaseline/iterations:5000",
       "BM_MountainCarEnvLoop"},
      {"Q-learning (whole run) / bare env loop", "BM_QLearningPaperBaselineRun",
       "BM_MountainCarEnvLoop"},
  });
}
