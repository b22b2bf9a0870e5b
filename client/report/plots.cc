// The report's plots: learning curves per facet, and each configuration's final score against
// each swept parameter.
#include <algorithm>
#include <cmath>
#include <set>

#include "client/report/layout.h"
#include "client/report/stats.h"
#include "client/report/svg_plot.h"
#include "common/params.h"
#include "common/sweep_spec.h"
#include "common/text.h"

namespace mcsweep::report_page {
namespace {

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

// The metric names a program's runs report, sorted.
std::vector<std::string> MetricNames(const std::vector<const Config*>& configs) {
  std::set<std::string> names;
  for (const Config* c : configs) {
    for (const std::vector<EpisodeResult>* run : c->runs) {
      for (const EpisodeResult& e : *run) {
        for (const auto& [name, value] : e.metrics) names.insert(name);
      }
    }
  }
  return {names.begin(), names.end()};
}

// A program's metric `name` per episode: for each configuration the mean over its runs of the
// metric's moving average (episodes without it left out).
std::string MetricPlot(const std::vector<const Config*>& configs, const std::string& name,
                       const std::string& suffix, int window, const std::string& facet_key) {
  Plot plot(name + " per episode" + suffix + " (the program's metric)", "episode", name);
  for (size_t i = 0; i < configs.size(); ++i) {
    const Config& c = *configs[i];
    std::vector<std::vector<double>> runs;
    for (const std::vector<EpisodeResult>* run : c.runs) {
      std::vector<double> values;
      for (const EpisodeResult& e : *run) {
        for (const auto& [n, v] : e.metrics) {
          if (n == name) values.push_back(v);
        }
      }
      runs.push_back(MovingAverage(values, window));
    }
    std::vector<double> x, mean;
    for (size_t k = 0;; ++k) {
      std::vector<double> at;
      for (const std::vector<double>& r : runs) {
        if (k < r.size()) at.push_back(r[k]);
      }
      if (at.empty()) break;
      x.push_back(static_cast<double>(k));
      mean.push_back(Mean95(at).mean);
    }
    if (x.empty()) continue;
    const std::string legend = LabelWithout(c, facet_key);
    plot.AddLine(x, mean, PaletteColor(i), 2.0, 1.0, legend.empty() ? c.label : legend,
                 c.label + ": mean of " + Plural(runs.size(), "run") + ", " + name + " " +
                     Plain(mean.back(), 3) + " at the end");
  }
  return plot.Svg();
}

}  // namespace

// Per facet: the total reward, the zoom if asked for, the steps where the trainer has them.
std::string LearningCurves(const Layout& layout, const ReportOptions& options,
                           const ReportData& data) {
  const bool steps = data.steps_curves;
  std::string html = "<h2>Learning curves</h2>\n";
  for (const Layout::Facet& f : layout.facets) {
    const std::string suffix = f.title.empty() ? "" : ", " + f.title;
    if (f.drawn.size() < f.all.size()) {
      html += "<p class=\"note\">" + (f.title.empty() ? "" : EscapeXml(f.title) + ": ") + "the " +
              std::to_string(f.drawn.size()) + " best of " + std::to_string(f.all.size()) +
              " configurations by " + ScoreWords(layout.objective) +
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
    // A program's named metrics, a plot each.
    for (const std::string& name : MetricNames(f.drawn)) {
      html += MetricPlot(f.drawn, name, suffix, options.window, layout.facet_key);
    }
  }
  return html;
}

// The final score of every configuration against swept parameter `k`.
std::string SensitivityPlot(const Layout& layout, const std::string& k,
                            const ReportOptions& options, const ReportData& data) {
  const std::vector<std::string>& swept = layout.swept;
  const std::vector<Config>& configs = layout.configs;
  // The configurations that have the parameter (a conditional one exists in some): theirs only.
  std::vector<std::string> values = DistinctValues(configs, k);
  values.erase(std::remove(values.begin(), values.end(), std::string()), values.end());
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
            ScoreHeader(layout.objective));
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
    if (v.empty()) continue;  // it has no such parameter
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

}  // namespace mcsweep::report_page
