#include "common/objective.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <utility>

#include "common/text.h"

namespace mcsweep {

std::string Objective::MetricName() const {
  return kind == Kind::kMetric ? metric : std::string(KindName(kind));
}

std::string Objective::Column() const {
  if (kind == Kind::kEval || kind == Kind::kEnvSteps) return std::string(KindName(kind));
  if (window == 100 && kind == Kind::kReward) return "final_ma100";
  if (window == 100 && kind == Kind::kMetric) return "final_" + metric;
  return MetricName() + "_ma" + std::to_string(window);
}

std::string Objective::OverSeedsName() const {
  switch (over_seeds) {
    case OverSeeds::kMedian:
      return "median";
    case OverSeeds::kMin:
      return "min";
    case OverSeeds::kQuantile:
      return "quantile(" + FormatDouble(quantile) + ")";
    case OverSeeds::kMean:
      break;
  }
  return "mean";
}

double Objective::OverSeedsOf(std::vector<double> values) const {
  if (over_seeds == OverSeeds::kMean) {
    double sum = 0;
    for (const double v : values) sum += v;
    return sum / static_cast<double>(values.size());
  }
  // Worst first: a low quantile is the seeds that go worst, whichever way is better.
  for (double& v : values) v = Oriented(v);
  std::sort(values.begin(), values.end());
  const double q = over_seeds == OverSeeds::kMin      ? 0.0
                   : over_seeds == OverSeeds::kMedian ? 0.5
                                                      : quantile;
  // Linear between the two nearest (numpy's default, Hyndman and Fan's type 7).
  const double h = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, values.size() - 1);
  const double value = values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
  return Oriented(value);
}

bool Objective::operator==(const Objective& o) const {
  return kind == o.kind && metric == o.metric && minimize == o.minimize && window == o.window &&
         over_seeds == o.over_seeds &&
         (over_seeds != OverSeeds::kQuantile || quantile == o.quantile);
}

Objective ObjectiveOf(Objective::Kind kind, std::string metric, bool minimize) {
  Objective o;
  o.kind = kind;
  o.metric = std::move(metric);
  o.minimize = minimize;
  return o;
}

std::string JobValueWords(const Objective& objective) {
  if (objective.kind == Objective::Kind::kEval) return "each job's last greedy evaluation";
  if (objective.kind == Objective::Kind::kEnvSteps) {
    return "each job's environment steps in all its episodes";
  }
  return "each job's mean " + objective.MetricName() + " of its last " +
         std::to_string(objective.window) + " episodes";
}

std::string RankingRule(const Objective& objective) {
  return "ranked by " + objective.OverSeedsName() + " " + objective.Column() + " over seeds" +
         (objective.minimize ? ", lowest first" : "") + " (" + JobValueWords(objective) +
         "); stopped or unfinished configurations after finished ones";
}

std::optional<Objective> WithOverSeeds(Objective objective, std::string_view text) {
  static const std::pair<std::string_view, Objective::OverSeeds> kNames[] = {
      {"mean", Objective::OverSeeds::kMean},
      {"median", Objective::OverSeeds::kMedian},
      {"min", Objective::OverSeeds::kMin}};
  for (const auto& [name, value] : kNames) {
    if (text == name) {
      objective.over_seeds = value;
      return objective;
    }
  }
  constexpr std::string_view kOpen = "quantile(";
  if (text.size() <= kOpen.size() + 1 || text.substr(0, kOpen.size()) != kOpen ||
      text.back() != ')') {
    return std::nullopt;
  }
  const std::optional<double> q =
      ParseDouble(std::string(text.substr(kOpen.size(), text.size() - kOpen.size() - 1)));
  if (!q || !(*q >= 0 && *q <= 1)) return std::nullopt;
  objective.over_seeds = Objective::OverSeeds::kQuantile;
  objective.quantile = *q + 0.0;  // -0 is 0
  return objective;
}

std::string_view KindName(Objective::Kind kind) {
  switch (kind) {
    case Objective::Kind::kEval:
      return "eval";
    case Objective::Kind::kSteps:
      return "steps";
    case Objective::Kind::kMetric:
      return "metric";
    case Objective::Kind::kEnvSteps:
      return "env_steps";
    case Objective::Kind::kReward:
      break;
  }
  return "reward";
}

std::optional<Objective::Kind> KindFromName(std::string_view name) {
  for (const Objective::Kind k :
       {Objective::Kind::kReward, Objective::Kind::kEval, Objective::Kind::kSteps,
        Objective::Kind::kMetric, Objective::Kind::kEnvSteps}) {
    if (KindName(k) == name) return k;
  }
  return std::nullopt;
}

}  // namespace mcsweep
