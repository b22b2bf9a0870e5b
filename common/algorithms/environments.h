// What the query side knows of the environments without running them: each one's name, its
// action count, Gymnasium's time limit, and the range of an episode's reward. The environments
// themselves, step for step, are worker/mountain_car.h's, which take these constants from here.
#ifndef MCSWEEP_COMMON_ALGORITHMS_ENVIRONMENTS_H_
#define MCSWEEP_COMMON_ALGORITHMS_ENVIRONMENTS_H_

#include <cmath>
#include <string_view>

namespace mcsweep {

struct EnvironmentSpec {
  std::string_view name;
  int actions = 0;         // discrete actions; 0 for one continuous action
  int gym_time_limit = 0;  // Gymnasium's steps before an episode is truncated
  // Every step costs exactly 1 (MountainCar-v0): an episode's reward is minus its steps.
  bool reward_is_minus_steps = false;
  // The most an episode can earn (MountainCarContinuous-v0: the goal's bonus); inf: unbounded.
  double max_reward = INFINITY;
};

inline constexpr EnvironmentSpec kMountainCarSpec{"MountainCar-v0", 3, 200, true, -1.0};
inline constexpr EnvironmentSpec kMountainCarContinuousSpec{"MountainCarContinuous-v0", 0, 999,
                                                            false, 100.0};

// The environment named `name`; nullptr for one we do not know (a user's program's).
inline const EnvironmentSpec* FindEnvironment(std::string_view name) {
  for (const EnvironmentSpec* e : {&kMountainCarSpec, &kMountainCarContinuousSpec}) {
    if (e->name == name) return e;
  }
  return nullptr;
}

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_ALGORITHMS_ENVIRONMENTS_H_
