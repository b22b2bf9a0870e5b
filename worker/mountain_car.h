// The two Mountain Car environments, step for step as Gymnasium defines them.
//
// MountainCar (MountainCar-v0): three discrete actions, state kept in double.
// MountainCarContinuous (MountainCarContinuous-v0): one real action; the state is rounded to
// float32 after every step, as Gymnasium stores it (the reset state is not rounded: Gymnasium's
// reset builds a float64 array). The update order, the clips, the left-wall rule, termination
// and rewards are those of ../shared/SPEC.md; the time limit is the caller's (Step() never
// truncates), so trainers can use the paper's 25,000 or 1,000 steps or Gymnasium's 200 / 999.
//
// An environment is a small value with no internal randomness except Reset(), which draws from
// the Rng it is given. One instance per thread.
#ifndef MCSWEEP_WORKER_MOUNTAIN_CAR_H_
#define MCSWEEP_WORKER_MOUNTAIN_CAR_H_

#include <cmath>
#include <string_view>

#include "common/algorithms/environments.h"
#include "common/rng.h"

namespace mcsweep {

struct CarState {
  double position = 0.0;
  double velocity = 0.0;
};

struct StepResult {
  double reward = 0.0;
  bool terminated = false;
};

// Bounds and constants shared by both variants (Gymnasium's names).
struct MountainCarBounds {
  static constexpr double kMinPosition = -1.2;
  static constexpr double kMaxPosition = 0.6;
  static constexpr double kMaxSpeed = 0.07;
  static constexpr double kGravity = 0.0025;
  static constexpr double kResetLow = -0.6;
  static constexpr double kResetHigh = -0.4;
};

// Position and velocity mapped onto [-1, 1] from their known bounds: the velocity's range is 26
// times narrower than the position's, which unscaled inputs leave a network to learn.
// (The centre -0.3 and half-width 0.9 written out: computed from the bounds, 0.6 + 1.2 rounds to
// 1.7999999999999998 and every scaled input would move in its last bit.)
inline constexpr double kScaledPositionOffset = 0.3;
inline constexpr double kScaledPositionDivisor = 0.9;
inline double ScaledPosition(double position) {
  return (position + kScaledPositionOffset) / kScaledPositionDivisor;
}
inline double ScaledVelocity(double velocity) { return velocity / MountainCarBounds::kMaxSpeed; }

// Applies the clips and the left-wall rule shared by both variants, in Gymnasium's order.
inline void IntegrateCar(CarState& s, double acceleration) {
  double velocity = s.velocity + acceleration;
  if (velocity > MountainCarBounds::kMaxSpeed) velocity = MountainCarBounds::kMaxSpeed;
  if (velocity < -MountainCarBounds::kMaxSpeed) velocity = -MountainCarBounds::kMaxSpeed;
  double position = s.position + velocity;
  if (position > MountainCarBounds::kMaxPosition) position = MountainCarBounds::kMaxPosition;
  if (position < MountainCarBounds::kMinPosition) position = MountainCarBounds::kMinPosition;
  if (position == MountainCarBounds::kMinPosition && velocity < 0) velocity = 0;
  s.position = position;
  s.velocity = velocity;
}

class MountainCar {
 public:
  static constexpr std::string_view kName = kMountainCarSpec.name;
  static constexpr int kNumActions = kMountainCarSpec.actions;
  static constexpr double kForce = 0.001;
  static constexpr double kGoalPosition = 0.5;
  static constexpr double kGoalVelocity = 0.0;
  static constexpr int kGymTimeLimit = kMountainCarSpec.gym_time_limit;

  // Position uniform in [-0.6, -0.4), velocity 0.
  void Reset(Rng& rng) {
    state_.position = rng.Uniform(MountainCarBounds::kResetLow, MountainCarBounds::kResetHigh);
    state_.velocity = 0.0;
  }
  void set_state(CarState s) { state_ = s; }
  const CarState& state() const { return state_; }

  // Precondition: 0 <= action < 3.
  StepResult Step(int action) {
    IntegrateCar(state_, (action - 1) * kForce +
                             std::cos(3 * state_.position) * (-MountainCarBounds::kGravity));
    return {-1.0, state_.position >= kGoalPosition && state_.velocity >= kGoalVelocity};
  }

 private:
  CarState state_;
};

class MountainCarContinuous {
 public:
  static constexpr std::string_view kName = kMountainCarContinuousSpec.name;
  static constexpr double kPower = 0.0015;
  static constexpr double kMinAction = -1.0;
  static constexpr double kMaxAction = 1.0;
  static constexpr double kGoalPosition = 0.45;
  static constexpr double kGoalVelocity = 0.0;
  static constexpr double kGoalReward = kMountainCarContinuousSpec.max_reward;
  static constexpr int kGymTimeLimit = kMountainCarContinuousSpec.gym_time_limit;

  void Reset(Rng& rng) {
    state_.position = rng.Uniform(MountainCarBounds::kResetLow, MountainCarBounds::kResetHigh);
    state_.velocity = 0.0;
  }
  void set_state(CarState s) { state_ = s; }
  const CarState& state() const { return state_; }

  // Any finite action: the force is clipped to [-1, 1], the energy penalty uses `action` itself.
  StepResult Step(double action) {
    const double force = std::fmin(std::fmax(action, kMinAction), kMaxAction);
    IntegrateCar(state_, force * kPower - MountainCarBounds::kGravity * std::cos(3 * state_.position));
    const bool terminated = state_.position >= kGoalPosition && state_.velocity >= kGoalVelocity;
    const double reward = (terminated ? kGoalReward : 0.0) - action * action * 0.1;
    state_.position = static_cast<float>(state_.position);
    state_.velocity = static_cast<float>(state_.velocity);
    return {reward, terminated};
  }

 private:
  CarState state_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_MOUNTAIN_CAR_H_
