#include "common/score.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "common/pareto.h"

namespace mcsweep {

double JobScore(const JobResult& job, size_t position) {
  if (job.episodes == 0 || !HasResult(job.status) || position >= job.scores.size()) return NAN;
  const double value = job.scores[position];
  return std::isfinite(value) ? value : NAN;
}

std::vector<ConfigScore> ScoreConfigurations(const std::vector<JobResult>& jobs,
                                             const Objective& objective, size_t position) {
  std::map<std::string, size_t> index;
  std::vector<ConfigScore> configs;
  size_t at = 0;  // the last job's configuration: its seeds come in a row
  for (size_t k = 0; k < jobs.size(); ++k) {
    const JobResult& j = jobs[k];
    if (k == 0 || j.params_json != jobs[k - 1].params_json) {
      auto [it, fresh] = index.try_emplace(j.params_json, configs.size());
      if (fresh) {
        configs.emplace_back();
        configs.back().params_json = j.params_json;
        configs.back().first_job = j.job_id;
        configs.back().minimize = objective.minimize;
      }
      at = it->second;
    }
    ConfigScore& c = configs[at];
    c.first_job = std::min(c.first_job, j.job_id);
    c.jobs.push_back(j.job_id);
    c.episodes = std::max(c.episodes, j.episodes);
    const double value = JobScore(j, position);
    if (std::isnan(value)) continue;
    // Done is complete: a configuration stays so while every job that scored is.
    c.complete = (c.job_scores.empty() || c.complete) && j.status == JobStatus::kDone;
    c.job_scores.push_back(value);
    if (std::isnan(c.best_job_score) || objective.Better(value, c.best_job_score)) {
      c.best_job_score = value;
      c.best_seed = j.seed;
    }
    c.stopped = c.stopped || j.status == JobStatus::kStopped;
  }
  for (ConfigScore& c : configs) {
    c.seeds = static_cast<int>(c.job_scores.size());
    if (c.seeds > 0) c.score = objective.OverSeedsOf(c.job_scores);
  }
  std::stable_sort(configs.begin(), configs.end(), [](const ConfigScore& a, const ConfigScore& b) {
    return a.first_job < b.first_job;
  });
  return configs;
}

std::vector<ConfigScore> OnlyScored(std::vector<ConfigScore> configs) {
  configs.erase(std::remove_if(configs.begin(), configs.end(),
                               [](const ConfigScore& c) { return c.seeds == 0; }),
                configs.end());
  return configs;
}

bool RanksAbove(const ConfigScore& a, const ConfigScore& b) {
  const bool a_scored = a.seeds > 0, b_scored = b.seeds > 0;
  if (a_scored != b_scored) return a_scored;
  if (a_scored && a.complete != b.complete) return a.complete;
  if (a_scored && a.score != b.score) return a.minimize ? a.score < b.score : a.score > b.score;
  return a.first_job < b.first_job;
}

std::vector<size_t> BestFirst(const std::vector<ConfigScore>& configs) {
  std::vector<size_t> order(configs.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return RanksAbove(configs[a], configs[b]); });
  return order;
}

std::vector<double> BestSoFar(const std::vector<ConfigScore>& configs) {
  std::vector<double> best;
  const ConfigScore* leader = nullptr;
  for (const ConfigScore& c : configs) {
    if (leader == nullptr || RanksAbove(c, *leader)) leader = &c;
    best.push_back(leader->score);
  }
  return best;
}

std::vector<ParetoConfig> ParetoFronts(const std::vector<JobResult>& jobs,
                                       const std::vector<Objective>& objectives) {
  std::vector<std::vector<ConfigScore>> by_objective;
  for (size_t k = 0; k < objectives.size(); ++k) {
    by_objective.push_back(ScoreConfigurations(jobs, objectives[k], k));
  }
  std::vector<ParetoConfig> all;
  for (size_t i = 0; i < by_objective[0].size(); ++i) {
    ParetoConfig p;
    p.config = by_objective[0][i];
    bool complete = true;
    for (size_t k = 0; k < objectives.size(); ++k) {
      p.scores.push_back(by_objective[k][i].score);
      complete = complete && by_objective[k][i].complete;
    }
    p.config.complete = complete;
    all.push_back(std::move(p));
  }
  // The complete ones' fronts, then the others' after them.
  int next_front = 0;
  for (const bool complete : {true, false}) {
    std::vector<size_t> members;
    std::vector<Point> points;
    for (size_t i = 0; i < all.size(); ++i) {
      const bool scored = std::all_of(all[i].scores.begin(), all[i].scores.end(),
                                      [](double v) { return !std::isnan(v); });
      if ((scored && all[i].config.complete) != complete) continue;
      if (!scored) {
        all[i].front = -1;  // numbered last, below
        continue;
      }
      members.push_back(i);
      Point p;
      for (size_t k = 0; k < objectives.size(); ++k)
        p.push_back(objectives[k].Oriented(all[i].scores[k]));
      points.push_back(std::move(p));
    }
    const std::vector<int> ranks = NondominatedRanks(points);
    int fronts = 0;
    for (size_t m = 0; m < members.size(); ++m) {
      all[members[m]].front = next_front + ranks[m];
      fronts = std::max(fronts, ranks[m] + 1);
    }
    next_front += fronts;
  }
  for (ParetoConfig& p : all) {
    if (p.front < 0) p.front = next_front;
  }
  std::stable_sort(all.begin(), all.end(), [&](const ParetoConfig& a, const ParetoConfig& b) {
    if (a.front != b.front) return a.front < b.front;
    const double x = a.scores[0], y = b.scores[0];
    if (std::isnan(x) != std::isnan(y)) return !std::isnan(x);
    if (x != y && !std::isnan(x)) return objectives[0].Better(x, y);
    return a.config.first_job < b.config.first_job;
  });
  return all;
}

std::map<int64_t, double> MemberFinals(const std::vector<LineageStep>& steps,
                                       const std::vector<JobResult>& jobs,
                                       const Objective& objective, size_t position) {
  std::map<int64_t, int64_t> member_of;  // by job id
  for (const LineageStep& s : steps) member_of[s.job_id] = s.member;
  std::map<int64_t, std::vector<double>> values;
  for (const JobResult& j : jobs) {
    const auto m = member_of.find(j.job_id);
    const double v = j.episodes > 0 && position < j.scores.size() ? j.scores[position] : NAN;
    if (m == member_of.end() || !std::isfinite(v)) continue;
    values[m->second].push_back(v);
  }
  std::map<int64_t, double> out;
  for (auto& [member, v] : values) out[member] = objective.OverSeedsOf(std::move(v));
  return out;
}

}  // namespace mcsweep
