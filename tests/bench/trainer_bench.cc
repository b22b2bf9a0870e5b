// DQN and A2C training steps beside the FLOP limits of the same shapes, measured in one run: the
// matrix products one step performs (forward, targets, backward) timed alone on preallocated
// matrices through worker/kernels on each instruction set, and the multiply-add peak of each.
// The step over its products is the share spent in useful products; the rest is sampling,
// activations, the loss, Adam and the environment.
#include <benchmark/benchmark.h>

#include <mutex>
#include <string>
#include <vector>

#include "common/rng.h"
#include "tests/bench/ratio_reporter.h"
#include "worker/a2c.h"
#include "worker/dqn.h"
#include "worker/kernels/kernels.h"
#include "worker/mlp.h"
#include "worker/trainer.h"

namespace mcsweep {
namespace {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;
using kernels::Isa;

Matrix Random(int rows, int cols) { return Matrix::Random(rows, cols); }

// One product of a training step as the network computes it (worker/mlp.cc): its operands in
// their layout, preallocated, and its FLOP count.
struct Product {
  Matrix a, b, c, bias;
  bool gemv_t = false;  // W^T * delta over one column: kernels::GemvT
  int m = 0, n = 0, k = 0;
  double flops = 0;
};

// out (m x n) = A (m x k) * B (k x n) [+ bias], A read along its columns.
Product Gemm(int m, int n, int k, bool bias = false) {
  Product p;
  p.a = Random(m, k);
  p.b = Random(k, n);
  p.c = Matrix(m, n);
  if (bias) p.bias = Random(m, 1);
  p.m = m, p.n = n, p.k = k;
  p.flops = 2.0 * m * n * k;
  return p;
}

// y (n) = W^T x with W (m x n): the backward product of a one-column batch.
Product GemvT(int m, int n) {
  Product p;
  p.a = Random(m, n);
  p.b = Random(m, 1);
  p.c = Matrix(n, 1);
  p.gemv_t = true;
  p.m = m, p.n = n;
  p.flops = 2.0 * m * n;
  return p;
}

void RunProducts(std::vector<Product>& products, Isa isa) {
  for (Product& p : products) {
    if (p.gemv_t) {
      kernels::GemvTArgs<float> g;
      g.m = p.m, g.n = p.n, g.a = p.a.data(), g.lda = p.m, g.x = p.b.data(), g.y = p.c.data();
      kernels::GemvT(g, isa);
    } else {
      kernels::GemmArgs<float> g;
      g.m = p.m, g.n = p.n, g.k = p.k, g.a = p.a.data(), g.lda = p.m;
      g.b = p.b.data(), g.b_p = 1, g.b_j = p.k, g.c = p.c.data(), g.ldc = p.m;
      g.bias = p.bias.size() > 0 ? p.bias.data() : nullptr;
      kernels::Gemm(g, isa);
    }
    benchmark::DoNotOptimize(p.c.data());
  }
}

// The products of one training step of an MLP `sizes`, oriented as Mlp orients them: the
// forward pass over `forward_cols` columns (W * A + b), then backward over `backward_cols`: each
// weight gradient along its longer side, and the gradient into every layer but the first (W^T
// copied and multiplied from 4 columns on, GemvT below).
std::vector<Product> StepProducts(const std::vector<int>& sizes, int forward_cols,
                                  int backward_cols) {
  std::vector<Product> products;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) {
    products.push_back(Gemm(sizes[l + 1], forward_cols, sizes[l], /*bias=*/true));
  }
  for (size_t l = sizes.size() - 1; l >= 1; --l) {
    const int out = sizes[l], in = sizes[l - 1];
    products.push_back(in > out ? Gemm(in, out, backward_cols) : Gemm(out, in, backward_cols));
    if (l >= 2) {
      if (backward_cols >= kGemmBackwardCols) {
        products.push_back(Gemm(in, backward_cols, out));
      } else {
        for (int c = 0; c < backward_cols; ++c) products.push_back(GemvT(out, in));
      }
    }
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

// The same products through Eigen (its baseline SSE2 kernels, blocking pinned), as the networks
// computed them before worker/kernels: the yardstick of what the kernels gained.
void RunProductsEigen(std::vector<Product>& products) {
  for (Product& p : products) {
    if (p.gemv_t) {
      p.c.noalias() = p.a.transpose() * p.b;
    } else {
      p.c.noalias() = p.a * p.b;
      if (p.bias.size() > 0) p.c.colwise() += p.bias.col(0);
    }
    benchmark::DoNotOptimize(p.c.data());
  }
}

// Eigen's GEMM blocking pinned to fixed cache sizes, as the networks' products once were, so the
// baseline does not change with the CPU's caches.
void PinEigenBlocking() {
  static std::once_flag once;
  std::call_once(once, [] { Eigen::setCpuCacheSizes(32 * 1024, 512 * 1024, 8 * 1024 * 1024); });
}

void EigenProducts(benchmark::State& state, std::vector<Product> products) {
  PinEigenBlocking();
  for (auto _ : state) RunProductsEigen(products);
  SetRates(state, Flops(products));
}

// The step's products alone on one instruction set (skipped where the CPU lacks it).
void ProductsOn(benchmark::State& state, std::vector<Product> products, Isa isa) {
  if (!kernels::CpuSupports(isa)) {
    state.SkipWithError("this CPU lacks the instruction set");
    return;
  }
  for (auto _ : state) RunProducts(products, isa);
  SetRates(state, Flops(products));
}

// The FLOP limit of an instruction set: independent vector multiply-and-adds, nothing else.
void BM_MulAddPeak(benchmark::State& state) {
  const Isa isa = static_cast<Isa>(state.range(0));
  if (!kernels::CpuSupports(isa)) {
    state.SkipWithError("this CPU lacks the instruction set");
    return;
  }
  constexpr long kRounds = 100000;
  for (auto _ : state) benchmark::DoNotOptimize(kernels::MulAddPeak(isa, kRounds, 0.5f, 1.0f));
  state.SetItemsProcessed(state.iterations());
  state.counters["FLOP/s"] = benchmark::Counter(
      2.0 * 12 * kernels::Lanes(isa) * kRounds * state.iterations(), benchmark::Counter::kIsRate);
  state.SetLabel(std::string(kernels::IsaName(isa)));
}
BENCHMARK(BM_MulAddPeak)->Arg(int(Isa::kSse2))->Arg(int(Isa::kAvx2))->Arg(int(Isa::kAvx512));

// DQN, the paper's shapes: s and s' through 2-24-48-3 as one 240-column batch, backward on 120.
const std::vector<int> kDqnSizes = {2, 24, 48, 3};

void BM_DqnTrainStep(benchmark::State& state) {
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

// Its products alone, on every instruction set: /0 SSE2, /1 AVX2, /2 AVX-512.
void BM_DqnProducts(benchmark::State& state) {
  ProductsOn(state, StepProducts(kDqnSizes, 240, 120), static_cast<Isa>(state.range(0)));
}
BENCHMARK(BM_DqnProducts)->Arg(int(Isa::kSse2))->Arg(int(Isa::kAvx2))->Arg(int(Isa::kAvx512));
void BM_DqnProductsEigen(benchmark::State& state) {
  EigenProducts(state, StepProducts(kDqnSizes, 240, 120));
}
BENCHMARK(BM_DqnProductsEigen);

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
  A2c a2c(A2cConfig{}, 1);
  for (auto _ : state) benchmark::DoNotOptimize(a2c.TrainStep());
  SetRates(state, Flops(A2cProducts()));
}
BENCHMARK(BM_A2cTrainStep);

void BM_A2cProducts(benchmark::State& state) {
  ProductsOn(state, A2cProducts(), static_cast<Isa>(state.range(0)));
}
BENCHMARK(BM_A2cProducts)->Arg(int(Isa::kSse2))->Arg(int(Isa::kAvx2))->Arg(int(Isa::kAvx512));
void BM_A2cProductsEigen(benchmark::State& state) { EigenProducts(state, A2cProducts()); }
BENCHMARK(BM_A2cProductsEigen);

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

// The critic's backward pass and Adam step on one column (A2C's update), as two passes
// (Backward, then Step over the gradient) and fused (BackwardAdam): the same bits, measured
// side by side.
void CriticUpdate(benchmark::State& state, bool fused) {
  Rng rng(3);
  Mlp<float> critic(kCriticSizes, Activation::kElu, Activation::kIdentity, rng);
  Adam<float> adam(critic.num_params(), 1e-3f);
  Mlp<float>::Matrix x(2, 2), grad(1, 1);
  x << 0.1f, 0.2f, -0.3f, 0.01f;
  grad(0, 0) = 0.5f;
  critic.Forward(x);
  for (auto _ : state) {
    if (fused) {
      critic.BackwardAdam(grad, adam);
    } else {
      critic.Backward(grad);
      adam.Step(critic.params(), critic.grads());
    }
    benchmark::DoNotOptimize(critic.params().data());
  }
  state.SetItemsProcessed(state.iterations());
}
void BM_CriticBackwardThenAdam(benchmark::State& state) { CriticUpdate(state, false); }
BENCHMARK(BM_CriticBackwardThenAdam);
void BM_CriticBackwardAdamFused(benchmark::State& state) { CriticUpdate(state, true); }
BENCHMARK(BM_CriticBackwardAdamFused);

// For scale: a large square product on the widest instruction set.
void BM_Gemm256(benchmark::State& state) {
  ProductsOn(state, {Gemm(256, 256, 256)}, kernels::BestIsa());
}
BENCHMARK(BM_Gemm256);

// A checkpoint of each trainer in its largest state: DQN and A2C after enough episodes to fill
// their replay memory (DQN's 20,000 transitions), Q-learning's table. What a worker pays every
// --checkpoint-seconds, beside the train steps that time buys.
void SaveCheckpointOf(benchmark::State& state, const std::string& algorithm, int64_t episodes) {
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
  using mcsweep::kernels::Isa;
  const Isa best = mcsweep::kernels::BestIsa();
  const std::string on = "/" + std::to_string(static_cast<int>(best));
  const std::string sse2 = "/" + std::to_string(static_cast<int>(Isa::kSse2));
  const std::string name(mcsweep::kernels::IsaName(best));
  return mcsweep::bench::RunBenchmarksWithRatios(
      argc, argv,
      {
          {"DQN train step / its products alone on " + name, "BM_DqnTrainStep",
           "BM_DqnProducts" + on},
          {"DQN train step / " + name + " multiply-add peak (FLOP/s)", "BM_DqnTrainStep",
           "BM_MulAddPeak" + on, "FLOP/s"},
          {"DQN products on " + name + " / on sse2", "BM_DqnProducts" + on,
           "BM_DqnProducts" + sse2},
          {"DQN products on " + name + " / through Eigen (SSE2)", "BM_DqnProducts" + on,
           "BM_DqnProductsEigen"},
          {"A2C train step / its products alone on " + name, "BM_A2cTrainStep",
           "BM_A2cProducts" + on},
          {"A2C products on " + name + " / through Eigen (SSE2)", "BM_A2cProducts" + on,
           "BM_A2cProductsEigen"},
          {"A2C critic update fused / backward then Adam", "BM_CriticBackwardAdamFused",
           "BM_CriticBackwardThenAdam"},
          {"A2C products on " + name + " / on sse2", "BM_A2cProducts" + on,
           "BM_A2cProducts" + sse2},
          {name + " multiply-add peak / sse2 (FLOP/s)", "BM_MulAddPeak" + on,
           "BM_MulAddPeak" + sse2, "FLOP/s"},
          {"DQN train steps in the time of one checkpoint", "BM_DqnTrainStep",
           "BM_DqnSaveCheckpoint"},
          {"A2C train steps in the time of one checkpoint", "BM_A2cTrainStep",
           "BM_A2cSaveCheckpoint"},
      });
}
