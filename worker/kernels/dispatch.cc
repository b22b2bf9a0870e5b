// Picks the instruction set the products run on and forwards to its translation unit.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "worker/kernels/entries.h"
#include "worker/kernels/kernels.h"

namespace mcsweep::kernels {
namespace {

Isa FromEnvironment() {
  const char* named = std::getenv("MCSWEEP_KERNELS");
  if (named == nullptr || *named == '\0') return BestIsa();
  for (Isa isa : {Isa::kSse2, Isa::kAvx2, Isa::kAvx512}) {
    if (IsaName(isa) != named) continue;
    if (CpuSupports(isa)) return isa;
    std::fprintf(stderr, "mcsweep: MCSWEEP_KERNELS=%.32s: this CPU has no %.32s; using %s\n", named,
                 named, std::string(IsaName(BestIsa())).c_str());
    return BestIsa();
  }
  std::fprintf(stderr, "mcsweep: MCSWEEP_KERNELS=%.32s: expected sse2, avx2 or avx512; using %s\n",
               named, std::string(IsaName(BestIsa())).c_str());
  return BestIsa();
}

std::atomic<Isa>& Active() {
  static std::atomic<Isa> active{FromEnvironment()};
  return active;
}

}  // namespace

std::string_view IsaName(Isa isa) {
  switch (isa) {
    case Isa::kSse2:
      return "sse2";
    case Isa::kAvx2:
      return "avx2";
    case Isa::kAvx512:
      return "avx512";
  }
  return "?";
}

bool CpuSupports(Isa isa) {
  // Read once: every product's dispatch asks.
  static const bool avx2 = [] {
    __builtin_cpu_init();  // needed if this runs before libgcc's own constructor
    return __builtin_cpu_supports("avx2") != 0;
  }();
  static const bool avx512 = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") != 0;
  }();
  switch (isa) {
    case Isa::kSse2:
      return true;  // every x86-64 CPU
    case Isa::kAvx2:
      return avx2;
    case Isa::kAvx512:
      return avx512;
  }
  return false;
}

Isa BestIsa() {
  static const Isa best = CpuSupports(Isa::kAvx512) ? Isa::kAvx512
                          : CpuSupports(Isa::kAvx2) ? Isa::kAvx2
                                                    : Isa::kSse2;
  return best;
}

Isa ActiveIsa() { return Active().load(std::memory_order_relaxed); }

bool SetActiveIsa(Isa isa) {
  if (!CpuSupports(isa)) return false;
  Active().store(isa, std::memory_order_relaxed);
  return true;
}

template <typename T>
void Gemm(const GemmArgs<T>& g, Isa isa) {
  switch (CpuSupports(isa) ? isa : Isa::kSse2) {
    case Isa::kAvx512:
      return avx512::Gemm(g);
    case Isa::kAvx2:
      return avx2::Gemm(g);
    case Isa::kSse2:
      return sse2::Gemm(g);
  }
}

template <typename T>
void GemvT(const GemvTArgs<T>& g, Isa isa) {
  switch (CpuSupports(isa) ? isa : Isa::kSse2) {
    case Isa::kAvx512:
      return avx512::GemvT(g);
    case Isa::kAvx2:
      return avx2::GemvT(g);
    case Isa::kSse2:
      return sse2::GemvT(g);
  }
}

float MulAddPeak(Isa isa, long iterations, float x, float y) {
  switch (CpuSupports(isa) ? isa : Isa::kSse2) {
    case Isa::kAvx512:
      return avx512::MulAddPeak(iterations, x, y);
    case Isa::kAvx2:
      return avx2::MulAddPeak(iterations, x, y);
    case Isa::kSse2:
      return sse2::MulAddPeak(iterations, x, y);
  }
  return 0;
}

template void Gemm<float>(const GemmArgs<float>&, Isa);
template void GemvT<float>(const GemvTArgs<float>&, Isa);
// Doubles, which only the tests' gradient checks use, have the SSE2 unit alone.
template <>
void Gemm<double>(const GemmArgs<double>& g, Isa) {
  sse2::Gemm(g);
}
template <>
void GemvT<double>(const GemvTArgs<double>& g, Isa) {
  sse2::GemvT(g);
}

}  // namespace mcsweep::kernels
