#include "worker/kernels/kernels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "common/rng.h"
#include "worker/a2c.h"
#include "worker/dqn.h"

namespace mcsweep::kernels {
namespace lanes16 {  // tests/worker/kernels_lanes16.cc (floats: doubles are SSE2's alone)
void Gemm(const GemmArgs<float>& g);
void GemvT(const GemvTArgs<float>& g);
}  // namespace lanes16

namespace {

// The definitions in kernels.h, one output at a time.
template <typename T>
T Finish(Epilogue e, T x, T gate) {
  switch (e) {
    case Epilogue::kNone:
      return x;
    case Epilogue::kRelu:
      return x > 0 ? x : T(0);
    case Epilogue::kReluGrad:
      return gate > 0 ? x : T(0);
    case Epilogue::kEluGrad:
      return gate > 0 ? x : x * (gate + 1);
  }
  return x;
}

template <typename T>
void ReferenceGemm(const GemmArgs<T>& g, bool reversed = false) {
  for (int j = 0; j < g.n; ++j) {
    for (int i = 0; i < g.m; ++i) {
      T s = g.accumulate ? g.c[i + j * g.ldc] : T(0);
      for (int q = 0; q < g.k; ++q) {
        const int p = reversed ? g.k - 1 - q : q;
        s = s + g.a[i + p * g.lda] * g.b[p * g.b_p + j * g.b_j];
      }
      if (g.bias != nullptr) s = s + g.bias[i];
      g.c[i + j * g.ldc] = Finish(g.epilogue, s, g.gate == nullptr ? T(0) : g.gate[i + j * g.ldc]);
    }
  }
}

template <typename T>
void ReferenceGemvT(const GemvTArgs<T>& g) {
  for (int j = 0; j < g.n; ++j) {
    const T* a = g.a + j * g.lda;
    T s[kGemvTSplit] = {};
    const int whole = g.m / kGemvTSplit * kGemvTSplit;
    for (int i = 0; i < whole; ++i) s[i % kGemvTSplit] = s[i % kGemvTSplit] + a[i] * g.x[i];
    for (int w = kGemvTSplit / 2; w >= 1; w /= 2) {
      for (int l = 0; l < w; ++l) s[l] = s[l] + s[l + w];
    }
    T sum = s[0];
    for (int i = whole; i < g.m; ++i) sum = sum + a[i] * g.x[i];
    g.y[j * g.incy] = sum;
  }
}

// Values of many magnitudes, so that a different order of the sums changes the last bits.
template <typename T>
std::vector<T> Values(size_t n, Rng& rng) {
  std::vector<T> v(n);
  for (T& x : v)
    x = static_cast<T>(rng.Uniform(-1, 1) * std::ldexp(1.0, int(rng.UniformInt(21)) - 10));
  return v;
}

// Every path the CPU can run, and the 16-lane code on any CPU.
template <typename T>
std::vector<std::pair<std::string, std::function<void(const GemmArgs<T>&)>>> GemmPaths() {
  std::vector<std::pair<std::string, std::function<void(const GemmArgs<T>&)>>> paths;
  for (Isa isa : {Isa::kSse2, Isa::kAvx2, Isa::kAvx512}) {
    if (CpuSupports(isa)) {
      paths.emplace_back(IsaName(isa), [isa](const GemmArgs<T>& g) { Gemm(g, isa); });
    }
  }
  if constexpr (std::is_same_v<T, float>) {
    paths.emplace_back("16 lanes", [](const GemmArgs<T>& g) { lanes16::Gemm(g); });
  }
  return paths;
}

template <typename T>
std::vector<std::pair<std::string, std::function<void(const GemvTArgs<T>&)>>> GemvTPaths() {
  std::vector<std::pair<std::string, std::function<void(const GemvTArgs<T>&)>>> paths;
  for (Isa isa : {Isa::kSse2, Isa::kAvx2, Isa::kAvx512}) {
    if (CpuSupports(isa)) {
      paths.emplace_back(IsaName(isa), [isa](const GemvTArgs<T>& g) { GemvT(g, isa); });
    }
  }
  if constexpr (std::is_same_v<T, float>) {
    paths.emplace_back("16 lanes", [](const GemvTArgs<T>& g) { lanes16::GemvT(g); });
  }
  return paths;
}

const int kRows[] = {1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 23, 24, 31, 33, 47, 48, 49, 64, 65, 100};
const int kCols[] = {1, 2, 3, 4, 5, 6, 7, 11, 12, 13, 25};
const int kDepths[] = {0, 1, 2, 3, 7, 24, 48, 130};

// One random product: shape, B's layout, padding, bias, accumulation and epilogue drawn from
// `rng`; every path's C (padding included, which none may touch) equal to the reference's.
template <typename T>
void CheckRandomGemm(Rng& rng, int m, int n, int k, int* order_sensitive) {
  GemmArgs<T> g;
  g.m = m, g.n = n, g.k = k;
  g.lda = m + int(rng.UniformInt(3));
  g.ldc = m + int(rng.UniformInt(3));
  const std::vector<T> a = Values<T>(size_t(g.lda) * std::max(k, 1), rng);
  const std::vector<T> b = Values<T>(size_t(std::max(k, 1)) * n, rng);
  const std::vector<T> bias = Values<T>(size_t(m), rng);
  const std::vector<T> gate = Values<T>(size_t(g.ldc) * n, rng);
  const std::vector<T> c0 = Values<T>(size_t(g.ldc) * n, rng);
  g.a = a.data();
  g.b = b.data();
  if (rng.UniformInt(2) == 0) {
    g.b_p = 1, g.b_j = std::max(k, 1);
  } else {
    g.b_p = n, g.b_j = 1;
  }
  g.bias = rng.UniformInt(2) == 0 ? bias.data() : nullptr;
  g.accumulate = rng.UniformInt(4) == 0;
  g.epilogue = static_cast<Epilogue>(rng.UniformInt(4));
  g.gate = gate.data();

  std::vector<T> want = c0;
  GemmArgs<T> r = g;
  r.c = want.data();
  ReferenceGemm(r);
  std::vector<T> reversed = c0;
  r.c = reversed.data();
  ReferenceGemm(r, /*reversed=*/true);
  if (std::memcmp(want.data(), reversed.data(), want.size() * sizeof(T)) != 0) ++*order_sensitive;

  for (const auto& [name, gemm] : GemmPaths<T>()) {
    std::vector<T> got = c0;
    g.c = got.data();
    gemm(g);
    ASSERT_EQ(std::memcmp(got.data(), want.data(), got.size() * sizeof(T)), 0)
        << name << ": m " << m << " n " << n << " k " << k << " lda " << g.lda << " ldc " << g.ldc
        << " b_p " << g.b_p << " bias " << (g.bias != nullptr) << " accumulate " << g.accumulate
        << " epilogue " << int(g.epilogue);
  }
}

template <typename T>
void CheckEveryShape() {
  Rng rng(sizeof(T));
  int cases = 0, order_sensitive = 0;
  for (int m : kRows) {
    for (int n : kCols) {
      const int k = kDepths[rng.UniformInt(std::size(kDepths))];
      ASSERT_NO_FATAL_FAILURE(CheckRandomGemm<T>(rng, m, n, k, &order_sensitive));
      ++cases;
    }
  }
  // Deeper than the padded panel of the last rows holds (1,024 terms): the sums go on across
  // its slices.
  for (int m : {1, 3, 5, 13, 17}) {
    ASSERT_NO_FATAL_FAILURE(CheckRandomGemm<T>(rng, m, 3, 2500, &order_sensitive));
    ++cases;
  }
  // The data tell orders apart: summed backwards, most products come out different.
  EXPECT_GT(order_sensitive, cases / 2) << order_sensitive << " of " << cases;
}

TEST(GemmKernelTest, EveryPathSumsInOrderBitForBitOnEveryShapeFloat) { CheckEveryShape<float>(); }
TEST(GemmKernelTest, EveryPathSumsInOrderBitForBitOnEveryShapeDouble) { CheckEveryShape<double>(); }

template <typename T>
void CheckGemvT() {
  Rng rng(3 + sizeof(T));
  for (int m : {0, 1, 2, 7, 15, 16, 17, 31, 32, 33, 40, 100, 400, 401}) {
    for (int n : {1, 2, 3, 5, 8, 9, 17, 40}) {
      GemvTArgs<T> g;
      g.m = m, g.n = n;
      g.lda = m + int(rng.UniformInt(3));
      g.incy = 1 + int(rng.UniformInt(2));
      const std::vector<T> a = Values<T>(size_t(g.lda) * n + 1, rng);
      const std::vector<T> x = Values<T>(size_t(m) + 1, rng);
      const std::vector<T> y0 = Values<T>(size_t(n) * g.incy, rng);
      g.a = a.data();
      g.x = x.data();
      std::vector<T> want = y0;
      g.y = want.data();
      ReferenceGemvT(g);
      for (const auto& [name, gemv] : GemvTPaths<T>()) {
        std::vector<T> got = y0;
        g.y = got.data();
        gemv(g);
        ASSERT_EQ(std::memcmp(got.data(), want.data(), got.size() * sizeof(T)), 0)
            << name << ": m " << m << " n " << n;
      }
    }
  }
}

TEST(GemvTKernelTest, EveryPathGivesTheFixedSplitBitForBitFloat) { CheckGemvT<float>(); }
TEST(GemvTKernelTest, EveryPathGivesTheFixedSplitBitForBitDouble) { CheckGemvT<double>(); }

TEST(KernelIsaTest, SetActiveIsaRefusesWhatTheCpuLacksAndSse2IsAlwaysThere) {
  const Isa before = ActiveIsa();
  EXPECT_TRUE(CpuSupports(Isa::kSse2));
  EXPECT_TRUE(CpuSupports(BestIsa()));
  for (Isa isa : {Isa::kSse2, Isa::kAvx2, Isa::kAvx512}) {
    EXPECT_EQ(SetActiveIsa(isa), CpuSupports(isa)) << IsaName(isa);
    if (CpuSupports(isa)) {
      EXPECT_EQ(ActiveIsa(), isa);
    }
  }
  SetActiveIsa(before);
}

// Whole training runs on each instruction set the CPU has: every parameter and every episode's
// figures the same bits as on SSE2.
struct RunOutcome {
  std::vector<float> params;
  std::vector<double> rewards;
  std::vector<int64_t> steps;
};

template <typename Trainer, typename Config>
RunOutcome Train(const Config& config, int episodes, Isa isa,
                 const std::function<const Mlp<float>&(Trainer&)>& network) {
  EXPECT_TRUE(SetActiveIsa(isa));
  Trainer trainer(config, 7);
  RunOutcome out;
  for (int e = 0; e < episodes; ++e) {
    const EpisodeResult r = trainer.TrainEpisode();
    out.rewards.push_back(r.total_reward);
    out.steps.push_back(r.steps);
  }
  const Mlp<float>& net = network(trainer);
  out.params.assign(net.params().data(), net.params().data() + net.num_params());
  return out;
}

template <typename Trainer, typename Config>
void ExpectSameRunsOnEveryIsa(const Config& config, int episodes,
                              const std::function<const Mlp<float>&(Trainer&)>& network) {
  const Isa before = ActiveIsa();
  const RunOutcome base = Train<Trainer>(config, episodes, Isa::kSse2, network);
  int others = 0;
  for (Isa isa : {Isa::kAvx2, Isa::kAvx512}) {
    if (!CpuSupports(isa)) continue;
    ++others;
    const RunOutcome run = Train<Trainer>(config, episodes, isa, network);
    EXPECT_EQ(run.rewards, base.rewards) << IsaName(isa);
    EXPECT_EQ(run.steps, base.steps) << IsaName(isa);
    ASSERT_EQ(run.params.size(), base.params.size());
    EXPECT_EQ(std::memcmp(run.params.data(), base.params.data(), run.params.size() * sizeof(float)),
              0)
        << IsaName(isa);
  }
  SetActiveIsa(before);
  if (others == 0) GTEST_SKIP() << "only SSE2 on this CPU: the 16-lane tests above still ran";
}

TEST(KernelIsaTest, DqnTrainsTheSameBitsOnEveryInstructionSet) {
  DqnConfig c;
  c.batch_size = 37;  // odd: the products' tails
  c.replay_size = 500;
  ExpectSameRunsOnEveryIsa<Dqn>(c, 4, [](Dqn& d) -> const Mlp<float>& { return d.network(); });
}

TEST(KernelIsaTest, A2cTrainsTheSameBitsOnEveryInstructionSet) {
  A2cConfig c;
  c.max_steps = 400;
  ExpectSameRunsOnEveryIsa<A2c>(c, 3, [](A2c& a) -> const Mlp<float>& { return a.critic(); });
}

}  // namespace
}  // namespace mcsweep::kernels
