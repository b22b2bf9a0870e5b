// The per-instruction-set entry points behind kernels.h's dispatch (one translation unit each).
#ifndef MCSWEEP_WORKER_KERNELS_ENTRIES_H_
#define MCSWEEP_WORKER_KERNELS_ENTRIES_H_

#include "worker/kernels/kernels.h"

#define MCSWEEP_KERNEL_ENTRIES           \
  void Gemm(const GemmArgs<float>& g);   \
  void GemvT(const GemvTArgs<float>& g); \
  float MulAddPeak(long iterations, float x, float y);

namespace mcsweep::kernels {
// Doubles (only the tests' gradient checks use them) are built for SSE2 alone.
namespace sse2 {
MCSWEEP_KERNEL_ENTRIES
void Gemm(const GemmArgs<double>& g);
void GemvT(const GemvTArgs<double>& g);
}  // namespace sse2
namespace avx2 {
MCSWEEP_KERNEL_ENTRIES
}
namespace avx512 {
MCSWEEP_KERNEL_ENTRIES
}
}  // namespace mcsweep::kernels

#undef MCSWEEP_KERNEL_ENTRIES

#endif  // MCSWEEP_WORKER_KERNELS_ENTRIES_H_
