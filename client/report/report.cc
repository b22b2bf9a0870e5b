#include "client/report/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "client/report/importance.h"
#include "client/report/layout.h"
#include "client/report/lineage_plot.h"
#include "client/report/svg_plot.h"
#include "common/program_params.h"
#include "common/score.h"
#include "common/text.h"

namespace mcsweep {
namespace {

constexpr size_t kOrange = 3;  // PaletteColor(3): stopped runs in the search's plot

using report_page::Config;
using report_page::Display;
using report_page::Fixed;
using report_page::LabelWithout;
using report_page::Layout;
using report_page::Plain;
using report_page::RanksHigher;
using report_page::ScoreHeader;
using report_page::ScoreWords;
using report_page::SpansDecades;
using report_page::SweptValue;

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
          Plural(layout.configs.size(), layout.unit) + "; " +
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

// One row of the summary table; `goals`: with the goal and greedy-evaluation columns (a built-in
// trainer's; a user's program has neither).
// `score` and `half_width`: its score and interval's half-width as the table prints them.
std::string SummaryRow(const Config& c, const std::vector<std::string>& swept, bool goals,
                       const std::string& score, const std::string& half_width, bool member) {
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
  if (member) html += "<td class=\"l\">" + EscapeXml(c.label) + "</td>";
  for (const std::string& k : swept) {
    // A shortened number keeps its exact value on hover.
    const std::string& exact = SweptValue(c, k);
    const std::string shown = Display(exact);
    html += (shown == exact ? std::string("<td class=\"l\">")
                            : "<td class=\"l\" title=\"" + EscapeXml(exact) + "\">") +
            EscapeXml(shown) + "</td>";
  }
  html += "<td>" + std::to_string(c.summaries.size()) + "</td><td>" +
          (score.empty() ? "&mdash;" : score) + "</td><td>" +
          (c.final_score.n > 1 ? "&plusmn; " + half_width : "&mdash;") + "</td><td>";
  if (goals) {
    html +=
        (std::isnan(c.goal_share) ? "&mdash;" : Fixed(100 * c.goal_share, 0) + "%") + "</td><td>" +
        Fixed(c.first_goal, 0) +
        (c.seeds_without_goal > 0 ? " (" + Plural(c.seeds_without_goal, "seed") + " never)" : "") +
        "</td><td>" + Fixed(c.eval, 1) + "</td><td>";
  }
  html += Fixed(c.seconds, 2) + " s</td><td class=\"l\">" + EscapeXml(status) + "</td></tr>\n";
  return html;
}

// Every configuration, best first by the one rule (common/score.h), which the heading states.
std::string SummaryTable(const Layout& layout, int window, bool goals) {
  std::vector<const Config*> order;
  for (const Config& c : layout.configs) order.push_back(&c);
  std::stable_sort(order.begin(), order.end(), RanksHigher);
  std::string html = "<h2>Summary</h2>\n<p class=\"note\">" +
                     std::string(layout.pbt ? "Members " : "Configurations ") +
                     EscapeXml(RankingRule(layout.objective)) + "." +
                     (layout.pbt ? " A member's parameters here are its last generation's; each "
                                   "generation's are in its lineage (mcsweep results --lineage)."
                                 : "") +
                     "</p>\n<table>\n<tr>";
  if (layout.pbt) html += "<th class=\"l\">member</th>";
  for (const std::string& k : layout.swept) {
    html += "<th class=\"l\">" + EscapeXml(k) + (layout.pbt ? " (last)" : "") + "</th>";
  }
  html += "<th>seeds</th><th>" + EscapeXml(ScoreHeader(layout.objective)) + "</th><th>95% CI</th>";
  if (goals) {
    html += "<th>reached goal (last " + std::to_string(window) +
            ")</th><th>first goal episode</th><th>greedy eval</th>";
  }
  html += "<th>wall time per run</th><th class=\"l\">status</th></tr>\n";
  std::vector<double> scores, widths;
  for (const Config* c : order) {
    scores.push_back(c->final_score.mean);
    widths.push_back(c->final_score.half_width);
  }
  const std::vector<std::string> score_cells = FormatScores(scores);
  for (size_t i = 0; i < order.size(); ++i) {
    // The half-width to its score's decimals.
    const size_t point = score_cells[i].find('.');
    const int decimals =
        point == std::string::npos ? 1 : static_cast<int>(score_cells[i].size() - point - 1);
    html += SummaryRow(*order[i], layout.swept, goals, score_cells[i], Fixed(widths[i], decimals),
                       layout.pbt);
  }
  return html + "</table>\n";
}

// The score of each configuration in the order tried, and the best so far, as one plot.
std::string HistoryPlot(const std::vector<ConfigScore>& configs) {
  const std::vector<double> best = BestSoFar(configs);
  Plot plot("Score of each configuration in the order tried, and the best so far", "configuration",
            "score");
  std::vector<double> x;
  for (size_t i = 0; i < configs.size(); ++i) {
    x.push_back(static_cast<double>(i + 1));
    plot.AddPoint(
        x.back(), configs[i].score, 0, PaletteColor(configs[i].stopped ? kOrange : 0), "", 0,
        "configuration " + std::to_string(i + 1) + " (job " + std::to_string(configs[i].first_job) +
            "): " + Plain(configs[i].score, 1) + (configs[i].stopped ? ", stopped early" : ""));
  }
  plot.AddLine(x, best, PaletteColor(0), 2.0, 1.0, "best so far");
  std::vector<double> scores;
  for (const ConfigScore& c : configs) scores.push_back(c.score);
  if (double smallest = 0, largest = 0; SpansDecades(scores, false, &smallest, &largest)) {
    plot.SetYLogMagnitude();
    plot.SetNote("Log scale of the score's size.");
  }
  return plot.Svg();
}

// A search's optimisation history (random or TPE: the order tried means something; a grid's does
// not) and, for any sweep of at least 5 configurations, its parameters' importance
// (client/report/importance.h).
std::string SearchSection(const ReportData& data, const Layout& layout) {
  const std::vector<ConfigScore> configs = OnlyScored(layout.scores);
  if (configs.size() < 5 || layout.swept.empty()) return "";
  const bool search = data.search.has_value() ? *data.search : !layout.full_grid;
  std::string html = search ? "<h2>Search</h2>\n" + HistoryPlot(configs) : "<h2>Importance</h2>\n";
  html += "<p class=\"note\">";
  if (search) {
    html += "A configuration's score: its " + EscapeXml(ScoreWords(layout.objective)) +
            " in the summary table" +
            std::string(data.sweep.stopped > 0 ? " (orange: stopped early, scored where it stopped)"
                                               : "") +
            ". ";
  }
  html +=
      "Importance: the share of the scores' variance between groups of "
      "configurations with the same value of the parameter (eta squared; numeric "
      "values in equal-count bins where they rarely repeat), each parameter on its own.</p>\n"
      "<table>\n<tr><th class=\"l\">parameter</th><th>importance</th>"
      "<th>groups</th></tr>\n";
  for (const Importance& i : ParameterImportance(configs, layout.swept)) {
    html += "<tr><td class=\"l\">" + EscapeXml(i.parameter) + "</td><td>" +
            Fixed(i.eta_squared, 3) + "</td><td>" + std::to_string(i.groups) + "</td></tr>\n";
  }
  return html + "</table>\n";
}

}  // namespace

// Several objectives: the first two against each other, a point per configuration scored under
// both (its tooltip its parameters and its pick), the Pareto front (results --pareto's front
// 0) joined; "" for a sweep of one objective.
std::string FrontSection(const ReportData& data, const Layout& layout) {
  if (data.objectives.size() < 2) return "";
  const Objective& x = data.objectives[0];
  const Objective& y = data.objectives[1];
  const std::vector<ParetoConfig> fronts = ParetoFronts(data.jobs, data.objectives);
  Plot plot("The objectives against each other: the Pareto front joined",
            x.Column() + " (" + std::string(x.Mode()) + ")",
            y.Column() + " (" + std::string(y.Mode()) + ")");
  std::vector<std::pair<double, double>> front;
  int pick = 0;
  for (const ParetoConfig& p : fronts) {
    if (std::isnan(p.scores[0]) || std::isnan(p.scores[1])) continue;
    const bool on_front = p.front == 0;
    std::string label = LabelWithout(
        *std::find_if(layout.configs.begin(), layout.configs.end(),
                      [&](const Config& c) { return c.params_json == p.config.params_json; }),
        "");
    label += ": " + x.Column() + " " + FormatScore(p.scores[0]) + ", " + y.Column() + " " +
             FormatScore(p.scores[1]) +
             (on_front ? " (front; mcsweep best --pick " + std::to_string(++pick) + ")"
                       : " (front " + std::to_string(p.front) + ")");
    plot.AddPoint(p.scores[0], p.scores[1], 0, PaletteColor(on_front ? 0 : 6), "", 0, label);
    if (on_front) front.emplace_back(p.scores[0], p.scores[1]);
  }
  std::sort(front.begin(), front.end());
  std::vector<double> fx, fy;
  for (const auto& [a, b] : front) fx.push_back(a), fy.push_back(b);
  if (fx.size() >= 2) plot.AddLine(fx, fy, PaletteColor(0), 1.5, 0.8, "Pareto front");
  plot.SetNote(std::to_string(front.size()) + " of " + std::to_string(fronts.size()) +
               " configurations on the front (blue): no other is better in one objective and at "
               "least as good in the other. Hover a point for its configuration.");
  return "<h2>Objectives</h2>\n" + plot.Svg();
}

// The best configuration's agent: an episode and its policy and value maps, drawn by the agent
// view's script (inline, like everything in the report).
std::string AgentSection(const ReportData& data) {
  if (data.agent_view_data.empty()) return "";
  return "<h2>The best " + std::string(data.lineage.empty() ? "configuration" : "member") +
         "'s agent</h2>\n<p>" + EscapeXml(data.agent_caption) +
         "</p>\n<div id=\"agent\"></div>\n<script>\n" + data.agent_view_js +
         "\n</script>\n<script>\nwindow.mcsweep = mcsweepAgentView(document.getElementById("
         "\"agent\"), " +
         data.agent_view_data + ");\n</script>\n";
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
  html += SummaryTable(layout, options.window, data.sweep.algorithm != kProgramAlgorithm);
  if (layout.pbt) {
    // A member's score follows from every generation's parameters, not from its last ones: no
    // plot of score against them (nor their importance) says anything true.
    html +=
        "<h2>Sensitivity</h2>\n<p class=\"note\">None drawn: a member of population-based "
        "training is trained by a schedule of parameters, each generation's, so its score "
        "against its last parameters would say nothing of them. The lineage below shows who "
        "took whose state; mcsweep replay JOB writes a member's schedule.</p>\n";
  } else {
    if (!layout.swept.empty()) html += "<h2>Sensitivity</h2>\n";
    for (const std::string& k : layout.swept) html += SensitivityPlot(layout, k, options, data);
    html += ParallelCoordinates(layout, data);
    html += SearchSection(data, layout);
  }
  html += FrontSection(data, layout);
  html += LineageSection(data.lineage, data.jobs, layout.objective);
  html += AgentSection(data);
  html += "<p style=\"color:#777;font-size:12px\">Made by mcsweep report.</p>\n</body></html>\n";
  return html;
}

}  // namespace mcsweep
