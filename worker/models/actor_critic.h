// How an actor's action reaches the environment: what A2C trains with (worker/a2c.h) and what
// its model acts by (LoadA2cModel, worker/model.h).
#ifndef MCSWEEP_WORKER_MODELS_ACTOR_CRITIC_H_
#define MCSWEEP_WORKER_MODELS_ACTOR_CRITIC_H_

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace mcsweep {

// How a policy's action reaches the environment (A2cConfig::clip_actions, tanh_actions).
enum class ApplyAction : uint8_t { kRaw, kClip, kTanh };

inline double Apply(ApplyAction how, double action) {
  if (how == ApplyAction::kTanh) return std::tanh(action);
  return how == ApplyAction::kClip ? std::clamp(action, -1.0, 1.0) : action;
}

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_MODELS_ACTOR_CRITIC_H_
