// A Q-table's bins over (position, velocity) and its greedy action: what Q-learning trains by
// (worker/qlearning.h) and what its model acts by (LoadQLearningModel, worker/model.h).
#ifndef MCSWEEP_WORKER_MODELS_QTABLE_H_
#define MCSWEEP_WORKER_MODELS_QTABLE_H_

#include <algorithm>

#include "worker/mountain_car.h"

namespace mcsweep {

// The bin of `x` among `bins` from `lo` at `scale` bins a unit, clamped to the grid.
inline int QTableBin(double x, double lo, double scale, int bins) {
  const int b = static_cast<int>((x - lo) * scale);
  return std::clamp(b, 0, bins - 1);
}

// The bins' scales for `bins` per dimension.
inline double QTablePositionScale(int bins) {
  return bins / (MountainCarBounds::kMaxPosition - MountainCarBounds::kMinPosition);
}
inline double QTableVelocityScale(int bins) { return bins / (2 * MountainCarBounds::kMaxSpeed); }

// The first action with the largest value (ties to the lowest, as numpy's argmax).
inline int QTableArgMax(const double* q) {
  int best = 0;
  for (int a = 1; a < MountainCar::kNumActions; ++a) {
    if (q[a] > q[best]) best = a;
  }
  return best;
}

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_MODELS_QTABLE_H_
