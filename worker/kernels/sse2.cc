// The kernels built for SSE2 (16-byte registers); see gemm_impl.h.
#include "worker/kernels/entries.h"

#define MCSWEEP_KERNEL_BYTES 16
#define MCSWEEP_KERNEL_DOUBLE
namespace mcsweep::kernels::sse2 {
#include "worker/kernels/gemm_impl.h"
}  // namespace mcsweep::kernels::sse2
