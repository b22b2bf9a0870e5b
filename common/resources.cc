#include "common/resources.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <optional>

#include "common/params.h"
#include "common/text.h"

namespace mcsweep {

bool FitsIn(const Resources& demand, const Resources& free) {
  return demand.cpus <= free.cpus && demand.gpus <= free.gpus &&
         (free.memory_mib < 0 || demand.memory_mib <= free.memory_mib);
}

Resources Less(const Resources& free, const Resources& demand) {
  return {free.cpus - demand.cpus, free.gpus - demand.gpus,
          free.memory_mib < 0 ? free.memory_mib : free.memory_mib - demand.memory_mib};
}

std::string ResourcesText(const Resources& r) {
  std::string out = Plural(r.cpus, "CPU");
  if (r.gpus > 0) out += ", " + Plural(r.gpus, "GPU");
  if (r.memory_mib > 0) out += fmt::format(", {} MiB", r.memory_mib);
  if (r.memory_mib < 0) out += ", no memory bound";
  return out;
}

std::string IdList(const std::vector<int>& ids) { return fmt::format("{}", fmt::join(ids, ",")); }

std::string HeldText(const std::vector<int>& cpu_ids, const std::vector<int>& gpu_ids) {
  std::string out;
  if (!cpu_ids.empty()) out = (cpu_ids.size() == 1 ? "core " : "cores ") + IdList(cpu_ids);
  if (!gpu_ids.empty()) {
    out += (out.empty() ? "" : ", ") + std::string(gpu_ids.size() == 1 ? "GPU " : "GPUs ") +
           IdList(gpu_ids);
  }
  return out;
}

namespace {

StatusOr<int64_t> Amount(const ResourceAmount& a, const std::string& params_json, const char* key,
                         int64_t lo, int64_t hi) {
  int64_t v = a.value;
  if (!a.param.empty()) {
    const std::optional<int64_t> given = ParseInt(ParamText(params_json, a.param));
    if (!given) {
      return Status::InvalidArgument(
          fmt::format("resources.{}: the job has no integer {}", key, a.param));
    }
    v = *given;
  }
  if (v < lo || v > hi) {
    return Status::InvalidArgument(
        fmt::format("resources.{}: {}{} is out of [{}, {}]", key, v,
                    a.param.empty() ? std::string() : " (its " + a.param + ")", lo, hi));
  }
  return v;
}

}  // namespace

StatusOr<Resources> JobResources(const ResourcesSpec& spec, const std::string& params_json) {
  Resources out;
  auto cpus = Amount(spec.cpus, params_json, "cpus", 1, kMaxJobCpus);
  if (!cpus.ok()) return cpus.status();
  auto gpus = Amount(spec.gpus, params_json, "gpus", 0, kMaxJobGpus);
  if (!gpus.ok()) return gpus.status();
  auto memory = Amount(spec.memory_mib, params_json, "memory_mib", 0, kMaxJobMemoryMib);
  if (!memory.ok()) return memory.status();
  out.cpus = *cpus;
  out.gpus = *gpus;
  out.memory_mib = *memory;
  return out;
}

}  // namespace mcsweep
