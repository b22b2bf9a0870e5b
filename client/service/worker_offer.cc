#include "client/service/worker_offer.h"

#include <fmt/format.h>
#include <sched.h>
#include <sys/sysinfo.h>
#include <unistd.h>

#include <cstdlib>
#include <set>

#include "common/resources.h"
#include "common/text.h"

namespace mcsweep {
namespace {

// The cores this process may run on (a Slurm allocation, taskset, a container's cpuset).
std::vector<int> AllowedCores() {
  std::vector<int> out;
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) return out;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &allowed)) out.push_back(c);
  }
  return out;
}

}  // namespace

StatusOr<std::vector<int>> ParseIdList(const std::string& text, const std::string& flag, int most) {
  std::vector<int> out;
  std::set<int> seen;
  const auto bad = [&](const std::string& what) {
    return Status::InvalidArgument(flag + " " + text + ": " + what);
  };
  for (const std::string& part : Split(text, ',')) {
    const size_t dash = part.find('-', 1);
    const auto lo = ParseInt(part.substr(0, dash));
    const auto hi = dash == std::string::npos ? lo : ParseInt(part.substr(dash + 1));
    if (!lo || !hi || *lo < 0 || *hi < *lo || *hi >= most) {
      return bad(fmt::format("expected ids from 0 to {} as a list (0,2) or ranges (0-3), got '{}'",
                             most - 1, part));
    }
    for (int64_t id = *lo; id <= *hi; ++id) {
      if (!seen.insert(static_cast<int>(id)).second) return bad(fmt::format("{} twice", id));
      out.push_back(static_cast<int>(id));
    }
  }
  if (out.empty()) return bad("expected at least one id");
  return out;
}

StatusOr<OfferedResources> CheckOffer(int cpus, const std::string& cpu_set, const std::string& gpus,
                                      int64_t memory_mib) {
  OfferedResources out;
  const std::vector<int> allowed = AllowedCores();
  if (cpus > 0 && !cpu_set.empty()) {
    return Status::InvalidArgument("give one of --cpus N or --cpu-set LIST, not both");
  }
  if (cpus > 0) {
    if (static_cast<size_t>(cpus) > allowed.size()) {
      return Status::InvalidArgument(fmt::format(
          "--cpus {}: this process may run on {} ({}); a job is pinned to cores of its own", cpus,
          Plural(static_cast<int64_t>(allowed.size()), "core"), IdList(allowed)));
    }
    out.cpu_ids.assign(allowed.begin(), allowed.begin() + cpus);
  }
  if (!cpu_set.empty()) {
    auto ids = ParseIdList(cpu_set, "--cpu-set", CPU_SETSIZE);
    if (!ids.ok()) return ids.status();
    for (const int id : *ids) {
      if (std::find(allowed.begin(), allowed.end(), id) == allowed.end()) {
        return Status::InvalidArgument(
            fmt::format("--cpu-set {}: core {} is not one this process may run on ({})", cpu_set,
                        id, IdList(allowed)));
      }
    }
    out.cpu_ids = *ids;
  }
  if (!gpus.empty()) {
    auto ids = ParseIdList(gpus, "--gpus", 1024);
    if (!ids.ok()) return ids.status();
    const char* unchecked = std::getenv("MCSWEEP_GPUS_UNCHECKED");
    if (unchecked == nullptr || std::string(unchecked) != "1") {
      for (const int id : *ids) {
        const std::string device = "/dev/nvidia" + std::to_string(id);
        if (access(device.c_str(), F_OK) != 0) {
          return Status::InvalidArgument(
              fmt::format("--gpus {}: no GPU {} here ({} is missing)", gpus, id, device));
        }
      }
    }
    out.gpu_ids = *ids;
  }
  if (memory_mib > 0) {
    struct sysinfo info {};
    const int64_t machine =
        sysinfo(&info) == 0 ? static_cast<int64_t>(info.totalram) * info.mem_unit >> 20 : 0;
    if (machine > 0 && memory_mib > machine) {
      return Status::InvalidArgument(
          fmt::format("--memory-mib {}: past this machine's {} MiB", memory_mib, machine));
    }
    out.memory_mib = memory_mib;
  }
  return out;
}

}  // namespace mcsweep
