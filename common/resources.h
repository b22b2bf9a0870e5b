// What a job holds on its worker while it runs (`resources:` in a sweep file): CPUs (the cores
// it is pinned to), GPUs (the devices it alone sees) and memory; and what a worker offers. The
// coordinator dispatches a job only to a worker with its resources free; the worker gives it
// particular cores and devices. Plain values and pure functions.
#ifndef MCSWEEP_COMMON_RESOURCES_H_
#define MCSWEEP_COMMON_RESOURCES_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

namespace mcsweep {

// Bounds on what a sweep file may ask of one job.
inline constexpr int64_t kMaxJobCpus = 1024;
inline constexpr int64_t kMaxJobGpus = 64;
inline constexpr int64_t kMaxJobMemoryMib = int64_t{1} << 24;  // 16 TiB

// Amounts: a job's demand, or a worker's offer (free or in all). memory_mib < 0 in an offer: the
// worker bounds no memory (any demand fits); 0 in a demand: none asked.
struct Resources {
  int64_t cpus = 1;
  int64_t gpus = 0;
  int64_t memory_mib = 0;

  bool operator==(const Resources&) const = default;
};

// What one worker has free for a coordinator's jobs, and whom to send them to.
struct Offer {
  std::string peer;    // its routing id
  std::string worker;  // its readable name
  Resources free;
  // Short jobs of one CPU it may take beyond its free cores, to wait there for one
  // (JobTable::SetJobsAhead): a slot refilled without waiting for the coordinator's round trip.
  int ahead = 0;
};

// Whether `demand` fits in `free`.
bool FitsIn(const Resources& demand, const Resources& free);
// `free` less `demand` (an unbounded memory stays unbounded).
Resources Less(const Resources& free, const Resources& demand);
// "2 CPUs, 1 GPU, 4096 MiB" (what is asked; memory left out when 0, or "no memory bound" when
// negative in an offer).
std::string ResourcesText(const Resources& r);

// Core or device ids as a list: "0,1,2".
std::string IdList(const std::vector<int>& ids);
// The cores and GPUs a job holds, in words: "cores 0,1, GPU 2" ("" for neither).
std::string HeldText(const std::vector<int>& cpu_ids, const std::vector<int>& gpu_ids);

// One amount of a sweep file's `resources:`: a count, or the value of an integer parameter of
// each job (`cpus: {param: threads}`).
struct ResourceAmount {
  int64_t value = 0;
  std::string param;  // non-empty: the job's parameter that gives the amount
};
struct ResourcesSpec {
  ResourceAmount cpus{1, ""}, gpus{0, ""}, memory_mib{0, ""};
  bool given = false;  // the file has a resources: section
};

// What a job of parameters `params_json` (ParamSet::ToJson()) asks under `spec`; InvalidArgument
// naming the key when a parameter's value is missing or out of bounds (cpus 1 to 1024, gpus 0 to
// 64, memory_mib 0 to 16 TiB).
StatusOr<Resources> JobResources(const ResourcesSpec& spec, const std::string& params_json);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_RESOURCES_H_
