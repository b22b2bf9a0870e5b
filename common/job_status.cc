#include "common/job_status.h"

#include <array>
#include <ostream>
#include <string>
#include <utility>

namespace mcsweep {
namespace {

constexpr std::array<std::pair<JobStatus, std::string_view>, 7> kJobNames = {{
    {JobStatus::kQueued, "queued"},
    {JobStatus::kRunning, "running"},
    {JobStatus::kPaused, "paused"},
    {JobStatus::kDone, "done"},
    {JobStatus::kFailed, "failed"},
    {JobStatus::kCancelled, "cancelled"},
    {JobStatus::kStopped, "stopped"},
}};

constexpr std::array<std::pair<SweepStatus, std::string_view>, 3> kSweepNames = {{
    {SweepStatus::kActive, "active"},
    {SweepStatus::kDone, "done"},
    {SweepStatus::kCancelled, "cancelled"},
}};

template <typename Enum, size_t N>
std::string_view NameOf(const std::array<std::pair<Enum, std::string_view>, N>& names, Enum e) {
  for (const auto& [value, name] : names) {
    if (value == e) return name;
  }
  return names[0].second;  // unreachable: every enumerator is in its table
}

template <typename Enum, size_t N>
std::optional<Enum> Parse(const std::array<std::pair<Enum, std::string_view>, N>& names,
                          std::string_view text) {
  for (const auto& [value, name] : names) {
    if (name == text) return value;
  }
  return std::nullopt;
}

}  // namespace

std::string_view JobStatusName(JobStatus status) { return NameOf(kJobNames, status); }
std::optional<JobStatus> ParseJobStatus(std::string_view name) { return Parse(kJobNames, name); }

bool IsFinal(JobStatus status) {
  return status == JobStatus::kDone || status == JobStatus::kFailed ||
         status == JobStatus::kCancelled || status == JobStatus::kStopped;
}

bool HasResult(JobStatus status) { return status != JobStatus::kFailed; }

std::string_view SweepStatusName(SweepStatus status) { return NameOf(kSweepNames, status); }
std::optional<SweepStatus> ParseSweepStatus(std::string_view name) {
  return Parse(kSweepNames, name);
}

std::string SqlName(JobStatus status) { return "'" + std::string(JobStatusName(status)) + "'"; }
std::string SqlName(SweepStatus status) { return "'" + std::string(SweepStatusName(status)) + "'"; }

std::string SqlNames(std::initializer_list<JobStatus> statuses) {
  std::string out = "(";
  for (const JobStatus s : statuses) out += (out.size() > 1 ? ", " : "") + SqlName(s);
  return out + ")";
}

std::string SqlAllJobStatuses() {
  std::string out = "(";
  for (const auto& [status, name] : kJobNames)
    out += (out.size() > 1 ? ", " : "") + SqlName(status);
  return out + ")";
}

const std::string& SqlUnendedJobStatuses() {
  static const std::string kList =
      SqlNames({JobStatus::kQueued, JobStatus::kRunning, JobStatus::kPaused});
  return kList;
}

std::ostream& operator<<(std::ostream& out, JobStatus status) {
  return out << JobStatusName(status);
}
std::ostream& operator<<(std::ostream& out, SweepStatus status) {
  return out << SweepStatusName(status);
}

}  // namespace mcsweep
