// Matrix products whose every output is summed in one fixed order whatever the CPU's vector
// width, so the SSE2, AVX2 and AVX-512 builds give the same bits.
//
// The rule: Gemm sums each output element's terms in index order (p = 0, 1, ..., k - 1) from +0,
// then adds the bias; vectors hold independent outputs (rows of the result), never parts of one
// sum, and there is no fused multiply-add. A wider register only computes more outputs at once.
// GemvT, for a product with fewer than four right-hand columns, sums each output in sixteen
// interleaved running sums and one fixed tree (below): the same order on every width, since
// sixteen is a multiple of every register's lane count. Which of the two a network uses is
// decided by the shape alone, never by the CPU.
//
// Products of floats run on the widest instruction set the CPU has (ActiveIsa), those of doubles
// (which only the tests' gradient checks use) on SSE2 alone; SetActiveIsa and the
// MCSWEEP_KERNELS environment variable (sse2, avx2 or avx512) pick a narrower one, which must
// give the same numbers: the tests hold every path to the SSE2 one.
#ifndef MCSWEEP_WORKER_KERNELS_KERNELS_H_
#define MCSWEEP_WORKER_KERNELS_KERNELS_H_

#include <cstddef>
#include <string_view>

namespace mcsweep::kernels {

enum class Isa { kSse2, kAvx2, kAvx512 };

std::string_view IsaName(Isa isa);
bool CpuSupports(Isa isa);
// The widest the CPU supports.
Isa BestIsa();
// What the products run on: BestIsa(), or what MCSWEEP_KERNELS names if the CPU supports it.
Isa ActiveIsa();
// Returns false, changing nothing, if the CPU does not support `isa`.
bool SetActiveIsa(Isa isa);

enum class Epilogue {
  kNone,
  kRelu,      // x > 0 ? x : +0
  kReluGrad,  // gate > 0 ? x : +0                  (ReLU's derivative, times x)
  kEluGrad,   // gate > 0 ? x : x * (gate + 1)      (ELU's: e^z = a + 1 below zero)
};

// C = A * B (+ bias): for i < m, j < n,
//   c[i + j * ldc] = (s + a[i] * b[j] + a[i + lda] * b[j + b_p] + ... + a[i + (k-1) lda] ...)
//                    + bias[i]
// added left to right, with s = +0 (or, `accumulate`, the value c held) and no bias when `bias`
// is null: the terms a[i + p * lda] * b[p * b_p + j * b_j] in the order of p.
// A is read along its columns (contiguous in i); B element by element through its two strides,
// so either layout of B (or of a transposed operand) is read in place.
template <typename T>
struct GemmArgs {
  int m = 0, n = 0, k = 0;
  const T* a = nullptr;
  std::ptrdiff_t lda = 0;
  const T* b = nullptr;
  std::ptrdiff_t b_p = 0, b_j = 0;
  T* c = nullptr;
  std::ptrdiff_t ldc = 0;
  const T* bias = nullptr;
  bool accumulate = false;
  // Applied to each finished output x, elementwise (exact, so it changes no order):
  Epilogue epilogue = Epilogue::kNone;
  // kReluGrad and kEluGrad: the activation a = f(z) the gradient flows back through, laid out
  // like C (a[i + j * ldc]).
  const T* gate = nullptr;
};

// y[j * incy] = sum over i < m of a[i + j * lda] * x[i], for j < n. Order: running sums
// s[l] = a[l] x[l] + a[l + 16] x[l + 16] + ... for l < 16 over the first 16 * (m / 16) terms;
// then, for w = 8, 4, 2, 1: s[l] = s[l] + s[l + w] for l < w; then the remaining terms added to
// s[0] in order.
template <typename T>
struct GemvTArgs {
  int m = 0, n = 0;
  const T* a = nullptr;
  std::ptrdiff_t lda = 0;
  const T* x = nullptr;
  T* y = nullptr;
  std::ptrdiff_t incy = 1;
};

template <typename T>
void Gemm(const GemmArgs<T>& g, Isa isa = ActiveIsa());
template <typename T>
void GemvT(const GemvTArgs<T>& g, Isa isa = ActiveIsa());
// Doubles: on SSE2 whatever `isa` says.
template <>
void Gemm<double>(const GemmArgs<double>& g, Isa isa);
template <>
void GemvT<double>(const GemvTArgs<double>& g, Isa isa);

// Benchmarks: `iterations` rounds of twelve independent vector multiply-and-adds on `isa`
// (2 x 12 x lanes FLOPs a round), the most the product loops could reach. Returns a value that
// depends on every round.
float MulAddPeak(Isa isa, long iterations, float x, float y);
inline int Lanes(Isa isa) { return isa == Isa::kAvx512 ? 16 : isa == Isa::kAvx2 ? 8 : 4; }

// The lanes of the terms GemvT keeps apart.
inline constexpr int kGemvTSplit = 16;

}  // namespace mcsweep::kernels

#endif  // MCSWEEP_WORKER_KERNELS_KERNELS_H_
