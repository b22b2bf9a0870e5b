// What one job of an algorithm will hold in memory, estimated from its parameters before
// anything is allocated, and the limit a sweep's jobs are held to at validation.
#ifndef MCSWEEP_COMMON_ALGORITHMS_JOB_COST_H_
#define MCSWEEP_COMMON_ALGORITHMS_JOB_COST_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

namespace mcsweep {

// A job's estimate, and the parameter that costs most (for messages).
struct JobCost {
  int64_t bytes = 0;
  std::string what;  // "hidden [4096 x 64]: 1.1e9 weights"
};

// Weights and biases of a dense network through layers of `sizes` (inputs first).
inline int64_t DenseParameters(const std::vector<int64_t>& sizes) {
  int64_t n = 0;
  for (size_t i = 1; i < sizes.size(); ++i) n += (sizes[i - 1] + 1) * sizes[i];
  return n;
}

// Layer sizes for messages: "24, 48", or "4096 x 64" for many equal layers.
std::string LayersText(const std::vector<int64_t>& sizes);

// The most one job may need; a sweep asking for more is refused at validation.
inline constexpr int64_t kMaxJobBytes = int64_t{4} << 30;  // 4 GiB

// "1.5 GiB", "12.0 MiB", "800 B".
std::string FormatBytes(int64_t bytes);

// InvalidArgument naming `cost.what` when `cost` is more than `limit` bytes.
Status CheckJobCost(const JobCost& cost, int64_t limit, const std::string& limit_name);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_ALGORITHMS_JOB_COST_H_
