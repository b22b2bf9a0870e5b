#include "client/tools/episode_csv.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace mcsweep {

std::string EpisodeCsvHeader() { return fmt::format("{}\n", fmt::join(kEpisodeColumns, ",")); }

std::string EpisodeCsvRow(const EpisodeResult& r) {
  return fmt::format("{}\n", fmt::join(EpisodeFields(r), ","));
}

}  // namespace mcsweep
