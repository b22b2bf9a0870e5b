#include "worker/replay_buffer.h"

#include <algorithm>

namespace mcsweep {

ReplayBuffer::ReplayBuffer(int64_t capacity, int state_dim, int num_actions)
    : capacity_(capacity),
      state_dim_(state_dim),
      num_actions_(std::min(num_actions, 1 << 24)),  // each exact as a float
      stride_((2 * int64_t{state_dim} + 3 + 7) / 8 * 8),
      records_(static_cast<size_t>(capacity * stride_)) {}

void ReplayBuffer::Write(int64_t slot, const float* state, int action, float reward,
                         const float* next_state, float done) {
  float* r = record(slot);
  for (int d = 0; d < state_dim_; ++d) {
    r[d] = state[d];
    r[state_dim_ + d] = next_state[d];
  }
  r[ActionField()] = static_cast<float>(action);
  r[ActionField() + 1] = reward;
  r[ActionField() + 2] = done;
}

void ReplayBuffer::Add(const float* state, int action, float reward, const float* next_state,
                       bool done) {
  Write(next_, state, action, reward, next_state, done ? 1.0f : 0.0f);
  next_ = next_ + 1 == capacity_ ? 0 : next_ + 1;
  if (size_ < capacity_) ++size_;
}

void ReplayBuffer::Sample(int batch, Rng& rng, Matrix* states, Matrix* next_states, int* actions,
                          float* rewards, float* dones, int64_t* indices) const {
  const int d = state_dim_;
  float* s = states->data();
  float* s2 = next_states->data();
  const int64_t s_ld = states->rows(), s2_ld = next_states->rows();
  // The slots first, each record's cache line requested as it is drawn, then the copies: the
  // misses overlap instead of each waiting behind the next draw.
  constexpr int kChunk = 64;
  int64_t slots[kChunk];
  for (int b0 = 0; b0 < batch; b0 += kChunk) {
    const int chunk = std::min(kChunk, batch - b0);
    for (int c = 0; c < chunk; ++c) {
      slots[c] = static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(size_)));
      __builtin_prefetch(record(slots[c]));
    }
    for (int c = 0; c < chunk; ++c) {
      const int b = b0 + c;
      const int64_t i = slots[c];
      if (indices != nullptr) indices[b] = i;
      const float* r = record(i);
      for (int k = 0; k < d; ++k) {
        s[b * s_ld + k] = r[k];
        s2[b * s2_ld + k] = r[d + k];
      }
      actions[b] = static_cast<int>(r[ActionField()]);
      rewards[b] = r[ActionField() + 1];
      dones[b] = r[ActionField() + 2];
    }
  }
}

// The checkpoint holds the fields as arrays (states, next states, actions, rewards, dones), as
// before the records were interleaved.
void ReplayBuffer::Save(CheckpointWriter& w) const {
  w.Put(size_);
  w.Put(next_);
  const size_t n = static_cast<size_t>(size_);
  const int d = state_dim_;
  std::vector<float> states(n * d), next_states(n * d), rewards(n), dones(n);
  std::vector<int> actions(n);
  for (size_t i = 0; i < n; ++i) {
    const float* r = record(static_cast<int64_t>(i));
    for (int k = 0; k < d; ++k) {
      states[i * d + k] = r[k];
      next_states[i * d + k] = r[d + k];
    }
    actions[i] = static_cast<int>(r[ActionField()]);
    rewards[i] = r[ActionField() + 1];
    dones[i] = r[ActionField() + 2];
  }
  w.PutArray(states.data(), states.size());
  w.PutArray(next_states.data(), next_states.size());
  w.PutArray(actions.data(), n);
  w.PutArray(rewards.data(), n);
  w.PutArray(dones.data(), n);
}

bool ReplayBuffer::Load(CheckpointReader& r) {
  int64_t size = 0, next = 0;
  if (!r.Get(&size) || !r.Get(&next) || size < 0 || size > capacity_ || next < 0 ||
      next >= std::max<int64_t>(capacity_, 1) || (size < capacity_ && next != size)) {
    return false;
  }
  const size_t n = static_cast<size_t>(size);
  const int d = state_dim_;
  std::vector<float> states(n * d), next_states(n * d), rewards(n), dones(n);
  std::vector<int> actions(n);
  if (!r.GetArray(states.data(), states.size()) ||
      !r.GetArray(next_states.data(), next_states.size()) || !r.GetArray(actions.data(), n) ||
      !r.GetArray(rewards.data(), n) || !r.GetArray(dones.data(), n)) {
    return false;
  }
  for (int a : actions) {
    if (a < 0 || a >= num_actions_) return false;
  }
  for (size_t i = 0; i < n; ++i) {
    Write(static_cast<int64_t>(i), &states[i * d], actions[i], rewards[i], &next_states[i * d],
          dones[i]);
  }
  size_ = size;
  next_ = next;
  return true;
}

}  // namespace mcsweep
