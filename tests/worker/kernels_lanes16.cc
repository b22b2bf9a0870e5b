// The kernels' code for 64-byte registers (the AVX-512 unit's) compiled without AVX-512: GCC
// splits each 16-lane vector into the instructions this build has, computing the same lanes, so
// the 16-lane loops (their blocks, tails and GemvT's tree) are tested on every CPU. Floats only, as
// in the AVX-512 unit.
#include "worker/kernels/kernels.h"

#define MCSWEEP_KERNEL_BYTES 64
namespace mcsweep::kernels::lanes16 {
#include "worker/kernels/gemm_impl.h"
}  // namespace mcsweep::kernels::lanes16
