#include "coordinator/search_history.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common/text.h"

namespace mcsweep {
JobResult Unscored(const SweepJob& j) {
  JobResult r;
  r.job_id = j.id;
  r.params_json = j.params_json;
  r.status = j.status;
  r.episodes = j.episodes;
  return r;
}

StatusOr<std::vector<ConfigScore>> ScoreSearch(ResultsReader& store,
                                               const std::vector<SweepJob>& jobs,
                                               const SweepSpec& spec, size_t position) {
  const Objective objective = spec.AllObjectives().at(position);
  std::vector<JobResult> results;
  for (const SweepJob& j : jobs) {
    JobResult r = Unscored(j);
    if (j.episodes > 0 && HasResult(j.status)) {
      auto value = store.ObjectiveValue(j.id, j.episodes, objective, objective.window);
      if (!value.ok()) return value.status();
      r.scores = {value->value_or(NAN)};
    }
    results.push_back(std::move(r));
  }
  return ScoreConfigurations(results, objective);
}

StatusOr<std::vector<WarmTrial>> ScoredConfigurations(ResultsReader& store,
                                                      const std::vector<SweepJob>& jobs,
                                                      const SweepSpec& spec, bool all) {
  const size_t objectives = spec.AllObjectives().size();
  std::vector<std::vector<ConfigScore>> by_objective;
  for (size_t k = 0; k < objectives; ++k) {
    auto scores = ScoreSearch(store, jobs, spec, k);
    if (!scores.ok()) return scores.status();
    by_objective.push_back(*std::move(scores));
  }
  std::vector<WarmTrial> out;
  for (size_t i = 0; i < by_objective[0].size(); ++i) {
    if (by_objective[0][i].seeds == 0 && !all) continue;
    WarmTrial t;
    t.params_json = by_objective[0][i].params_json;
    for (size_t k = 0; k < objectives; ++k) t.scores.push_back(by_objective[k][i].score);
    out.push_back(std::move(t));
  }
  return out;
}

std::optional<TpeTrial> TrialOf(const SweepSpec& spec, const std::vector<ParamSpec>& params,
                                const WarmTrial& scored, std::string* why, bool unscored) {
  const auto refuse = [why](const std::string& reason) {
    if (why != nullptr) *why = reason;
    return std::nullopt;
  };
  const std::vector<Objective> objectives = spec.AllObjectives();
  if (scored.scores.size() != objectives.size() ||
      (!std::isfinite(scored.scores[0]) && !unscored)) {
    return refuse("no score by this sweep's objective");
  }
  TpeTrial trial;
  for (const SweepSpec::Distribution& d : spec.distributions) {
    const std::string text = ParamText(scored.params_json, d.name);
    const ParamSpec* p = FindParamSpec(params, d.name);
    if (text.empty() && p != nullptr && spec.Conditional(d.name)) {
      // Where its condition does not hold: it has none (the value a placeholder).
      trial.absent.resize(spec.distributions.size(), false);
      trial.absent[trial.values.size()] = true;
      trial.values.push_back(d.draw == ParamDraw::kChoice ? d.choices.front() : p->default_value);
      continue;
    }
    if (text.empty() || p == nullptr) return refuse(d.name + " is not among its parameters");
    auto value = ParseParamValue(*p, text);
    if (!value.ok() || !DistributionHolds(d, *value)) {
      return refuse(d.name + " " + text + " is outside this sweep's distribution");
    }
    trial.values.push_back(*std::move(value));
  }
  trial.score = objectives[0].Oriented(scored.scores[0]);
  if (objectives.size() > 1) {
    for (size_t k = 0; k < objectives.size(); ++k) {
      trial.objectives.push_back(objectives[k].Oriented(scored.scores[k]));
    }
  }
  return trial;
}

StatusOr<WarmStartRead> ReadWarmStart(const SweepSpec& spec, const std::vector<ParamSpec>& params,
                                      const std::string& file) {
  const WarmStart& from = *spec.start_from;
  const auto bad = [&](const char* key, const std::string& what) {
    return Status::InvalidArgument(file + ": start_from." + key + ": " + what);
  };
  auto reader = ResultsReader::Open(from.db);
  if (!reader.ok()) return bad("db", "cannot read it: " + reader.status().message());
  auto sweep = (*reader)->GetSweep(from.sweep);
  if (!sweep.ok()) {
    return bad("sweep", "no sweep " + std::to_string(from.sweep) + " in " + from.db);
  }
  if (sweep->algorithm != spec.algorithm) {
    return bad("sweep", "sweep " + std::to_string(from.sweep) + " ran " + sweep->algorithm +
                            "; this one runs " + spec.algorithm);
  }
  auto jobs = (*reader)->SweepJobs(from.sweep);
  if (!jobs.ok()) return bad("db", "cannot read its jobs: " + jobs.status().message());
  auto scored = ScoredConfigurations(**reader, *jobs, spec);
  if (!scored.ok()) return bad("db", "cannot read its scores: " + scored.status().message());
  WarmStartRead out;
  for (WarmTrial& t : *scored) {
    std::string why;
    if (!TrialOf(spec, params, t, &why)) {
      if (out.skipped++ == 0) out.first_skipped = why;
      continue;
    }
    out.trials.push_back(std::move(t));
  }
  return out;
}

std::string BudgetSpent(const SweepSpec& spec, const std::vector<SweepJob>& jobs,
                        const std::vector<TpeTrial>& own, double elapsed) {
  if (!spec.budget) return "";
  const SearchBudget& b = *spec.budget;
  if (b.max_failed > 0) {
    const auto failed = std::count_if(
        jobs.begin(), jobs.end(), [](const SweepJob& j) { return j.status == JobStatus::kFailed; });
    if (failed >= b.max_failed) {
      return fmt::format("{} jobs failed (budget.max_failed: {})", failed, b.max_failed);
    }
  }
  if (b.target) {
    const double target = spec.objective.Oriented(*b.target);
    for (const TpeTrial& t : own) {
      if (t.score >= target) {
        return fmt::format("a configuration scored {}, reaching the target ({} {})",
                           FormatDouble(spec.objective.Oriented(t.score)),
                           spec.objective.minimize ? "<=" : ">=", FormatDouble(*b.target));
      }
    }
  }
  if (b.seconds > 0 && elapsed >= b.seconds) {
    return fmt::format("{} s since its submit (budget.seconds: {})",
                       FormatDouble(std::round(elapsed)), FormatDouble(b.seconds));
  }
  return "";
}

}  // namespace mcsweep
