#include "worker/replay_buffer.h"

namespace mcsweep {

ReplayBuffer::ReplayBuffer(int64_t capacity, int state_dim)
    : capacity_(capacity),
      state_dim_(state_dim),
      states_(state_dim, capacity),
      next_states_(state_dim, capacity),
      actions_(capacity),
      rewards_(capacity),
      dones_(capacity) {}

void ReplayBuffer::Add(const float* state, int action, float reward, const float* next_state,
                       bool done) {
  for (int d = 0; d < state_dim_; ++d) {
    states_(d, next_) = state[d];
    next_states_(d, next_) = next_state[d];
  }
  actions_[next_] = action;
  rewards_[next_] = reward;
  dones_[next_] = done ? 1.0f : 0.0f;
  next_ = next_ + 1 == capacity_ ? 0 : next_ + 1;
  if (size_ < capacity_) ++size_;
}

void ReplayBuffer::Sample(int batch, Rng& rng, Matrix* states, Matrix* next_states, int* actions,
                          float* rewards, float* dones, int64_t* indices) const {
  for (int b = 0; b < batch; ++b) {
    const int64_t i = static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(size_)));
    if (indices != nullptr) indices[b] = i;
    states->col(b) = states_.col(i);
    next_states->col(b) = next_states_.col(i);
    actions[b] = actions_[i];
    rewards[b] = rewards_[i];
    dones[b] = dones_[i];
  }
}

}  // namespace mcsweep
