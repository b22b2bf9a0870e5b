// A sweep's identity: what makes two sweep files the same sweep, so that submitting one again
// resumes the stored sweep instead of running it twice. Pure; safe from any thread.
#ifndef MCSWEEP_COMMON_SWEEP_IDENTITY_H_
#define MCSWEEP_COMMON_SWEEP_IDENTITY_H_

#include <string>

#include "common/sweep_spec.h"

namespace mcsweep {

// A sweep's identity: its meaning in a canonical text, the same for two files that differ only
// in comments, layout, the order of keys in a mapping or how a number is written (0.10, 1e-1),
// and different whenever a job, a seed, the search or the scheduler would differ. The order of
// grid axes and of distributions is kept: it decides the jobs' order and the draws.
std::string CanonicalSpec(const SweepSpec& spec);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_SWEEP_IDENTITY_H_
