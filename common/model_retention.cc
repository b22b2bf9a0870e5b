#include "common/model_retention.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/job_status.h"
#include "common/score.h"

namespace mcsweep {

std::vector<int64_t> ModelsToDrop(const std::vector<JobResult>& results, const ModelsRule& rule,
                                  const Objective& objective) {
  std::vector<int64_t> drop;
  if (rule.keep == ModelsRule::Keep::kAll) return drop;
  if (rule.keep == ModelsRule::Keep::kNone) {
    for (const JobResult& r : results) drop.push_back(r.job_id);
    return drop;
  }
  std::map<int64_t, const JobResult*> by_id;
  for (const JobResult& r : results) by_id[r.job_id] = &r;
  std::vector<ConfigScore> configs = ScoreConfigurations(results, objective);
  const auto all_ended = [&](const ConfigScore& c) {
    return std::all_of(c.jobs.begin(), c.jobs.end(),
                       [&](int64_t id) { return IsFinal(by_id.at(id)->status); });
  };
  if (!rule.per_configuration) {
    std::vector<ConfigScore> complete;
    for (ConfigScore& c : configs) {
      if (all_ended(c)) complete.push_back(std::move(c));
    }
    const std::vector<size_t> order = BestFirst(complete);
    for (size_t rank = static_cast<size_t>(rule.best); rank < order.size(); ++rank) {
      const ConfigScore& c = complete[order[rank]];
      drop.insert(drop.end(), c.jobs.begin(), c.jobs.end());
    }
  } else {
    for (const ConfigScore& c : configs) {
      // Its ended jobs, the best score first, unscored last, ties to the lower id.
      std::vector<std::pair<double, int64_t>> ranked;
      for (const int64_t id : c.jobs) {
        const JobResult& r = *by_id.at(id);
        if (IsFinal(r.status)) ranked.emplace_back(JobScore(r), id);
      }
      std::sort(ranked.begin(), ranked.end(), [&](const auto& a, const auto& b) {
        const bool a_scored = !std::isnan(a.first), b_scored = !std::isnan(b.first);
        if (a_scored != b_scored) return a_scored;
        if (a_scored && a.first != b.first) return objective.Better(a.first, b.first);
        return a.second < b.second;
      });
      for (size_t rank = static_cast<size_t>(rule.best); rank < ranked.size(); ++rank) {
        drop.push_back(ranked[rank].second);
      }
    }
  }
  std::sort(drop.begin(), drop.end());
  return drop;
}

}  // namespace mcsweep
