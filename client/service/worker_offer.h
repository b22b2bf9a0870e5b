// What `mcsweep worker` offers its jobs, from its command line checked against this machine:
// --cpus N (the first N cores it may run on, pinned) or --cpu-set LIST (those cores), --gpus
// LIST (device ids, each of which must be here) and --memory-mib M (at most the machine's).
// Internal to client/service/.
#ifndef MCSWEEP_CLIENT_SERVICE_WORKER_OFFER_H_
#define MCSWEEP_CLIENT_SERVICE_WORKER_OFFER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

namespace mcsweep {

struct OfferedResources {
  std::vector<int> cpu_ids;  // empty: none pinned (--threads, or the default count)
  std::vector<int> gpu_ids;
  int64_t memory_mib = 0;  // 0: no bound
};

// "0-3,8" as its cores in order, each once; InvalidArgument naming `flag` otherwise.
StatusOr<std::vector<int>> ParseIdList(const std::string& text, const std::string& flag, int most);

// The offer of `cpus` (0: not given), `cpu_set` and `gpus` ("" when not given) and `memory_mib`
// (0: not given). InvalidArgument naming the option: both --cpus and --cpu-set, more CPUs than
// this process may run on, a core it may not run on, a GPU that is not here (/dev/nvidiaN;
// MCSWEEP_GPUS_UNCHECKED=1 takes the ids as given, for tests), a memory past the machine's.
StatusOr<OfferedResources> CheckOffer(int cpus, const std::string& cpu_set, const std::string& gpus,
                                      int64_t memory_mib);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_SERVICE_WORKER_OFFER_H_
