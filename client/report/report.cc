#include "client/report/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "client/report/importance.h"
#include "client/report/stats.h"
#include "client/report/svg_plot.h"
#include "common/params.h"
#include "common/records.h"
#include "common/score.h"
#include "common/sweep_spec.h"
#include "common/text.h"

namespace mcsweep {
namespace {

// By default curves are faceted by the first swept parameter only when it takes at most this many
// values; so many is also the most values a colour legend names.
constexpr size_t kMaxFacets = 10;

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

// One configuration of the sweep: the jobs that differ only in their seed.
struct Config {
  std::string label;  // the swept parameters: "alpha = 0.25, gamma = 0.9"
  std::vector<std::pair<std::string, std::string>> swept;  // (parameter, value), in file order
  std::string params_json;
  size_t rank = 0;  // 0 for the best (common/score.h)
  std::vector<const JobResult*> jobs;
  std::vector<const RunSummary*> summaries;  // one per job with episodes
  // The episodes of those loaded (all of them for a drawn configuration), not copied.
  std::vector<const std::vector<EpisodeResult>*> runs;
  std::vector<uint64_t> run_seeds;         // the seed of each of `runs`
  std::vector<const JobResult*> run_jobs;  // and its job
  // Across seeds, per episode: the mean of the seeds' moving averages and its 95% half-width.
  std::vector<double> x, mean, lo, hi, steps_mean;
  MeanInterval final_score;  // mean of the last `window` episodes, across seeds
  double goal_share = NAN;   // of the last `window` episodes, over seeds
  double first_goal = NAN;   // mean over seeds of the first episode that reached the goal
  int seeds_without_goal = 0;
  double eval = NAN;     // mean over seeds of the last greedy evaluation
  double seconds = NAN;  // mean wall time of one run
};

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
  std::string label;
  for (const auto& [k, v] : c.swept) {
    if (k != except) label += (label.empty() ? "" : ", ") + k + " = " + Display(v);
  }
  return label;
}

// The summary table's figures, across the configuration's runs.
void SummariseTable(Config& c) {
  std::vector<double> finals, firsts, evals, secs;
  double goals = 0, counted = 0;
  for (const RunSummary* r : c.summaries) {
    finals.push_back(r->final_score);
    goals += static_cast<double>(r->tail_goals);
    counted += static_cast<double>(r->tail);
    if (std::isnan(r->first_goal)) ++c.seeds_without_goal;
    firsts.push_back(r->first_goal);
    evals.push_back(r->last_eval);
    secs.push_back(r->seconds);
  }
  c.final_score = Mean95(finals);
  if (counted > 0) c.goal_share = goals / counted;
  c.first_goal = Mean95(firsts).mean;
  c.eval = Mean95(evals).mean;
  c.seconds = Mean95(secs).mean;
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

// What one plot of learning curves shows.
struct CurveOptions {
  std::string title;
  bool steps = false;      // steps per episode instead of the total reward
  bool each_run = true;    // every run faint under the means
  int64_t zoom_from = -1;  // >= 0: the x axis from this episode on
  int window = 100;        // the moving average's
  std::string facet_key;   // the legend leaves this parameter out (the facet's title has it)
  double reward_min = -INFINITY, reward_max = INFINITY;  // bands are cut to these
};

// Each run of `c` faint, within the axes the means set (one collapsed run does not flatten the
// rest); a run its scheduler stopped ends in a dot where it stopped, saying why.
void AddEachRun(Plot& plot, const Config& c, const std::string& color, bool steps) {
  for (size_t r = 0; r < c.runs.size(); ++r) {
    std::vector<double> x, y;
    for (const EpisodeResult& row : *c.runs[r]) {
      x.push_back(static_cast<double>(row.episode));
      y.push_back(steps ? static_cast<double>(row.steps) : row.total_reward);
    }
    plot.AddLine(x, y, color, 0.6, 0.18, "", c.label + ", seed " + std::to_string(c.run_seeds[r]),
                 Fit::kContext);
    const JobResult& job = *c.run_jobs[r];
    if (job.status == JobStatus::kStopped && !x.empty()) {
      plot.AddPoint(x.back(), y.back(), 0, color, "", 0,
                    c.label + ", seed " + std::to_string(job.seed) + ": stopped after " +
                        std::to_string(job.episodes) + " episodes (" + job.error + ")",
                    Fit::kContext);
    }
  }
}

std::string CurvePlot(const std::vector<const Config*>& configs, const CurveOptions& o) {
  Plot plot(o.title, "episode", o.steps ? "steps" : "total reward");
  for (size_t i = 0; i < configs.size(); ++i) {
    const Config& c = *configs[i];
    if (c.x.empty()) continue;
    const std::string& color = PaletteColor(i);
    if (o.each_run) AddEachRun(plot, c, color, o.steps);
    if (!o.steps && c.runs.size() > 1) {
      std::vector<double> lo = c.lo, hi = c.hi;
      for (double& v : lo) v = std::clamp(v, o.reward_min, o.reward_max);
      for (double& v : hi) v = std::clamp(v, o.reward_min, o.reward_max);
      plot.AddBand(c.x, lo, hi, color);
    }
    const std::string legend = LabelWithout(c, o.facet_key);
    plot.AddLine(c.x, o.steps ? c.steps_mean : c.mean, color, 2.0, 1.0,
                 legend.empty() ? c.label : legend,
                 c.label + ": mean of " + Plural(c.runs.size(), "run") + ", final score " +
                     Plain(c.final_score.mean, 1));
  }
  double longest = 0;  // the last episode of any curve
  for (const Config* c : configs) {
    if (!c->x.empty()) longest = std::max(longest, c->x.back());
  }
  if (o.zoom_from >= 0 && longest > static_cast<double>(o.zoom_from)) {
    plot.SetXRange(static_cast<double>(o.zoom_from), longest);
  }
  // Means that span decades, all of one sign (Mountain Car's -25,000 of an agent that never
  // arrives and -150 of one that does): a log axis of their size, as Sutton and Barto draw
  // Mountain Car. Else the axis fits the means once their moving average spans a full window,
  // where the curves are long enough for that to leave most of them.
  std::vector<double> means;  // of the episodes shown
  for (const Config* c : configs) {
    const std::vector<double>& m = o.steps ? c->steps_mean : c->mean;
    for (size_t i = 0; i < m.size(); ++i) {
      if (o.zoom_from < 0 || c->x[i] >= static_cast<double>(o.zoom_from)) means.push_back(m[i]);
    }
  }
  double smallest = 0, largest = 0;
  const bool log_size = SpansDecades(means, o.steps, &smallest, &largest);
  const bool fit_late = !log_size && !o.steps && o.zoom_from < 0 && longest >= 4.0 * o.window;
  if (fit_late) plot.SetYFitFrom(o.window);
  if (log_size) {
    plot.SetYLogMagnitude();
    plot.SetNote(std::string("Log scale of the ") + (o.steps ? "steps" : "reward's size") +
                 ": the means span " + FormatTick(std::round(o.steps ? smallest : -largest)) +
                 " to " + FormatTick(std::round(o.steps ? largest : -smallest)) + ".");
  } else if (const Plot::Clipped cut = plot.ClippedLines(); cut.below + cut.above > 0) {
    std::string where;
    if (cut.below > 0) where = "lowest " + FormatTick(std::round(cut.lowest));
    if (cut.above > 0) {
      where += (where.empty() ? "" : ", ") + std::string("highest ") +
               FormatTick(std::round(cut.highest));
    }
    plot.SetNote("The y axis fits the means" +
                 (fit_late ? " from episode " + std::to_string(o.window) + " on" : std::string()) +
                 "; " + std::to_string(cut.below + cut.above) +
                 (cut.below + cut.above == 1 ? " line goes" : " lines go") + " beyond it (" +
                 where + ") and " + (cut.below + cut.above == 1 ? "is" : "are") +
                 " cut off there.");
  }
  return plot.Svg();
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

// The better ranked first.
bool RanksHigher(const Config* a, const Config* b) { return a->rank < b->rank; }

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

// How a report groups a sweep: its configurations, and the plots of learning curves with the
// configurations each draws. Holds pointers into itself and into the data: not copied or moved.
struct Layout {
  struct Facet {
    std::string title;  // "alpha = 0.5"; empty without facets
    std::vector<const Config*> all, drawn;
  };
  std::vector<std::string> swept;
  std::vector<Config> configs;
  std::string facet_key;  // empty: one set of curves
  std::vector<Facet> facets;
  ScoreMetric metric = ScoreMetric::kReward;
  std::vector<ConfigScore> scores;  // of every configuration, in the order tried
  std::map<int64_t, RunSummary> computed;  // summaries made here from episodes

  Layout(const ReportData& data, const ReportOptions& options) {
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
    metric = DefaultScoreMetric(data.jobs);
    scores = ScoreConfigurations(data.jobs, metric);
    std::map<std::string, size_t> rank;
    const std::vector<size_t> best_first = BestFirst(scores);
    for (size_t r = 0; r < best_first.size(); ++r) rank[scores[best_first[r]].params_json] = r;
    for (Config& c : configs) c.rank = rank.at(c.params_json);

    // One set of curves per value of the facet parameter, so a grid of dozens of configurations
    // does not crowd one plot: --facet-by's, or by default the first of two or more swept
    // parameters when it takes few values.
    facet_key = options.facet_by == "none" ? "" : options.facet_by;
    // Only a full grid: a search's configurations rarely share a value, and facets of one curve
    // each say less than one plot of them all.
    size_t grid_points = 1;
    for (const std::string& k : swept) grid_points *= DistinctValues(configs, k).size();
    if (options.facet_by.empty() && swept.size() >= 2 && grid_points == configs.size() &&
        DistinctValues(configs, swept[0]).size() <= kMaxFacets) {
      facet_key = swept[0];
    }
    if (std::find(swept.begin(), swept.end(), facet_key) == swept.end()) facet_key.clear();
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
  Layout(const Layout&) = delete;
  Layout& operator=(const Layout&) = delete;
};

// What the configurations are ranked by, as the page names it.
std::string ScoreWords(ScoreMetric metric) {
  return metric == ScoreMetric::kEval ? "greedy evaluation" : "final score";
}

constexpr const char* kStyle =
    "body{font-family:sans-serif;margin:24px auto;max-width:960px;color:#222}\n"
    "h1{font-size:22px}h2{font-size:17px;margin-top:28px}\n"
    "table{border-collapse:collapse;font-size:13px}th,td{padding:3px 8px;text-align:right;"
    "border-bottom:1px solid #ddd}th{background:#f4f4f4}td.l,th.l{text-align:left}\n"
    "p.note{color:#555;font-size:13px}td{white-space:nowrap}\n"
    "svg.plot{display:block;margin:8px 0;max-width:100%;height:auto}\n"
    "@media print{body{margin:0}svg.plot{page-break-inside:avoid}}\n";

// The page's head and the paragraph that says what the sweep is and how to read the plots.
std::string Introduction(const ReportData& data, const Layout& layout, int window) {
  const SweepCounts& sweep = data.sweep;
  std::string html =
      "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
      "<title>mcsweep: " +
      EscapeXml(sweep.name) + "</title>\n<style>\n" + kStyle + "</style></head><body>\n";
  html += "<h1>Sweep " + std::to_string(sweep.sweep_id) + ": " + EscapeXml(sweep.name) + "</h1>\n";
  html += "<p>" + EscapeXml(sweep.algorithm) + "; " + Plural(data.jobs.size(), "job") + " (" +
          std::to_string(sweep.done) + " done, " +
          (sweep.stopped > 0 ? std::to_string(sweep.stopped) + " stopped early by the scheduler, "
                             : std::string()) +
          (sweep.cancelled > 0 ? std::to_string(sweep.cancelled) + " cancelled, " : std::string()) +
          std::to_string(sweep.failed) + " failed, " +
          std::to_string(sweep.queued + sweep.running + sweep.paused) + " unfinished), " +
          Plural(layout.configs.size(), "configuration") + "; " +
          std::to_string(sweep.episodes_stored) + " episodes. Bold lines: the mean over seeds of " +
          "the moving average over " + std::to_string(window) +
          " episodes; shaded: its 95% confidence interval" +
          (std::isfinite(data.reward_min) && std::isfinite(data.reward_max)
               ? " (cut to the rewards an episode can have, " + FormatTick(data.reward_min) +
                     " to " + FormatTick(data.reward_max) + ")"
               : std::string()) +
          "; faint: each run" +
          (sweep.stopped > 0 ? std::string(", ending in a dot where the scheduler stopped it (a "
                                           "stopped run's final score is of its episodes before "
                                           "the stop)")
                             : std::string()) +
          ".</p>\n";
  return html;
}

// Per facet: the total reward, the zoom if asked for, the steps where the trainer has them.
std::string LearningCurves(const Layout& layout, const ReportOptions& options,
                           const ReportData& data) {
  const bool steps = data.steps_curves;
  std::string html = "<h2>Learning curves</h2>\n";
  for (const Layout::Facet& f : layout.facets) {
    const std::string suffix = f.title.empty() ? "" : ", " + f.title;
    if (f.drawn.size() < f.all.size()) {
      html +=
          "<p class=\"note\">" + (f.title.empty() ? "" : EscapeXml(f.title) + ": ") + "the " +
          std::to_string(f.drawn.size()) + " best of " + std::to_string(f.all.size()) +
          " configurations by " + ScoreWords(layout.metric) +
          " are drawn (--max-curves); the summary lists all.</p>\n";
    }
    html += CurvePlot(f.drawn, {.title = "Total reward per episode" + suffix,
                                .window = options.window,
                                .facet_key = layout.facet_key,
                                .reward_min = data.reward_min,
                                .reward_max = data.reward_max});
    if (options.zoom_from >= 0) {
      html += CurvePlot(f.drawn, {.title = "Moving average from episode " +
                                           std::to_string(options.zoom_from) + suffix,
                                  .each_run = false,
                                  .zoom_from = options.zoom_from,
                                  .window = options.window,
                                  .facet_key = layout.facet_key,
                                  .reward_min = data.reward_min,
                                  .reward_max = data.reward_max});
    }
    if (steps) {
      html += CurvePlot(f.drawn, {.title = "Steps per episode" + suffix,
                                  .steps = true,
                                  .each_run = false,
                                  .facet_key = layout.facet_key});
    }
  }
  return html;
}

// One row of the summary table.
std::string SummaryRow(const Config& c, const std::vector<std::string>& swept) {
  std::map<std::string, int> statuses;
  for (const JobResult* j : c.jobs) {
    // Where its scheduler stopped it: the score is of the episodes before that.
    ++statuses[j->status == JobStatus::kStopped ? "stopped at " + std::to_string(j->episodes)
                                                : std::string(JobStatusName(j->status))];
  }
  std::string status;
  for (const auto& [s, n] : statuses) {
    status += (status.empty() ? "" : ", ") + std::to_string(n) + " " + s;
  }
  std::string html = "<tr>";
  for (const std::string& k : swept) {
    // A shortened number keeps its exact value on hover.
    const std::string& exact = SweptValue(c, k);
    const std::string shown = Display(exact);
    html += (shown == exact ? std::string("<td class=\"l\">")
                            : "<td class=\"l\" title=\"" + EscapeXml(exact) + "\">") +
            EscapeXml(shown) + "</td>";
  }
  html += "<td>" + std::to_string(c.summaries.size()) + "</td><td>" + Fixed(c.final_score.mean, 1) +
          "</td><td>" +
          (c.final_score.n > 1 ? "&plusmn; " + Fixed(c.final_score.half_width, 1) : "&mdash;") +
          "</td><td>" +
          (std::isnan(c.goal_share) ? "&mdash;" : Fixed(100 * c.goal_share, 0) + "%") +
          "</td><td>" + Fixed(c.first_goal, 0) +
          (c.seeds_without_goal > 0
               ? " (" + Plural(c.seeds_without_goal, "seed") + " never)"
               : "") +
          "</td><td>" + Fixed(c.eval, 1) + "</td><td>" + Fixed(c.seconds, 2) +
          " s</td><td class=\"l\">" + EscapeXml(status) + "</td></tr>\n";
  return html;
}

// Every configuration, best final score first.
std::string SummaryTable(const Layout& layout, int window) {
  std::vector<const Config*> order;
  for (const Config& c : layout.configs) order.push_back(&c);
  std::stable_sort(order.begin(), order.end(), RanksHigher);
  std::string html = "<h2>Summary, best " + ScoreWords(layout.metric) +
                     " first</h2>\n<table>\n<tr>";
  for (const std::string& k : layout.swept) html += "<th class=\"l\">" + EscapeXml(k) + "</th>";
  html += "<th>seeds</th><th>final score (last " + std::to_string(window) +
          ")</th><th>95% CI</th><th>reached goal (last " + std::to_string(window) +
          ")</th><th>first goal episode</th><th>greedy eval</th><th>wall time per run</th>"
          "<th class=\"l\">status</th></tr>\n";
  for (const Config* c : order) html += SummaryRow(*c, layout.swept);
  return html + "</table>\n";
}

// The final score of every configuration against swept parameter `k`.
std::string SensitivityPlot(const Layout& layout, const std::string& k,
                            const ReportOptions& options, const ReportData& data) {
  const std::vector<std::string>& swept = layout.swept;
  const std::vector<Config>& configs = layout.configs;
  const std::vector<std::string> values = DistinctValues(configs, k);
  const bool numeric = std::all_of(values.begin(), values.end(),
                                   [](const std::string& v) { return ParseDouble(v).has_value(); });
  // A log_uniform draw or a grid like 1e-4, 1e-3, 1e-2: a log axis, or all but the largest
  // values crowd at its left edge.
  std::vector<double> numbers;
  for (const std::string& v : values) numbers.push_back(ParseDouble(v).value_or(NAN));
  const bool positive = std::all_of(numbers.begin(), numbers.end(), [](double v) { return v > 0; });
  const bool log_x =
      numeric && (data.log_params ? positive && std::count(data.log_params->begin(),
                                                           data.log_params->end(), k) > 0
                                  : ValuesSpanDecades(numbers));
  Plot plot("Final score against " + k, log_x ? k + " (log scale)" : k,
            "final score (last " + std::to_string(options.window) + ")");
  if (log_x) plot.SetXLog();
  // Scores over decades, all <= -1 (configurations that never reach the goal beside ones that
  // do): a log axis of their size, as for the curves.
  std::vector<double> scores;
  for (const Config& c : configs) scores.push_back(c.final_score.mean);
  double smallest = 0, largest = 0;
  if (SpansDecades(scores, false, &smallest, &largest)) {
    plot.SetYLogMagnitude();
    plot.SetNote("Log scale of the score's size.");
  }
  if (!numeric) {
    std::vector<std::string> shown;
    for (const std::string& v : values) shown.push_back(Display(v));
    plot.SetXCategories(shown);
  }
  // With more swept parameters, the points are coloured by another one (the second when this
  // is the first, else the first) and set side by side, so those at one x can be told apart.
  std::string by;
  if (swept.size() >= 2) by = k == swept[0] ? swept[1] : swept[0];
  const std::vector<std::string> by_values =
      by.empty() ? std::vector<std::string>{} : DistinctValues(configs, by);
  if (by_values.size() > kMaxFacets) by.clear();
  std::vector<bool> named(by_values.size(), false);
  // One swept parameter: the colours of the curves, while they are all drawn.
  const bool one_colour_each =
      swept.size() == 1 && configs.size() <= static_cast<size_t>(options.max_curves);
  for (size_t i = 0; i < configs.size(); ++i) {
    const Config& c = configs[i];
    const std::string v = SweptValue(c, k);
    const double x = numeric ? *ParseDouble(v) : static_cast<double>(IndexOf(values, v));
    const std::string tooltip =
        c.label + ": " + Plain(c.final_score.mean, 1) +
        (c.final_score.n > 1 ? " ± " + Plain(c.final_score.half_width, 1) : "") + " over " +
        Plural(c.summaries.size(), "seed");
    // The interval cut to the scores an episode can have.
    const double lo =
        std::clamp(c.final_score.mean - c.final_score.half_width, data.reward_min, data.reward_max);
    const double hi =
        std::clamp(c.final_score.mean + c.final_score.half_width, data.reward_min, data.reward_max);
    if (by.empty()) {
      plot.AddInterval(x, c.final_score.mean, lo, hi,
                       one_colour_each ? PaletteColor(i) : PaletteColor(0), "", 0, tooltip);
      continue;
    }
    const std::string w = SweptValue(c, by);
    const size_t j = IndexOf(by_values, w);
    const double offset = (static_cast<double>(j) - (by_values.size() - 1) / 2.0) * 6.0;
    plot.AddInterval(x, c.final_score.mean, lo, hi, PaletteColor(j),
                     named[j] ? "" : by + " = " + Display(w), offset, tooltip);
    named[j] = true;
  }
  return plot.Svg();
}

}  // namespace

RunSummary SummariseRun(const std::vector<EpisodeResult>& run, int window) {
  RunSummary r;
  r.episodes = static_cast<int64_t>(run.size());
  for (const EpisodeResult& e : run) {
    if (e.reached_goal && std::isnan(r.first_goal)) r.first_goal = static_cast<double>(e.episode);
    if (!std::isnan(e.eval_reward)) r.last_eval = e.eval_reward;
    r.seconds += e.seconds;
  }
  const size_t from = run.size() > static_cast<size_t>(window) ? run.size() - window : 0;
  double tail = 0;
  for (size_t i = from; i < run.size(); ++i) {
    tail += run[i].total_reward;
    r.tail_goals += run[i].reached_goal ? 1 : 0;
  }
  r.tail = static_cast<int64_t>(run.size() - from);
  if (r.tail > 0) r.final_score = tail / static_cast<double>(r.tail);
  return r;
}

std::vector<int64_t> JobsToDraw(const ReportData& data, const ReportOptions& options) {
  const Layout layout(data, options);
  std::vector<int64_t> ids;
  for (const Layout::Facet& f : layout.facets) {
    for (const Config* c : f.drawn) {
      for (const JobResult* j : c->jobs) ids.push_back(j->job_id);
    }
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

Status LoadRuns(const EpisodeReader& read, const ReportOptions& options, size_t keep_rows,
                ReportData* data) {
  size_t kept = 0;
  for (const JobResult& job : data->jobs) {
    auto rows = read(job.job_id);
    if (!rows.ok()) return rows.status();
    data->summaries[job.job_id] = SummariseRun(*rows, options.window);
    if (kept + rows->size() <= keep_rows) {
      kept += rows->size();
      data->episodes[job.job_id] = std::move(rows).value();
    }
  }
  const std::vector<int64_t> drawn = JobsToDraw(*data, options);
  for (auto it = data->episodes.begin(); it != data->episodes.end();) {
    it = std::binary_search(drawn.begin(), drawn.end(), it->first) ? std::next(it)
                                                                   : data->episodes.erase(it);
  }
  for (const int64_t job : drawn) {
    if (data->episodes.count(job) > 0) continue;
    auto rows = read(job);
    if (!rows.ok()) return rows.status();
    data->episodes[job] = std::move(rows).value();
  }
  return Status::Ok();
}

// A search's optimisation history and its parameters' importance (client/report/importance.h),
// for sweeps of at least 5 configurations.
std::string SearchSection(const ReportData& data, const Layout& layout) {
  const bool by_eval = layout.metric == ScoreMetric::kEval;
  const std::vector<ConfigScore> configs = OnlyScored(layout.scores);
  if (configs.size() < 5 || layout.swept.empty()) return "";
  const std::vector<double> best = BestSoFar(configs);
  Plot plot("Score of each configuration in the order tried, and the best so far", "configuration",
            "score");
  std::vector<double> x;
  for (size_t i = 0; i < configs.size(); ++i) {
    x.push_back(static_cast<double>(i + 1));
    plot.AddPoint(x.back(), configs[i].score, 0, PaletteColor(configs[i].stopped ? 1 : 0), "", 0,
                  "configuration " + std::to_string(i + 1) + " (job " +
                      std::to_string(configs[i].first_job) + "): " + Plain(configs[i].score, 1) +
                      (configs[i].stopped ? ", stopped early" : ""));
  }
  plot.AddLine(x, best, PaletteColor(0), 2.0, 1.0, "best so far");
  std::vector<double> scores;
  for (const ConfigScore& c : configs) scores.push_back(c.score);
  if (double smallest = 0, largest = 0; SpansDecades(scores, false, &smallest, &largest)) {
    plot.SetYLogMagnitude();
    plot.SetNote("Log scale of the score's size.");
  }
  std::string html =
      "<h2>Search</h2>\n" + plot.Svg() +
      "<p class=\"note\">A configuration's score: its " +
      std::string(by_eval ? "last greedy evaluation" : "final score") + " in the summary table" +
      std::string(data.sweep.stopped > 0 ? " (orange: stopped early, scored where it stopped)"
                                         : "") +
      ". Importance: the share of the scores' variance between groups of "
      "configurations with the same value of the parameter (eta squared; numeric "
      "values in equal-count bins), each parameter on its own.</p>\n"
      "<table>\n<tr><th class=\"l\">parameter</th><th>importance</th>"
      "<th>groups</th></tr>\n";
  for (const Importance& i : ParameterImportance(configs, layout.swept)) {
    html += "<tr><td class=\"l\">" + EscapeXml(i.parameter) + "</td><td>" +
            Fixed(i.eta_squared, 3) + "</td><td>" + std::to_string(i.groups) + "</td></tr>\n";
  }
  return html + "</table>\n";
}

std::string BuildReport(const ReportData& data, const ReportOptions& options) {
  Layout layout(data, options);
  std::set<const Config*> drawn;
  for (const Layout::Facet& f : layout.facets) drawn.insert(f.drawn.begin(), f.drawn.end());
  for (Config& c : layout.configs) {
    if (drawn.count(&c) > 0) SummariseCurves(c, options.window);
  }
  std::string html = Introduction(data, layout, options.window);
  html += LearningCurves(layout, options, data);
  html += SummaryTable(layout, options.window);
  if (!layout.swept.empty()) html += "<h2>Sensitivity</h2>\n";
  for (const std::string& k : layout.swept) html += SensitivityPlot(layout, k, options, data);
  html += SearchSection(data, layout);
  html += "<p style=\"color:#777;font-size:12px\">Made by mcsweep report.</p>\n</body></html>\n";
  return html;
}

}  // namespace mcsweep
