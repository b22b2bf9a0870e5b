// The algorithm the coordinator tests submit sweeps of: a small stand-in for Q-learning's
// declarations (the coordinator knows algorithms only by their parameters).
#ifndef MCSWEEP_TESTS_COORDINATOR_TEST_ALGORITHMS_H_
#define MCSWEEP_TESTS_COORDINATOR_TEST_ALGORITHMS_H_

#include "common/sweep_spec.h"

namespace mcsweep::test {

inline AlgorithmParams TestAlgorithms() {
  ParamSpec alpha = DoubleParam("alpha", 0.5, Interval::OpenClosed(0, 1), "");
  alpha.can_change = true;  // as Q-learning's: a PBT sweep may mutate it
  return {
      {"qlearning",
       {alpha, IntParam("episodes", 50, 1, 1000, ""), IntParam("max_steps", 100, 1, 1000, "")}}};
}

}  // namespace mcsweep::test

#endif  // MCSWEEP_TESTS_COORDINATOR_TEST_ALGORITHMS_H_
