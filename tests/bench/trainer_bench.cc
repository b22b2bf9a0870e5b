// DQN and A2C training steps beside the FLOP limit of the same shapes, measured in one run: the
// limit is the set of Eigen matrix products one step performs (forward, targets, backward), timed
// alone on preallocated matrices. Their ratio is the share of the step spent in useful products;
// the rest is sampling, activations, the loss, Adam and the environment.
#include <benchmark/benchmark.h>

#include <vector>

#include "common/rng.h"
#include "tests/bench/ratio_reporter.h"
#include "worker/a2c.h"
#include "worker/dqn.h"
#include "worker/mlp.h"
#include "worker/trainer.h"

namespace mcsweep {
namespace {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;

Matrix Random(int rows, int cols) { return Matrix::Random(rows, cols); }

// One product dst = lhs * rhs (or a transposed operand), with its FLOP count.
struct Product {
  Matrix lhs, rhs, dst;
  bool lhs_t, rhs_t;
  double flops;
};

Product Gemm(int m, int k, int n, bool lhs_t = false, bool rhs_t = false) {
  Product p{lhs_t ? Random(k, m) : Random(m, k),
            rhs_t ? Random(n, k) : Random(k, n),
            Matrix(m, n),
            lhs_t,
            rhs_t,
            2.0 * m * k * n};
  return p;
}

void RunProducts(std::vector<Product>& products) {
  for (Product& p : products) {
    if (p.lhs_t) {
      p.dst.noalias() = p.lhs.transpose() * p.rhs;
    } else if (p.rhs_t) {
      p.dst.noalias() = p.lhs * p.rhs.transpose();
    } else {
      p.dst.noalias() = p.lhs * p.rhs;
    }
    benchmark::DoNotOptimize(p.dst.data());
  }
}

// The products of one training step of an MLP `sizes`: a forward pass over `forward_cols`
// columns, and the backward pass over the first `backward_cols` (weight gradients and the
// gradients flowing into every layer but the first).
std::vector<Product> StepProducts(const std::vector<int>& sizes, int forward_cols,
                                  int backward_cols) {
  std::vector<Product> products;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) {
    products.push_back(Gemm(sizes[l + 1], sizes[l], forward_cols));
  }
  for (size_t l = sizes.size() - 1; l >= 1; --l) {
    products.push_back(Gemm(sizes[l], backward_cols, sizes[l - 1], false, true));       // dW
    if (l >= 2) products.push_back(Gemm(sizes[l - 1], sizes[l], backward_cols, true));  // W^T d
  }
  return products;
}

double Flops(const std::vector<Product>& products) {
  double f = 0;
  for (const Product& p : products) f += p.flops;
  return f;
}

void SetRates(benchmark::State& state, double flops_per_item) {
  state.SetItemsProcessed(state.iterations());
  state.counters["FLOP/s"] =
      benchmark::Counter(flops_per_item * state.iterations(), benchmark::Counter::kIsRate);
}

// DQN, the paper's shapes: s and s' through 2-24-48-3 as one 240-column batch, backward on 120.
const std::vector<int> kDqnSizes = {2, 24, 48, 3};

void BM_DqnTrainStep(benchmark::State& state) {
  PinEigenBlocking();
  Dqn dqn(DqnConfig{}, 1);
  Rng rng(2);
  for (int i = 0; i < 20000; ++i) {
    const float s[2] = {float(rng.Uniform(-1.2, 0.6)), float(rng.Uniform(-0.07, 0.07))};
    const float s2[2] = {s[0] + 0.01f, s[1]};
    dqn.replay().Add(s, int(rng.UniformInt(3)), -1.0f, s2, false);
  }
  for (auto _ : state) benchmark::DoNotOptimize(dqn.TrainStep());
  SetRates(state, Flops(StepProducts(kDqnSizes, 240, 120)));
}
BENCHMARK(BM_DqnTrainStep);

void BM_DqnProductsLimit(benchmark::State& state) {
  PinEigenBlocking();
  std::vector<Product> products = StepProducts(kDqnSizes, 240, 120);
  for (auto _ : state) RunProducts(products);
  SetRates(state, Flops(products));
}
BENCHMARK(BM_DqnProductsLimit);

// A2C, the paper's shapes: the critic 2-400-400-1 over (s, s') and backward on s; the actor
// 2-40-40-2 over s and backward on it. One environment step included.
const std::vector<int> kCriticSizes = {2, 400, 400, 1};
const std::vector<int> kActorSizes = {2, 40, 40, 2};

std::vector<Product> A2cProducts() {
  std::vector<Product> p = StepProducts(kCriticSizes, 2, 1);
  std::vector<Product> actor = StepProducts(kActorSizes, 1, 1);
  for (Product& a : actor) p.push_back(std::move(a));
  return p;
}

void BM_A2cTrainStep(benchmark::State& state) {
  PinEigenBlocking();
  A2c a2c(A2cConfig{}, 1);
  for (auto _ : state) benchmark::DoNotOptimize(a2c.TrainStep());
  SetRates(state, Flops(A2cProducts()));
}
BENCHMARK(BM_A2cTrainStep);

void BM_A2cProductsLimit(benchmark::State& state) {
  PinEigenBlocking();
  std::vector<Product> products = A2cProducts();
  for (auto _ : state) RunProducts(products);
  SetRates(state, Flops(products));
}
BENCHMARK(BM_A2cProductsLimit);

// Adam alone over the critic's parameters: the part of an A2C step no product accounts for.
void BM_AdamCriticParams(benchmark::State& state) {
  const int64_t n = 2 * 400 + 400 + 400 * 400 + 400 + 400 + 1;
  Adam<float> adam(n, 1e-3f);
  Eigen::VectorXf p = Eigen::VectorXf::Random(n), g = Eigen::VectorXf::Random(n);
  for (auto _ : state) {
    adam.Step(p, g);
    benchmark::DoNotOptimize(p.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AdamCriticParams);

// For scale: a large square product, near this core's peak for Eigen's baseline-SSE2 kernels.
void BM_GemmPeak256(benchmark::State& state) {
  PinEigenBlocking();
  std::vector<Product> products = {Gemm(256, 256, 256)};
  for (auto _ : state) RunProducts(products);
  SetRates(state, Flops(products));
}
BENCHMARK(BM_GemmPeak256);

// A checkpoint of each trainer in its largest state: DQN and A2C after enough episodes to fill
// their replay memory (DQN's 20,000 transitions), Q-learning's table. What a worker pays every
// --checkpoint-seconds, beside the train steps that time buys.
void SaveCheckpointOf(benchmark::State& state, const std::string& algorithm, int64_t episodes) {
  PinEigenBlocking();
  const TrainerInfo* info = *FindTrainer(algorithm);
  auto params = ResolveParams(algorithm, info->params, {{"episodes", episodes}});
  auto trainer = info->create(*params, 1);
  RunTrainer(*trainer, episodes, [](const EpisodeResult&) { return true; });
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string saved = trainer->SaveCheckpoint();
    bytes = saved.size();
    benchmark::DoNotOptimize(saved.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["bytes"] = static_cast<double>(bytes);
}
void BM_DqnSaveCheckpoint(benchmark::State& state) { SaveCheckpointOf(state, "dqn", 25); }
BENCHMARK(BM_DqnSaveCheckpoint)->Unit(benchmark::kMillisecond);
void BM_A2cSaveCheckpoint(benchmark::State& state) { SaveCheckpointOf(state, "a2c", 25); }
BENCHMARK(BM_A2cSaveCheckpoint)->Unit(benchmark::kMillisecond);
void BM_QLearningSaveCheckpoint(benchmark::State& state) {
  SaveCheckpointOf(state, "qlearning", 50);
}
BENCHMARK(BM_QLearningSaveCheckpoint)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mcsweep

int main(int argc, char** argv) {
  return mcsweep::bench::RunBenchmarksWithRatios(
      argc, argv,
      {
          {"DQN train step / its products alone (FLOP limit)", "BM_DqnTrainStep",
           "BM_DqnProductsLimit"},
          {"A2C train step / its products alone (FLOP limit)", "BM_A2cTrainStep",
           "BM_A2cProductsLimit"},
          {"DQN train steps in the time of one checkpoint", "BM_DqnTrainStep",
           "BM_DqnSaveCheckpoint"},
          {"A2C train steps in the time of one checkpoint", "BM_A2cTrainStep",
           "BM_A2cSaveCheckpoint"},
      });
}
