// The per-episode CSV that `mcsweep train` writes: one header, one row per episode (the columns
// of common/records.h, which `mcsweep export` writes too, after the job's parameters), numbers in
// shortest round-trip form so the text reads back to the same doubles.
// Pure functions, safe from any thread.
#ifndef MCSWEEP_CLIENT_TOOLS_EPISODE_CSV_H_
#define MCSWEEP_CLIENT_TOOLS_EPISODE_CSV_H_

#include <string>

#include "common/records.h"

namespace mcsweep {

// The columns of kEpisodeColumns: "episode,total_reward,steps,...\n".
std::string EpisodeCsvHeader();

// One row, newline included; NaN fields (epsilon, eval_reward where none applies) are empty.
std::string EpisodeCsvRow(const EpisodeResult& r);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_TOOLS_EPISODE_CSV_H_
