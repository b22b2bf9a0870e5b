#include "client/report/layout.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "client/report/svg_plot.h"
#include "common/params.h"
#include "common/text.h"

namespace mcsweep::report_page {
namespace {

// The summary table's figures, across the configuration's runs.
void SummariseTable(Config& c) {
  std::vector<double> firsts, evals, secs;
  double goals = 0, counted = 0;
  for (const RunSummary* r : c.summaries) {
    goals += static_cast<double>(r->tail_goals);
    counted += static_cast<double>(r->tail);
    if (std::isnan(r->first_goal)) ++c.seeds_without_goal;
    firsts.push_back(r->first_goal);
    evals.push_back(r->last_eval);
    secs.push_back(r->seconds);
  }
  if (counted > 0) c.goal_share = goals / counted;
  c.first_goal = Mean95(firsts).mean;
  c.eval = Mean95(evals).mean;
  c.seconds = Mean95(secs).mean;
}

// The `limit` best of `group`, in their original (parameter) order.
std::vector<const Config*> Best(const std::vector<const Config*>& group, size_t limit) {
  if (group.size() <= limit) return group;
  std::vector<const Config*> ranked = group;
  std::stable_sort(ranked.begin(), ranked.end(), RanksHigher);
  ranked.resize(limit);
  std::vector<const Config*> kept;
  for (const Config* c : group) {
    if (std::find(ranked.begin(), ranked.end(), c) != ranked.end()) kept.push_back(c);
  }
  return kept;
}

}  // namespace

// The better ranked first.
bool RanksHigher(const Config* a, const Config* b) { return a->rank < b->rank; }

// Plain text, for tooltips (which are escaped): "none" for a missing value.
std::string Plain(double v, int decimals) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, decimals) : "none";
}

// HTML, for the table: a dash for a missing value.
std::string Fixed(double v, int decimals) {
  return std::isfinite(v) ? Plain(v, decimals) : "&mdash;";
}

// A parameter's value as labels show it: a number that needs more than six digits short
// (ShortNumber: 1.47e-4), anything else as the sweep wrote it.
std::string Display(const std::string& value) {
  const std::optional<double> v = ParseDouble(value);
  if (!v) return value;
  // Short texts ("1.0", "1e-05") stay as written; ShortNumber keeps six digits or fewer exact.
  return value.size() > 8 ? ShortNumber(*v) : value;
}

// The value of swept parameter `key` in the configuration, read once when it was made ("" for a
// parameter not swept).
const std::string& SweptValue(const Config& c, const std::string& key) {
  static const std::string kNone;
  for (const auto& [k, v] : c.swept) {
    if (k == key) return v;
  }
  return kNone;
}

// "alpha = 0.5, gamma = 0.9": the swept parameters but `except`.
std::string LabelWithout(const Config& c, const std::string& except) {
  if (c.member) return c.label;  // a PBT member is named, not its last parameters
  std::string label;
  for (const auto& [k, v] : c.swept) {
    if (k != except) label += (label.empty() ? "" : ", ") + k + " = " + Display(v);
  }
  return label;
}

// The learning curves: per episode, the mean over the runs of their moving averages.
void SummariseCurves(Config& c, int window) {
  std::vector<std::vector<double>> ma, steps_ma;
  for (const std::vector<EpisodeResult>* run : c.runs) {
    std::vector<double> reward, steps;
    for (const EpisodeResult& r : *run) {
      reward.push_back(r.total_reward);
      steps.push_back(static_cast<double>(r.steps));
    }
    ma.push_back(MovingAverage(reward, window));
    steps_ma.push_back(MovingAverage(steps, window));
  }
  size_t longest = 0;
  for (const auto& m : ma) longest = std::max(longest, m.size());
  for (size_t i = 0; i < longest; ++i) {
    std::vector<double> at, steps_at;
    for (size_t s = 0; s < ma.size(); ++s) {
      if (i < ma[s].size()) {
        at.push_back(ma[s][i]);
        steps_at.push_back(steps_ma[s][i]);
      }
    }
    const MeanInterval m = Mean95(at);
    c.x.push_back(static_cast<double>(i));
    c.mean.push_back(m.mean);
    c.lo.push_back(m.mean - m.half_width);
    c.hi.push_back(m.mean + m.half_width);
    c.steps_mean.push_back(Mean95(steps_at).mean);
  }
}

// Whether `values` (NaNs skipped) are all <= -1, or all >= 1 when `positive`, and span more than
// a factor of 30: then a log axis of their size shows them all (an agent that never reaches
// Mountain Car's goal scores -25,000, one that does -150).
bool SpansDecades(const std::vector<double>& values, bool positive, double* smallest,
                  double* largest) {
  *smallest = INFINITY;
  *largest = 0;
  for (const double v : values) {
    if (!std::isfinite(v)) continue;
    if (positive ? v < 1 : v > -1) return false;
    *smallest = std::min(*smallest, std::abs(v));
    *largest = std::max(*largest, std::abs(v));
  }
  return *largest > 0 && *largest / *smallest > 30;
}

// The values `key` takes across `configs`, in order of first appearance.
std::vector<std::string> DistinctValues(const std::vector<Config>& configs,
                                        const std::string& key) {
  std::vector<std::string> values;
  for (const Config& c : configs) {
    const std::string v = SweptValue(c, key);
    if (std::find(values.begin(), values.end(), v) == values.end()) values.push_back(v);
  }
  return values;
}

size_t IndexOf(const std::vector<std::string>& values, const std::string& v) {
  return static_cast<size_t>(std::find(values.begin(), values.end(), v) - values.begin());
}

void Layout::LabelMembers(const std::vector<LineageStep>& lineage) {
  pbt = true;
  unit = "member";
  std::map<int64_t, int64_t> member_of;
  for (const LineageStep& s : lineage) member_of[s.job_id] = s.member;
  for (Config& c : configs) {
    std::set<int64_t> members;
    for (const JobResult* j : c.jobs) {
      if (const auto it = member_of.find(j->job_id); it != member_of.end()) {
        members.insert(it->second);
      }
    }
    std::string list;
    for (const int64_t m : members) list += (list.empty() ? "" : ", ") + std::to_string(m);
    // Two members whose last generations drew the same parameters share a row.
    if (!members.empty()) c.label = (members.size() == 1 ? "member " : "members ") + list;
    c.member = true;
  }
}

Layout::Layout(const ReportData& data, const ReportOptions& options) {
  static const std::vector<EpisodeResult> kNone;
  auto episodes_of = [&](int64_t job) -> const std::vector<EpisodeResult>& {
    const auto it = data.episodes.find(job);
    return it == data.episodes.end() ? kNone : it->second;
  };
  swept = SweptParameters(data.jobs);
  std::map<std::string, size_t> index;
  for (const JobResult& j : data.jobs) {
    auto [it, fresh] = index.try_emplace(j.params_json, configs.size());
    if (fresh) {
      Config c;
      c.params_json = j.params_json;
      for (const std::string& k : swept) c.swept.emplace_back(k, ParamText(j.params_json, k));
      c.label = LabelWithout(c, "");
      if (c.label.empty()) c.label = data.sweep.name;
      configs.push_back(std::move(c));
    }
    Config& c = configs[it->second];
    c.jobs.push_back(&j);
    const RunSummary* summary = nullptr;
    if (const auto found = data.summaries.find(j.job_id); found != data.summaries.end()) {
      summary = &found->second;
    } else if (!episodes_of(j.job_id).empty()) {
      summary = &(computed[j.job_id] = SummariseRun(episodes_of(j.job_id), options.window));
    }
    if (summary != nullptr && summary->episodes > 0) c.summaries.push_back(summary);
    if (!episodes_of(j.job_id).empty()) {
      c.runs.push_back(&episodes_of(j.job_id));
      c.run_seeds.push_back(j.seed);
      c.run_jobs.push_back(&j);
    }
  }
  for (Config& c : configs) SummariseTable(c);
  if (!data.lineage.empty()) LabelMembers(data.lineage);
  objective = data.objectives.front();
  scores = ScoreConfigurations(data.jobs, objective);
  std::map<std::string, size_t> rank;
  const std::vector<size_t> best_first = BestFirst(scores);
  for (size_t r = 0; r < best_first.size(); ++r) rank[scores[best_first[r]].params_json] = r;
  std::map<std::string, const ConfigScore*> score_of;
  for (const ConfigScore& s : scores) score_of[s.params_json] = &s;
  for (Config& c : configs) {
    c.rank = rank.at(c.params_json);
    const ConfigScore& s = *score_of.at(c.params_json);
    c.final_score = Mean95(s.job_scores);
    c.final_score.mean = s.score;
  }

  // One set of curves per value of the facet parameter, so a grid of dozens of configurations
  // does not crowd one plot: --facet-by's, or by default the first of two or more swept
  // parameters when it takes few values.
  facet_key = options.facet_by == "none" ? "" : options.facet_by;
  // Only a full grid: a search's configurations rarely share a value, and facets of one curve
  // each say less than one plot of them all.
  size_t grid_points = 1;
  for (const std::string& k : swept) grid_points *= DistinctValues(configs, k).size();
  full_grid = grid_points == configs.size();
  if (options.facet_by.empty() && swept.size() >= 2 && grid_points == configs.size() &&
      DistinctValues(configs, swept[0]).size() <= kMaxFacets) {
    facet_key = swept[0];
  }
  if (std::find(swept.begin(), swept.end(), facet_key) == swept.end()) facet_key.clear();
  if (pbt) facet_key.clear();  // members by their last parameters group nothing
  if (!facet_key.empty()) {
    const std::vector<std::string> values = DistinctValues(configs, facet_key);
    for (const std::string& v : values) {
      facets.push_back({facet_key + " = " + Display(v), {}, {}});
    }
    for (const Config& c : configs) {
      facets[IndexOf(values, SweptValue(c, facet_key))].all.push_back(&c);
    }
  } else {
    facets.push_back({"", {}, {}});
    for (const Config& c : configs) facets[0].all.push_back(&c);
  }
  // Each plot draws at most max_curves configurations, the best by score: one colour
  // each, and a report whose size does not grow with a random search's hundreds of runs.
  for (Facet& f : facets) f.drawn = Best(f.all, static_cast<size_t>(options.max_curves));
}

std::string ScoreWords(const Objective& objective) {
  if (objective.kind == Objective::Kind::kEval) return "greedy evaluation";
  const std::string name =
      objective.kind == Objective::Kind::kReward ? "final score" : objective.MetricName();
  return name + (objective.minimize ? " (lower is better)" : "");
}

std::string ScoreHeader(const Objective& objective) {
  if (objective.kind == Objective::Kind::kEval) return ScoreWords(objective);
  return (objective.kind == Objective::Kind::kReward ? "final score" : objective.MetricName()) +
         " (last " + std::to_string(objective.window) +
         (objective.minimize ? ", lower is better" : "") + ")";
}

}  // namespace mcsweep::report_page
