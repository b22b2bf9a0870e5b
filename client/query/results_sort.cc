// `results --sort`: a key's spec parsed and the job rows put in its order.
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>

#include "client/query/results_format.h"
#include "common/params.h"
#include "common/text.h"

namespace mcsweep {
namespace {

// A job's sort key, computed once: a number where there is one, else text.
struct SortKey {
  double number = NAN;
  std::string text;
};

// KEY, KEY:asc or KEY:desc: the key and its direction (0: the key's natural order, 1 ascending,
// -1 descending).
StatusOr<std::pair<std::string, int>> ParseSortSpec(const std::string& spec) {
  const size_t colon = spec.rfind(':');
  if (colon == std::string::npos) return std::make_pair(spec, 0);
  const std::string dir = spec.substr(colon + 1);
  if (dir != "asc" && dir != "desc") {
    return Status::InvalidArgument("--sort " + spec + ": expected KEY, KEY:asc or KEY:desc");
  }
  return std::make_pair(spec.substr(0, colon), dir == "asc" ? 1 : -1);
}

// The keys of a column that holds scores but is no fixed column: the objective's own (and
// "score"), best first its way; a program's metric's final_NAME, best first as the objective
// says for its own metric (highest otherwise). False when `key` is neither.
bool ScoreKeys(const std::string& key, const Objective& objective,
               const std::vector<JobResult>& jobs, std::vector<SortKey>* keys, bool* descending) {
  if (key == objective.Column() || key == "score") {
    for (size_t i = 0; i < jobs.size(); ++i) {
      if (!jobs[i].scores.empty()) (*keys)[i].number = jobs[i].scores[0];
    }
    *descending = !objective.minimize;
    return true;
  }
  const std::string metric = key.rfind("final_", 0) == 0 ? key.substr(6) : "";
  bool found = false;
  for (size_t i = 0; i < jobs.size() && !metric.empty(); ++i) {
    for (const auto& [name, value] : jobs[i].final_metrics) {
      if (name != metric) continue;
      (*keys)[i].number = value;
      found = true;
    }
  }
  if (found) {
    *descending = !(objective.kind == Objective::Kind::kMetric && objective.metric == metric &&
                    objective.minimize);
  }
  return found;
}

}  // namespace

Status SortResults(const std::string& spec, const Objective& objective,
                   std::vector<JobResult>* jobs) {
  auto parsed = ParseSortSpec(spec);
  if (!parsed.ok()) return parsed.status();
  const auto [key, direction] = *parsed;
  using Column = std::optional<double> (*)(const JobResult&);
  static const std::map<std::string, Column> kColumns = {
      {"final_moving_average",
       [](const JobResult& j) { return std::optional(j.final_moving_average); }},
      {"final", [](const JobResult& j) { return std::optional(j.final_moving_average); }},
      {"final_ma100", [](const JobResult& j) { return std::optional(j.final_moving_average); }},
      {"best_reward", [](const JobResult& j) { return std::optional(j.best_reward); }},
      {"last_eval", [](const JobResult& j) { return std::optional(j.last_eval); }},
      {"job_id", [](const JobResult& j) { return std::optional(static_cast<double>(j.job_id)); }},
      {"episodes_stored",
       [](const JobResult& j) { return std::optional(static_cast<double>(j.episodes)); }},
      {"best", [](const JobResult& j) { return std::optional(j.best_reward); }},
      {"eval", [](const JobResult& j) { return std::optional(j.last_eval); }},
      {"job", [](const JobResult& j) { return std::optional(static_cast<double>(j.job_id)); }},
      {"seed", [](const JobResult& j) { return std::optional(static_cast<double>(j.seed)); }},
      {"episodes",
       [](const JobResult& j) { return std::optional(static_cast<double>(j.episodes)); }},
      {"seconds", [](const JobResult& j) { return std::optional(j.seconds); }},
      {"status", [](const JobResult&) { return std::optional<double>(); }},
  };
  bool score = key == "final_moving_average" || key == "final" || key == "final_ma100" ||
               key == "best" || key == "best_reward" || key == "eval" || key == "last_eval";
  std::vector<SortKey> keys(jobs->size());
  auto column = kColumns.find(key);
  if (column == kColumns.end() && ScoreKeys(key, objective, *jobs, &keys, &score)) {
    column = kColumns.find("final");  // numbers, as a column's
  } else if (column != kColumns.end()) {
    for (size_t i = 0; i < jobs->size(); ++i) {
      const std::optional<double> v = column->second((*jobs)[i]);
      if (v) keys[i].number = *v;
      keys[i].text = JobStatusName((*jobs)[i].status);
    }
  } else {
    bool known = false, numeric = true;
    for (size_t i = 0; i < jobs->size(); ++i) {
      keys[i].text = ParamText((*jobs)[i].params_json, key);
      known = known || !keys[i].text.empty();
      const auto v = ParseDouble(keys[i].text);
      numeric = numeric && v.has_value();
      if (v) keys[i].number = *v;
    }
    if (!known && !jobs->empty()) {
      return Status::InvalidArgument("--sort " + spec +
                                     ": not a column (job, seed, status, episodes, final_ma100, "
                                     "best, eval, seconds, score, final_METRIC for a program's "
                                     "metric) nor a parameter of these jobs");
    }
    if (!numeric) {
      for (SortKey& k : keys) k.number = NAN;
    }
  }
  const bool by_number =
      key != "status" && (column != kColumns.end() ||
                          std::any_of(keys.begin(), keys.end(),
                                      [](const SortKey& k) { return !std::isnan(k.number); }));
  const bool descending = direction == 0 ? score : direction < 0;
  std::vector<size_t> order(jobs->size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (by_number) {
      const double x = keys[a].number, y = keys[b].number;
      if (std::isnan(x) || std::isnan(y)) return !std::isnan(x) && std::isnan(y);
      return descending ? x > y : x < y;
    }
    return descending ? keys[a].text > keys[b].text : keys[a].text < keys[b].text;
  });
  std::vector<JobResult> sorted;
  sorted.reserve(jobs->size());
  for (const size_t i : order) sorted.push_back(std::move((*jobs)[i]));
  *jobs = std::move(sorted);
  return Status::Ok();
}

}  // namespace mcsweep
