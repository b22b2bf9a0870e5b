// ReplayBuffer: DQN's experience memory, a fixed-capacity ring of transitions (s, a, r, s', done)
// that overwrites the oldest first, with uniform sampling (with replacement) into batch matrices
// laid out for Mlp (one transition per column).
//
// Storage is allocated once, at construction; Add() and Sample() never allocate. One thread.
#ifndef MCSWEEP_WORKER_REPLAY_BUFFER_H_
#define MCSWEEP_WORKER_REPLAY_BUFFER_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/checkpoint.h"
#include "common/rng.h"

namespace mcsweep {

class ReplayBuffer {
 public:
  using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;

  ReplayBuffer(int64_t capacity, int state_dim);

  // Stores a transition, overwriting the oldest once full.
  void Add(const float* state, int action, float reward, const float* next_state, bool done);

  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  // The slot the next Add() writes.
  int64_t next_slot() const { return next_; }

  // Fills `states` and `next_states` (state_dim x batch, pre-sized by the caller) and the
  // per-transition arrays with `batch` transitions drawn uniformly from the stored ones.
  // Precondition: size() > 0. `indices` receives the slots drawn (for tests).
  void Sample(int batch, Rng& rng, Matrix* states, Matrix* next_states, int* actions,
              float* rewards, float* dones, int64_t* indices = nullptr) const;

  // Slot `i`'s stored values (for tests).
  float state(int64_t i, int d) const { return states_(d, i); }
  int action(int64_t i) const { return actions_[i]; }
  float reward(int64_t i) const { return rewards_[i]; }

  // The stored transitions (slots [0, size()) always hold them) and the ring's position.
  void Save(CheckpointWriter& w) const;
  bool Load(CheckpointReader& r);

 private:
  int64_t capacity_;
  int state_dim_;
  int64_t size_ = 0;
  int64_t next_ = 0;
  Matrix states_, next_states_;
  std::vector<int> actions_;
  std::vector<float> rewards_, dones_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_REPLAY_BUFFER_H_
