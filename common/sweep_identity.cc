#include "common/sweep_identity.h"

#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <string_view>

#include "common/text.h"

namespace mcsweep {

namespace {

// A value in the canonical text: its type and its shortest exact form; text length-prefixed, so
// no value can pass for two.
std::string CanonicalValue(const ParamValue& v) {
  if (const auto* text = std::get_if<std::string>(&v)) {
    return "s" + std::to_string(text->size()) + ":" + *text;
  }
  return std::to_string(v.index()) + ":" + FormatParamValue(v);
}

// A sampled parameter's distribution: its draw, range and choices.
std::string DistributionText(const ParamDistribution& d) {
  std::string choices;
  for (const ParamValue& v : d.choices) choices += CanonicalValue(v) + ",";
  return fmt::format("{} {} {} {}", static_cast<int>(d.draw), FormatDouble(d.lo),
                     FormatDouble(d.hi), choices);
}

// What changes parameters during a run: schedules, and population-based training (absent
// otherwise, so older files keep their identity).
void ChangeLines(const SweepSpec& spec,
                 const std::function<void(std::string_view, const std::string&)>& line) {
  for (const ParamScheduleSpec& schedule : spec.schedules) {
    std::string points;
    for (const auto& [episode, value] : schedule.points) {
      points += std::to_string(episode) + ":" + CanonicalValue(value) + ",";
    }
    line("schedule " + schedule.name, points);
  }
  if (!spec.pbt) return;
  const PbtSpec& p = *spec.pbt;
  std::string factors;
  for (const double f : p.factors) factors += FormatDouble(f) + ",";
  line("pbt", fmt::format("{} {} {} {} {} {} {}", p.population, p.interval,
                          FormatDouble(p.quantile), FormatDouble(p.resample_probability), factors,
                          spec.objective.kind == Objective::Kind::kEval, p.window));
  // Only when set, so the synchronous sweeps stored before the key existed keep their identity.
  if (!p.synchronous) line("pbt synchronous", "false");
  if (spec.objective.kind == Objective::Kind::kMetric) {
    line("pbt_metric",
         CanonicalValue(spec.objective.metric) + " " + std::string(spec.objective.Mode()));
  }
  for (const ParamDistribution& d : p.mutations) line("mutation " + d.name, DistributionText(d));
}

// The scheduler's metric as its identity line has always written it: 0 reward, 1 eval, 2 a
// program's metric (and 3 steps, which came with the objective).
int MetricCode(const Objective& o) {
  switch (o.kind) {
    case Objective::Kind::kEval:
      return 1;
    case Objective::Kind::kMetric:
      return 2;
    case Objective::Kind::kSteps:
      return 3;
    case Objective::Kind::kEnvSteps:
      return 4;
    case Objective::Kind::kReward:
      break;
  }
  return 0;
}

// A TPE search's settings, and the objective as its section gave it.
void TpeLines(const SweepSpec& spec,
              const std::function<void(std::string_view, const std::string&)>& line) {
  if (spec.method != SweepSpec::Method::kTpe) return;
  line("tpe", fmt::format("{} {} {} {} {} {}", spec.tpe_batch, spec.tpe_startup,
                          spec.tpe_candidates, spec.tpe_multivariate,
                          spec.objective.kind == Objective::Kind::kEval, spec.objective.window));
  if (spec.objective.kind == Objective::Kind::kMetric) {
    line("tpe_metric",
         CanonicalValue(spec.objective.metric) + " " + std::string(spec.objective.Mode()));
  }
}

// What a search is given beyond its space: its first configurations, the sweep it starts from,
// its budget (each absent when not given; max_concurrent decides how many run at once, not
// which, so it is not written).
void SearchLines(const SweepSpec& spec,
                 const std::function<void(std::string_view, const std::string&)>& line) {
  for (const GivenConfiguration& given : spec.enqueued) {
    std::string values;
    for (const auto& [name, value] : given)
      values += CanonicalValue(name) + "=" + CanonicalValue(value) + ",";
    line("enqueue", values);
  }
  // Conditions as the file declared them (the trainer's own follow from its algorithm).
  for (const ConditionalParam& c : spec.conditions) {
    if (!c.declared) continue;
    std::string when;
    for (const ParamCondition& condition : c.when) {
      when += CanonicalValue(condition.param) + "=";
      for (const ParamValue& v : condition.values) when += CanonicalValue(v) + ",";
      when += ";";
    }
    line("when " + c.name, when);
  }
  if (spec.start_from) {
    line("start_from",
         CanonicalValue(spec.start_from->db) + " " + std::to_string(spec.start_from->sweep));
  }
  if (spec.budget) {
    const SearchBudget& b = *spec.budget;
    line("budget",
         fmt::format("{} {} {} {}", FormatDouble(b.seconds),
                     b.target ? FormatDouble(*b.target) : "-", b.max_failed, spec.tpe_batch));
  }
}

}  // namespace

std::string CanonicalSpec(const SweepSpec& spec) {
  std::string out = "mcsweep-sweep-identity 1\n";
  const auto line = [&out](std::string_view key, const std::string& value) {
    out.append(key).append(" ").append(value).append("\n");
  };
  line("name", CanonicalValue(spec.name));
  line("algorithm", CanonicalValue(spec.algorithm));
  line("method", std::to_string(static_cast<int>(spec.method)));
  // A program's sweep: which program, and how long it may be silent (its parameters' types come
  // from their values, written below).
  if (!spec.program.empty()) {
    line("program", CanonicalValue(spec.program));
    line("timeout", FormatDouble(spec.timeout_seconds));
  }
  std::string seeds;
  for (const uint64_t seed : spec.seeds) seeds += std::to_string(seed) + ",";
  line("seeds", seeds);
  if (spec.sampled()) {
    line("count", std::to_string(spec.count));
    line("sampler_seed", std::to_string(spec.sampler_seed));
  }
  // Fixed values in name order: their order in the file means nothing.
  std::vector<std::pair<std::string, ParamValue>> fixed = spec.fixed;
  std::sort(fixed.begin(), fixed.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [name, value] : fixed) line("fixed " + name, CanonicalValue(value));
  for (const SweepSpec::Axis& axis : spec.axes) {
    std::string values;
    for (const ParamValue& v : axis.values) values += CanonicalValue(v) + ",";
    line("axis " + axis.name, values);
  }
  for (const SweepSpec::Distribution& d : spec.distributions) {
    line("distribution " + d.name, DistributionText(d));
  }
  if (spec.scheduler) {
    const SchedulerSpec& c = *spec.scheduler;
    line("scheduler", fmt::format("{} {} {} {} {} {} {} {} {}", static_cast<int>(c.kind),
                                  MetricCode(spec.objective), c.window, c.eta, c.min_episodes,
                                  c.grace_episodes, c.interval, c.min_peers, c.per_job));
    // A program's metric as its score (absent otherwise, so older files keep their identity).
    if (spec.objective.kind == Objective::Kind::kMetric) {
      line("scheduler_metric",
           CanonicalValue(spec.objective.metric) + " " + std::string(spec.objective.Mode()));
    }
  }
  // Which agents it keeps changes what it stores, not its jobs; still another sweep's result.
  // Written only when not the default, so files without the key keep the identity they had.
  const ModelsRule& m = spec.models;
  const ModelsRule kept_by_default;
  if (m.keep != kept_by_default.keep || m.best != kept_by_default.best ||
      m.per_configuration != kept_by_default.per_configuration) {
    line("models", fmt::format("{} {} {}", static_cast<int>(m.keep), m.best, m.per_configuration));
  }
  ChangeLines(spec, line);
  if (spec.method == SweepSpec::Method::kCmaes) {
    line("cmaes", fmt::format("{} {}", spec.tpe_batch, spec.cma_restarts));
  }
  if (spec.method == SweepSpec::Method::kNsga2) {
    line("nsga2", std::to_string(spec.tpe_batch));
  }
  // Several objectives, each as the database stores it.
  for (const Objective& o : spec.objectives) {
    line("objectives", fmt::format("{} {} {} {} {}", KindName(o.kind), CanonicalValue(o.metric),
                                   o.Mode(), o.window, o.OverSeedsName()));
  }
  TpeLines(spec, line);
  // Declared with `objective:` (absent otherwise, so the files from before it keep their
  // identity: their objective is what their sections said).
  if (spec.objective_declared) {
    const Objective& o = spec.objective;
    line("objective", fmt::format("{} {} {} {} {}", KindName(o.kind), CanonicalValue(o.metric),
                                  o.Mode(), o.window, o.OverSeedsName()));
  }
  SearchLines(spec, line);
  return out;
}

}  // namespace mcsweep
