#include "client/query/ranking.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

namespace mcsweep {
namespace {

// The objective `text` names, over the sweep's `objective`; nullopt for "auto" and for the
// objective itself.
StatusOr<std::optional<Objective>> Named(const std::string& text, const Objective& objective,
                                         const std::vector<JobResult>& jobs) {
  if (text == "auto") return std::optional<Objective>();
  std::string name = text;
  std::optional<bool> minimize;
  if (const size_t colon = text.rfind(':'); colon != std::string::npos) {
    const std::string mode = text.substr(colon + 1);
    if (mode != "min" && mode != "max") {
      return Status::InvalidArgument("--metric " + text +
                                     ": expected :min or :max after the metric");
    }
    minimize = mode == "min";
    name = text.substr(0, colon);
  }
  Objective o = objective;
  const std::optional<Objective::Kind> kind = KindFromName(name);
  std::set<std::string> metrics;
  for (const JobResult& j : jobs) {
    for (const auto& [m, v] : j.final_metrics) metrics.insert(m);
  }
  if (kind && *kind != Objective::Kind::kMetric) {
    o.kind = *kind;
    o.metric.clear();
  } else if (metrics.count(name) > 0) {
    o.kind = Objective::Kind::kMetric;
    o.metric = name;
  } else {
    std::vector<std::string> known = {"auto", "reward", "eval", "steps", "env_steps"};
    known.insert(known.end(), metrics.begin(), metrics.end());
    return Status::InvalidArgument(
        fmt::format("--metric {}: not a metric of these jobs; expected "
                    "one of {}",
                    text, fmt::join(known, ", ")));
  }
  if (minimize) {
    o.minimize = *minimize;
  } else if (o.MetricName() != objective.MetricName()) {
    o.minimize = o.kind == Objective::Kind::kSteps || o.kind == Objective::Kind::kEnvSteps;
  }
  if (o == objective) return std::optional<Objective>();
  return std::optional<Objective>(o);
}

}  // namespace

StatusOr<Ranked> RankedResults(Source& source, int64_t sweep_id, const std::string& metric,
                               const std::vector<std::pair<std::string, std::string>>& where,
                               std::optional<std::vector<JobResult>> read) {
  auto objectives = source.GetObjectives(sweep_id);
  if (!objectives.ok()) return objectives.status();
  Ranked out;
  out.objective = objectives->front();
  out.objectives = *objectives;
  StatusOr<std::vector<JobResult>> jobs = read ? StatusOr<std::vector<JobResult>>(*std::move(read))
                                               : source.GetResults(sweep_id, where);
  if (!jobs.ok()) return jobs.status();
  auto named = Named(metric, out.objective, *jobs);
  if (!named.ok()) return named.status();
  if (*named) {
    out.objective = **named;
    out.objectives = {out.objective};
    jobs = source.GetResults(sweep_id, where, out.objective);
    if (!jobs.ok()) return jobs.status();
  }
  out.jobs = *std::move(jobs);
  return out;
}

}  // namespace mcsweep
