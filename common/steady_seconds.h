// Seconds since an arbitrary start on a monotonic clock (std::chrono::steady_clock): what every
// timeout, cadence and deadline here is measured on. Safe from any thread.
#ifndef MCSWEEP_COMMON_STEADY_SECONDS_H_
#define MCSWEEP_COMMON_STEADY_SECONDS_H_

#include <chrono>

namespace mcsweep {

inline double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_STEADY_SECONDS_H_
