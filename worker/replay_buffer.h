// ReplayBuffer: DQN's experience memory, a fixed-capacity ring of transitions (s, a, r, s', done)
// that overwrites the oldest first, with uniform sampling (with replacement) into batch matrices
// laid out for Mlp (one transition per column).
//
// Storage is allocated once, at construction; Add() and Sample() never allocate. One thread.
// Each transition is one record of floats (s, s', action, reward, done, padded to a multiple of 8
// floats: 32 bytes for Mountain Car), so a sample costs one cache miss, not one per field.
#ifndef MCSWEEP_WORKER_REPLAY_BUFFER_H_
#define MCSWEEP_WORKER_REPLAY_BUFFER_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/rng.h"
#include "worker/checkpoint.h"

namespace mcsweep {

class ReplayBuffer {
 public:
  using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;

  // Actions are 0 to num_actions - 1 (what Load() accepts from a checkpoint).
  ReplayBuffer(int64_t capacity, int state_dim, int num_actions = 1 << 24);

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
  float state(int64_t i, int d) const { return record(i)[d]; }
  int action(int64_t i) const { return static_cast<int>(record(i)[ActionField()]); }
  float reward(int64_t i) const { return record(i)[ActionField() + 1]; }

  // The stored transitions (slots [0, size()) always hold them) and the ring's position. Load
  // fails, changing nothing, on a checkpoint of another shape or with an action out of range.
  void Save(CheckpointWriter& w) const;
  bool Load(CheckpointReader& r);

 private:
  // A record's fields: [0, d) s, [d, 2d) s', then the action (exact as a float), reward, done:
  // where the action sits, the reward and done after it.
  int ActionField() const { return 2 * state_dim_; }
  void Write(int64_t slot, const float* state, int action, float reward, const float* next_state,
             float done);
  float* record(int64_t i) { return records_.data() + i * stride_; }
  const float* record(int64_t i) const { return records_.data() + i * stride_; }

  int64_t capacity_;
  int state_dim_;
  int num_actions_;
  int64_t stride_;
  int64_t size_ = 0;
  int64_t next_ = 0;
  std::vector<float> records_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_REPLAY_BUFFER_H_
