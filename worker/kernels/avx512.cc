// The kernels built for AVX512 (64-byte registers); see gemm_impl.h.
#include "worker/kernels/entries.h"

#define MCSWEEP_KERNEL_BYTES 64
namespace mcsweep::kernels::avx512 {
#include "worker/kernels/gemm_impl.h"
}  // namespace mcsweep::kernels::avx512
