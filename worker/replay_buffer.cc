#include "worker/replay_buffer.h"

#include <algorithm>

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
  // Raw copies: an Eigen column assignment per sample cost more than the sample's cache misses.
  const int d = state_dim_;
  float* s = states->data();
  float* s2 = next_states->data();
  const int64_t s_ld = states->rows(), s2_ld = next_states->rows();
  for (int b = 0; b < batch; ++b) {
    const int64_t i = static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(size_)));
    if (indices != nullptr) indices[b] = i;
    for (int k = 0; k < d; ++k) {
      s[b * s_ld + k] = states_.data()[i * d + k];
      s2[b * s2_ld + k] = next_states_.data()[i * d + k];
    }
    actions[b] = actions_[i];
    rewards[b] = rewards_[i];
    dones[b] = dones_[i];
  }
}

void ReplayBuffer::Save(CheckpointWriter& w) const {
  w.Put(size_);
  w.Put(next_);
  const size_t n = static_cast<size_t>(size_);
  w.PutArray(states_.data(), n * static_cast<size_t>(state_dim_));
  w.PutArray(next_states_.data(), n * static_cast<size_t>(state_dim_));
  w.PutArray(actions_.data(), n);
  w.PutArray(rewards_.data(), n);
  w.PutArray(dones_.data(), n);
}

bool ReplayBuffer::Load(CheckpointReader& r) {
  int64_t size = 0, next = 0;
  if (!r.Get(&size) || !r.Get(&next) || size < 0 || size > capacity_ || next < 0 ||
      next >= std::max<int64_t>(capacity_, 1) || (size < capacity_ && next != size)) {
    return false;
  }
  const size_t n = static_cast<size_t>(size);
  if (!r.GetArray(states_.data(), n * static_cast<size_t>(state_dim_)) ||
      !r.GetArray(next_states_.data(), n * static_cast<size_t>(state_dim_)) ||
      !r.GetArray(actions_.data(), n) || !r.GetArray(rewards_.data(), n) ||
      !r.GetArray(dones_.data(), n)) {
    return false;
  }
  size_ = size;
  next_ = next;
  return true;
}

}  // namespace mcsweep
