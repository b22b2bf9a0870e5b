// Checkpoints: a trainer's whole state as bytes, to resume from bit for bit in another process.
//
// Format (version 1): the magic "MCSWCKP1", a u32 format version, the kind (a u32 length and the
// trainer's name), a u64 payload length, the payload, and a 64-bit FNV-1a checksum of all that
// comes before it. Numbers are stored as their bytes, little-endian (the x86-64 machines mcsweep
// runs on; a static_assert keeps it so). A reader checks the magic, version, kind, length and
// checksum before handing out a byte, and bounds every read, so a truncated, corrupt or foreign
// checkpoint is refused, never half used. Plain values; one thread each.
#ifndef MCSWEEP_WORKER_CHECKPOINT_H_
#define MCSWEEP_WORKER_CHECKPOINT_H_

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "common/rng.h"
#include "common/status.h"

namespace mcsweep {

static_assert(std::endian::native == std::endian::little, "checkpoints are little-endian");

inline constexpr uint32_t kCheckpointVersion = 1;

class CheckpointWriter {
 public:
  template <typename T>
  void Put(T value) {
    static_assert(std::is_arithmetic_v<T>);
    Append(&value, sizeof(T));
  }
  // A count, then `n` values.
  template <typename T>
  void PutArray(const T* data, size_t n) {
    static_assert(std::is_arithmetic_v<T>);
    Put<uint64_t>(n);
    Append(data, n * sizeof(T));
  }
  template <typename T>
  void PutVector(const std::vector<T>& v) {
    PutArray(v.data(), v.size());
  }
  // The checkpoint: header, payload, checksum.
  std::string Finish(std::string_view kind) const;

 private:
  void Append(const void* data, size_t n) { payload_.append(static_cast<const char*>(data), n); }
  std::string payload_;
};

class CheckpointReader {
 public:
  // Checks `blob` is a whole, intact checkpoint of `kind`; InvalidArgument saying what is wrong
  // otherwise. The reader refers to `blob`, which must outlive it.
  static StatusOr<CheckpointReader> Open(std::string_view blob, std::string_view kind);

  template <typename T>
  bool Get(T* value) {
    static_assert(std::is_arithmetic_v<T>);
    return Take(value, sizeof(T));
  }
  // Exactly `n` values (the count stored must be `n`).
  template <typename T>
  bool GetArray(T* data, size_t n) {
    uint64_t count = 0;
    return Get(&count) && count == n && Take(data, n * sizeof(T));
  }
  // At most `max` values, however many were stored.
  template <typename T>
  bool GetVector(std::vector<T>* v, size_t max) {
    uint64_t count = 0;
    if (!Get(&count) || count > max || count * sizeof(T) > rest_.size()) return false;
    v->resize(static_cast<size_t>(count));
    return Take(v->data(), v->size() * sizeof(T));
  }
  // Everything was read.
  bool AtEnd() const { return rest_.empty(); }
  // The bytes not read yet: what any size a payload claims must fit in.
  size_t left() const { return rest_.size(); }

 private:
  explicit CheckpointReader(std::string_view payload) : rest_(payload) {}
  bool Take(void* out, size_t n) {
    if (n > rest_.size()) return false;
    if (n > 0) std::memcpy(out, rest_.data(), n);
    rest_.remove_prefix(n);
    return true;
  }
  std::string_view rest_;
};

// A generator's whole state (common/rng.h) into and out of a checkpoint.
inline void SaveRng(CheckpointWriter& w, const Rng& rng) {
  const Rng::State state = rng.state();
  w.PutArray(state.words.data(), state.words.size());
  w.Put(state.spare);
  w.Put<uint8_t>(state.has_spare ? 1 : 0);
}
inline bool LoadRng(CheckpointReader& r, Rng* rng) {
  Rng::State state;
  uint8_t spare = 0;
  if (!r.GetArray(state.words.data(), state.words.size()) || !r.Get(&state.spare) ||
      !r.Get(&spare) || spare > 1) {
    return false;
  }
  state.has_spare = spare == 1;
  rng->set_state(state);
  return true;
}

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_CHECKPOINT_H_
