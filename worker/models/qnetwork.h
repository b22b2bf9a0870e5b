// A Q-network's input and greedy action: what DQN trains by (worker/dqn.h) and what its model
// acts by (LoadDqnModel, worker/model.h).
#ifndef MCSWEEP_WORKER_MODELS_QNETWORK_H_
#define MCSWEEP_WORKER_MODELS_QNETWORK_H_

#include "worker/mountain_car.h"

namespace mcsweep {

// The first index of the largest value (ties to the lowest action, as numpy's argmax).
template <typename Col>
int QArgMax(const Col& q) {
  int best = 0;
  for (int a = 1; a < MountainCar::kNumActions; ++a) {
    if (q(a) > q(best)) best = a;
  }
  return best;
}

// The network's input for `s`: raw, or scaled to [-1, 1].
inline void QNetworkInput(const CarState& s, bool scaled, float out[2]) {
  out[0] = static_cast<float>(scaled ? ScaledPosition(s.position) : s.position);
  out[1] = static_cast<float>(scaled ? ScaledVelocity(s.velocity) : s.velocity);
}

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_MODELS_QNETWORK_H_
