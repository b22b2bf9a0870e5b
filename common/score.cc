#include "common/score.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace mcsweep {

std::string_view ScoreMetricName(ScoreMetric metric) {
  return metric == ScoreMetric::kEval ? "eval" : "reward";
}

std::string RankingRule(ScoreMetric metric) {
  return metric == ScoreMetric::kEval
             ? "ranked by mean eval over seeds (each job's last greedy evaluation); stopped or "
               "unfinished configurations after finished ones"
             : "ranked by mean final_ma100 over seeds (each job's mean reward of its last 100 "
               "episodes); stopped or unfinished configurations after finished ones";
}

ScoreMetric DefaultScoreMetric(const std::vector<JobResult>& jobs) {
  bool any = false;
  for (const JobResult& j : jobs) {
    if (j.episodes == 0) continue;
    if (!std::isfinite(j.last_eval)) return ScoreMetric::kReward;
    any = true;
  }
  return any ? ScoreMetric::kEval : ScoreMetric::kReward;
}

double JobScore(const JobResult& job, ScoreMetric metric) {
  const double value = metric == ScoreMetric::kEval ? job.last_eval : job.final_moving_average;
  return job.episodes == 0 || !HasResult(job.status) || !std::isfinite(value) ? NAN : value;
}

std::vector<ConfigScore> ScoreConfigurations(const std::vector<JobResult>& jobs,
                                             ScoreMetric metric) {
  std::map<std::string, size_t> index;
  std::vector<ConfigScore> configs;
  for (const JobResult& j : jobs) {
    auto [it, fresh] = index.try_emplace(j.params_json, configs.size());
    if (fresh) {
      configs.emplace_back();
      configs.back().params_json = j.params_json;
      configs.back().first_job = j.job_id;
    }
    ConfigScore& c = configs[it->second];
    c.first_job = std::min(c.first_job, j.job_id);
    c.jobs.push_back(j.job_id);
    c.episodes = std::max(c.episodes, j.episodes);
    const double value = JobScore(j, metric);
    if (std::isnan(value)) continue;
    // Done is complete: a configuration stays so while every job that scored is.
    c.complete = (c.job_scores.empty() || c.complete) && j.status == JobStatus::kDone;
    c.job_scores.push_back(value);
    if (std::isnan(c.best_job_score) || value > c.best_job_score) {
      c.best_job_score = value;
      c.best_seed = j.seed;
    }
    c.stopped = c.stopped || j.status == JobStatus::kStopped;
  }
  for (ConfigScore& c : configs) {
    c.seeds = static_cast<int>(c.job_scores.size());
    if (c.seeds == 0) continue;
    double sum = 0;
    for (const double v : c.job_scores) sum += v;
    c.score = sum / c.seeds;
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
  if (a_scored && a.score != b.score) return a.score > b.score;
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

}  // namespace mcsweep
