// The kernels built for AVX2 (32-byte registers); see gemm_impl.h.
#include "worker/kernels/entries.h"

#define MCSWEEP_KERNEL_BYTES 32
namespace mcsweep::kernels::avx2 {
#include "worker/kernels/gemm_impl.h"
}  // namespace mcsweep::kernels::avx2
