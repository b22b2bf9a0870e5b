// `mcsweep replay JOB`: a population-based training member as a sweep file that trains it again
// from scratch. PBT's member is no configuration: it took other members' states and parameters
// along the way, so its final parameters train something else. Its line (client/query/lineage.h)
// does: the parameters of every generation, as schedules, from the first episode of the first
// job it descends from. Run, the file gives the line's episodes bit for bit: what Ray Tune's
// PopulationBasedTrainingReplay promises, checked here by a test.
#include <fmt/format.h>

#include <fstream>
#include <ostream>

#include "client/command_util.h"
#include "client/query/commands.h"
#include "client/query/lineage.h"
#include "common/database/results_reader.h"

namespace mcsweep {

int RunReplay(const ReplayOptions& options, std::ostream& out, std::ostream& err) {
  auto store = ResultsReader::Open(options.db.empty() ? kDefaultDatabase : options.db);
  if (!store.ok()) return Fail(err, "replay", store.status());
  auto sweep = (*store)->SweepOfJob(options.job_id);
  if (!sweep.ok()) return Fail(err, "replay", sweep.status());
  auto stored = (*store)->GetSweep(*sweep);
  auto steps = (*store)->Lineage(*sweep);
  auto jobs = (*store)->Results(*sweep);
  auto counts = (*store)->Counts(*sweep);
  for (const Status& s : {stored.status(), steps.status(), jobs.status(), counts.status()}) {
    if (!s.ok()) return Fail(err, "replay", s);
  }
  auto line = LineOf(*steps, options.job_id);
  if (!line.ok()) return Fail(err, "replay", line.status());
  uint64_t seed = 0;
  for (const JobResult& j : *jobs) {
    if (j.job_id == options.job_id) seed = j.seed;
  }
  // A stretch per job it descends from in turn (a job that kept its own state for several
  // generations is one stretch).
  std::string stretches;
  for (size_t i = 0; i < line->size();) {
    size_t end = i + 1;
    while (end < line->size() && (*line)[end].job_id == (*line)[i].job_id) ++end;
    stretches +=
        "\n  " + (end < line->size()
                      ? fmt::format("job {} for episodes {}-{}", (*line)[i].job_id, (*line)[i].from,
                                    (*line)[end].from - 1)
                      : fmt::format("job {} from episode {}", (*line)[i].job_id, (*line)[i].from));
    i = end;
  }
  const std::string header = fmt::format(
      "Job {} of sweep {} ({}), population-based training, replayed: the parameters it trained\n"
      "with, generation by generation, from the states it descends from:{}\n"
      "mcsweep run this file to train it from scratch: the same episodes, bit for bit.",
      options.job_id, *sweep, stored->name, stretches);
  const std::string text = ReplayFile(fmt::format("{}-replay-{}", stored->name, options.job_id),
                                      counts->front().algorithm, seed, *line, header);
  return WriteOutput(text, options.out, "replay", out, err);
}

}  // namespace mcsweep
