// The report's parallel coordinates: one axis per swept parameter and one for the score, a line
// per scored configuration, as the dashboard draws them (client/dashboard/page.html).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "client/report/layout.h"
#include "client/report/svg_plot.h"
#include "common/params.h"
#include "common/sweep_spec.h"
#include "common/text.h"

namespace mcsweep::report_page {
namespace {

// One vertical axis: where a configuration's value sits on it (0 bottom .. 1 top), and labels.
struct Axis {
  std::string name;
  bool log = false;
  std::vector<double> position;                       // per configuration
  std::vector<std::pair<double, std::string>> ticks;  // (position, label)
};

Axis ParameterAxis(const std::string& k, const std::vector<ConfigScore>& configs,
                   const ReportData& data) {
  Axis axis;
  axis.name = k;
  std::vector<std::string> text;
  std::vector<double> number;
  for (const ConfigScore& c : configs) {
    text.push_back(ParamText(c.params_json, k));
    number.push_back(ParseDouble(text.back()).value_or(NAN));
  }
  const bool numeric =
      std::none_of(number.begin(), number.end(), [](double v) { return std::isnan(v); });
  if (!numeric) {  // categories, evenly spaced in the order first seen
    std::vector<std::string> seen;
    for (const std::string& t : text) {
      if (std::find(seen.begin(), seen.end(), t) == seen.end()) seen.push_back(t);
    }
    const auto at = [&](size_t i) {
      return seen.size() > 1 ? double(i) / double(seen.size() - 1) : 0.5;
    };
    for (const std::string& t : text) {
      axis.position.push_back(
          at(static_cast<size_t>(std::find(seen.begin(), seen.end(), t) - seen.begin())));
    }
    for (size_t i = 0; i < seen.size(); ++i) axis.ticks.push_back({at(i), Display(seen[i])});
    return axis;
  }
  const bool positive = std::all_of(number.begin(), number.end(), [](double v) { return v > 0; });
  axis.log = positive &&
             (data.log_params ? std::count(data.log_params->begin(), data.log_params->end(), k) > 0
                              : ValuesSpanDecades(number));
  const auto f = [&](double v) { return axis.log ? std::log10(v) : v; };
  const auto [lo, hi] = std::minmax_element(number.begin(), number.end());
  const double a = f(*lo), b = f(*hi);
  for (const double v : number) axis.position.push_back(b > a ? (f(v) - a) / (b - a) : 0.5);
  axis.ticks = {{b > a ? 0.0 : 0.5, ShortNumber(*lo)}};
  if (b > a) axis.ticks.push_back({1.0, ShortNumber(*hi)});
  return axis;
}

// Mid grey for the worst score to blue for the best, as the dashboard colours them: the worst
// still shows on white (a contrast of 3.3 to 1).
std::string ScoreColour(double t) {
  const auto c = [&](int from, int to) {
    return static_cast<int>(std::lround(from + (to - from) * t));
  };
  return fmt::format("rgb({},{},{})", c(140, 34), c(140, 85), c(140, 170));
}

}  // namespace

std::string ParallelCoordinates(const Layout& layout, const ReportData& data) {
  const std::vector<ConfigScore> configs = OnlyScored(layout.scores);
  if (configs.size() < 2 || layout.swept.empty()) return "";
  std::vector<Axis> axes;
  for (const std::string& k : layout.swept) axes.push_back(ParameterAxis(k, configs, data));
  Axis score;
  score.name = "score";
  double lo = INFINITY, hi = -INFINITY;
  for (const ConfigScore& c : configs) lo = std::min(lo, c.score), hi = std::max(hi, c.score);
  for (const ConfigScore& c : configs)
    score.position.push_back(hi > lo ? (c.score - lo) / (hi - lo) : 1.0);
  score.ticks = {{0.0, FormatTick(lo, 1)}, {1.0, FormatTick(hi, 1)}};
  axes.push_back(score);
  constexpr double kWidth = 900, kHeight = 320, kTop = 36, kBottom = 24, kLeft = 50, kRight = 80;
  const auto x = [&](size_t i) {
    return kLeft + double(i) * (kWidth - kLeft - kRight) / double(axes.size() - 1);
  };
  const auto y = [&](double p) { return kHeight - kBottom - p * (kHeight - kTop - kBottom); };
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n",
      kWidth, kHeight, kWidth, kHeight);
  // The worst first, so that the best lie on top.
  std::vector<size_t> order(configs.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return configs[a].score < configs[b].score; });
  for (const size_t i : order) {
    const double t = score.position[i];
    std::string points;
    for (size_t j = 0; j < axes.size(); ++j)
      points += fmt::format("{:.1f},{:.1f} ", x(j), y(axes[j].position[i]));
    points.pop_back();
    svg += fmt::format(
        "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" opacity=\"0.8\"{}>"
        "<title>{}</title></polyline>\n",
        points, ScoreColour(t), t > 0.9 ? 2 : 1,
        configs[i].stopped ? " stroke-dasharray=\"4 3\"" : "",
        EscapeXml("job " + std::to_string(configs[i].first_job) + ": " +
                  Plain(configs[i].score, 1) + (configs[i].stopped ? ", stopped early" : "")));
  }
  for (size_t j = 0; j < axes.size(); ++j) {
    svg += fmt::format(
        "<line x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"{1:.1f}\" y2=\"{2:.1f}\" stroke=\"#333\"/>\n",
        x(j), y(0), y(1));
    svg += fmt::format(
        "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\" font-size=\"12\">{}</text>\n", x(j),
        kTop - 14, EscapeXml(axes[j].name + (axes[j].log ? " (log)" : "")));
    for (const auto& [p, label] : axes[j].ticks) {
      svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n", x(j) + 4, y(p) + 4,
                         EscapeXml(label));
    }
  }
  svg += "</svg>\n";
  return "<h2>Parameters and score</h2>\n" + svg +
         "<p class=\"note\">A line per configuration through its value of each swept parameter "
         "and its score (" +
         ScoreWords(layout.objective) +
         "), darker blue the better; dashed: stopped early, scored where it stopped. Log axes for "
         "the parameters the sweep file draws log-uniformly or whose values span decades.</p>\n";
}

}  // namespace mcsweep::report_page
