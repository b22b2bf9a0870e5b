// A job's status and a sweep's, as the results database stores them (`jobs.status`,
// `sweeps.status`) and the protocol and every output spell them. The names are mapped here and
// nowhere else: code compares the enums, SQL is written with the quoted names made here
// (SqlName, SqlNames), the dashboard's page is served the names (its STATUS table), and the
// protocol's JobStatusCode enum spells them too (a test holds it to this table).
#ifndef MCSWEEP_COMMON_JOB_STATUS_H_
#define MCSWEEP_COMMON_JOB_STATUS_H_

#include <initializer_list>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>

namespace mcsweep {

enum class JobStatus {
  kQueued,
  kRunning,
  kPaused,  // at a scheduler's rung, waiting for its decision
  kDone,
  kFailed,
  kCancelled,
  kStopped,  // by its scheduler, at a rung
};

// Every status, in the order `status` and the dashboard show a sweep's counts of them.
inline constexpr JobStatus kJobStatusesShown[] = {
    JobStatus::kQueued,  JobStatus::kRunning, JobStatus::kPaused,   JobStatus::kDone,
    JobStatus::kStopped, JobStatus::kFailed,  JobStatus::kCancelled};

// "queued", "running", "paused", "done", "failed", "cancelled", "stopped".
std::string_view JobStatusName(JobStatus status);
// The status a name spells; nullopt for any other text.
std::optional<JobStatus> ParseJobStatus(std::string_view name);

// Done, failed, cancelled or stopped: it runs no more unless its sweep is resumed.
bool IsFinal(JobStatus status);
// Whether the job's episodes count as its result: every status but failed. A failed job's
// episodes end in an error and are left out of every score (a configuration's, a rung's, a
// search's); a stopped or cancelled job is scored with what it reached.
bool HasResult(JobStatus status);

enum class SweepStatus {
  kActive,  // some job not ended, or jobs still to be added
  kDone,
  kCancelled,
};

// "active", "done", "cancelled".
std::string_view SweepStatusName(SweepStatus status);
std::optional<SweepStatus> ParseSweepStatus(std::string_view name);

// A status as an SQL literal, 'queued'; several as a list for IN, ('queued', 'running'); every job
// status, in the table's order (the jobs table's CHECK).
std::string SqlName(JobStatus status);
std::string SqlName(SweepStatus status);
std::string SqlNames(std::initializer_list<JobStatus> statuses);
std::string SqlAllJobStatuses();
// The statuses of a job not ended (queued, running, paused), as SQL's list.
const std::string& SqlUnendedJobStatuses();

// The names, for logs and test messages.
std::ostream& operator<<(std::ostream& out, JobStatus status);
std::ostream& operator<<(std::ostream& out, SweepStatus status);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_JOB_STATUS_H_
