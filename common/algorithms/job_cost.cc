#include "common/algorithms/job_cost.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>

namespace mcsweep {

std::string LayersText(const std::vector<int64_t>& sizes) {
  const bool equal =
      std::all_of(sizes.begin(), sizes.end(), [&](int64_t s) { return s == sizes.front(); });
  if (sizes.size() > 4 && equal) return fmt::format("{} x {}", sizes.front(), sizes.size());
  return fmt::format("{}", fmt::join(sizes, ", "));
}

std::string FormatBytes(int64_t bytes) {
  const double b = static_cast<double>(bytes);
  if (b >= double(int64_t{1} << 30)) return fmt::format("{:.1f} GiB", b / double(int64_t{1} << 30));
  if (b >= double(1 << 20)) return fmt::format("{:.1f} MiB", b / double(1 << 20));
  if (b >= double(1 << 10)) return fmt::format("{:.1f} KiB", b / double(1 << 10));
  return fmt::format("{} B", bytes);
}

Status CheckJobCost(const JobCost& cost, int64_t limit, const std::string& limit_name) {
  if (cost.bytes <= limit) return Status::Ok();
  return Status::InvalidArgument(fmt::format("a job would need about {} ({}); {} is {}",
                                             FormatBytes(cost.bytes), cost.what, limit_name,
                                             FormatBytes(limit)));
}

}  // namespace mcsweep
