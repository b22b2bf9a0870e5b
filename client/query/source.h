// Source: where the query commands read from, a running coordinator (over the wire protocol) or
// a results database file (read-only, while a coordinator may be writing it). Both give the same
// records (common/records.h); a coordinator adds its live figures. One thread uses a Source.
#ifndef MCSWEEP_CLIENT_QUERY_SOURCE_H_
#define MCSWEEP_CLIENT_QUERY_SOURCE_H_

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "client/source_options.h"
#include "common/database/results_reader.h"
#include "common/records.h"
#include "common/status.h"
#include "common/transport.h"

namespace mcsweep {

class Source {
 public:
  // At most one of `coordinator` and `db` may be set; with neither, ./mcsweep.db is read if it
  // exists, else this user's own coordinator if one is listening (ListeningPrivateCoordinator),
  // and `err` is told which. InvalidArgument otherwise, and for a database that cannot be opened
  // or key files that cannot be read.
  static StatusOr<std::unique_ptr<Source>> Open(SourceOptions options, std::ostream& err);

  struct Progress {
    std::vector<SweepCounts> sweeps;
    bool live = false;  // the fields below are known (from a coordinator)
    int64_t workers = 0, free_slots = 0, dropped = 0, store_failures = 0;
    int64_t pending_transitions = 0, invalid_claims = 0;
    int64_t missed_assignments = 0, stalled_jobs = 0;
    // "name: 2 assignments never listed, 1 slot busy with other jobs", for each worker so noted.
    std::vector<std::string> worker_notes;
    // "job 7 (sweep 3) on gpu-node-3: cores 4,5, GPU 1", for each running job that holds cores
    // or GPUs (up to 50), and how many more there are.
    std::vector<std::string> running_jobs;
    int64_t running_jobs_left = 0;
    double episodes_per_second = 0;
  };
  // Counts of `sweep_id` (0: every sweep). NotFound for an unknown sweep.
  StatusOr<Progress> GetProgress(int64_t sweep_id);
  // One row per job of the sweep, filtered by parameter (key, value) pairs, each job's scores
  // by the sweep's objectives or by `ranked_by` alone.
  StatusOr<std::vector<JobResult>> GetResults(
      int64_t sweep_id, const std::vector<std::pair<std::string, std::string>>& where = {},
      const std::optional<Objective>& ranked_by = std::nullopt);
  // The sweep's objectives, in order (at least one). NotFound for an unknown sweep.
  StatusOr<std::vector<Objective>> GetObjectives(int64_t sweep_id);
  // The sweep's file as submitted, from a database; nullopt from a coordinator (the protocol
  // does not carry it).
  StatusOr<std::optional<std::string>> GetSweepFile(int64_t sweep_id);
  // A population-based training sweep's lineage (none for another sweep), from a database or
  // a coordinator, page by page.
  StatusOr<std::vector<LineageStep>> GetLineage(int64_t sweep_id);
  // The job's stored model, from a database; nullopt from a coordinator (the protocol does not
  // carry models) and for a job without one.
  StatusOr<std::optional<StoredModel>> GetModel(int64_t job_id);
  // Every stored episode of `job_id`, in order (page by page from a coordinator).
  StatusOr<std::vector<EpisodeResult>> GetEpisodes(int64_t job_id);
  // The cost of each unfinished job of the sweep, for its ETA (common/eta.h), from a database;
  // empty from a coordinator (whose status carries its own ETA).
  StatusOr<std::vector<JobSteps>> GetJobSteps(int64_t sweep_id);
  // One request to the coordinator; its Error reply as a Status. Precondition: remote().
  StatusOr<wire::Envelope> Ask(wire::Envelope request);

  bool remote() const { return !store_; }

 private:
  explicit Source(const SourceOptions& options) : options_(options) {}

  SourceOptions options_;
  ClientSecurity security_;
  TransportContext ctx_;
  std::unique_ptr<ResultsReader> store_;
  std::map<int64_t, std::vector<Objective>> objectives_;  // from a coordinator's replies
};

// The sweep asked for, or (`given` 0) the source's latest, said on `err` so the user knows which.
StatusOr<int64_t> SweepOrLatest(Source& source, int64_t given, std::ostream& err);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_QUERY_SOURCE_H_
