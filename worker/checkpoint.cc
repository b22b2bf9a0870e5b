#include "worker/checkpoint.h"

namespace mcsweep {
namespace {

constexpr std::string_view kMagic = "MCSWCKP1";

uint64_t Fnv1a(std::string_view bytes) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

template <typename T>
void AppendValue(std::string* out, T v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <typename T>
bool Read(std::string_view* in, T* v) {
  if (in->size() < sizeof(T)) return false;
  std::memcpy(v, in->data(), sizeof(T));
  in->remove_prefix(sizeof(T));
  return true;
}

}  // namespace

std::string CheckpointWriter::Finish(std::string_view kind) const {
  std::string out(kMagic);
  AppendValue<uint32_t>(&out, kCheckpointVersion);
  AppendValue<uint32_t>(&out, static_cast<uint32_t>(kind.size()));
  out.append(kind);
  AppendValue<uint64_t>(&out, payload_.size());
  out += payload_;
  AppendValue<uint64_t>(&out, Fnv1a(out));
  return out;
}

StatusOr<CheckpointReader> CheckpointReader::Open(std::string_view blob, std::string_view kind) {
  auto bad = [](const std::string& why) { return Status::InvalidArgument("checkpoint: " + why); };
  if (blob.size() < kMagic.size() + 8 || blob.substr(0, kMagic.size()) != kMagic) {
    return bad("not a checkpoint (no magic)");
  }
  const std::string_view body = blob.substr(0, blob.size() - 8);
  uint64_t checksum = 0;
  std::memcpy(&checksum, blob.data() + body.size(), 8);
  if (checksum != Fnv1a(body)) return bad("checksum mismatch (corrupt or truncated)");
  std::string_view in = body.substr(kMagic.size());
  uint32_t version = 0, kind_size = 0;
  if (!Read(&in, &version) || version != kCheckpointVersion) {
    return bad("format version " + std::to_string(version) + ", expected " +
               std::to_string(kCheckpointVersion));
  }
  if (!Read(&in, &kind_size) || kind_size > in.size() || in.substr(0, kind_size) != kind) {
    return bad("not a " + std::string(kind) + " checkpoint");
  }
  in.remove_prefix(kind_size);
  uint64_t length = 0;
  if (!Read(&in, &length) || length != in.size()) return bad("payload length mismatch");
  return CheckpointReader(in);
}

}  // namespace mcsweep
