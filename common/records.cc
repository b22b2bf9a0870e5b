#include "common/records.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "common/params.h"

namespace mcsweep {

int64_t SweepCounts::Of(JobStatus status) const {
  switch (status) {
    case JobStatus::kQueued:
      return queued;
    case JobStatus::kRunning:
      return running;
    case JobStatus::kPaused:
      return paused;
    case JobStatus::kDone:
      return done;
    case JobStatus::kFailed:
      return failed;
    case JobStatus::kCancelled:
      return cancelled;
    case JobStatus::kStopped:
      return stopped;
  }
  return 0;
}

namespace {

// Whether job `i` of `jobs` has the parameters of the one before it (a configuration's seeds
// come in a row): a union over the jobs' parameters can skip it.
bool SameAsBefore(const std::vector<JobResult>& jobs, size_t i) {
  return i > 0 && jobs[i].params_json == jobs[i - 1].params_json;
}

}  // namespace

std::vector<std::string> ParameterNames(const std::vector<JobResult>& jobs) {
  std::set<std::string> names;
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (SameAsBefore(jobs, i)) continue;
    for (auto& [k, v] : ParamFields(jobs[i].params_json)) names.insert(std::move(k));
  }
  return {names.begin(), names.end()};
}

std::vector<std::string> SweptParameters(const std::vector<JobResult>& jobs) {
  std::vector<std::string> order;
  std::map<std::string, std::set<std::string>> values;
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (SameAsBefore(jobs, i)) continue;
    for (auto& [k, v] : ParamFields(jobs[i].params_json)) {
      if (values.count(k) == 0) order.push_back(k);
      values[k].insert(std::move(v));
    }
  }
  std::vector<std::string> swept;
  for (const std::string& k : order) {
    if (values[k].size() > 1) swept.push_back(k);
  }
  return swept;
}

std::vector<const LineageStep*> MemberSteps(const std::vector<LineageStep>& steps) {
  std::map<std::pair<int64_t, int64_t>, const LineageStep*> first;  // (generation, member)
  for (const LineageStep& s : steps) first.emplace(std::make_pair(s.generation, s.member), &s);
  std::vector<const LineageStep*> out;
  out.reserve(first.size());
  for (const auto& [key, s] : first) out.push_back(s);
  return out;
}

}  // namespace mcsweep
