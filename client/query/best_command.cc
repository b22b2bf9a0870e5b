// `mcsweep best`: the configuration the one rule names best (common/score.h), written as what
// trains it again: a sweep file of its parameters, every one fixed, and its seeds (or the train
// command of its best seed). Run, the file gives the same episodes, so the same score, bit for
// bit: the step after "which is best" needs no hand-copied --set flags.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>

#include "client/command_util.h"
#include "client/query/commands.h"
#include "client/query/ranking.h"
#include "client/query/source.h"
#include "common/algorithms/registry.h"
#include "common/params.h"
#include "common/program_params.h"
#include "common/score.h"
#include "common/sweep_spec.h"
#include "common/text.h"

namespace mcsweep {
namespace {

// The sweep-level keys of a sweep file; every other parameter goes under `parameters:`.
bool TopLevel(const std::string& key, bool program) {
  return key == "episodes" || (!program && key == "max_steps");
}

// What the sweep's stored file says of running it, where a database keeps the file.
struct SweepFacts {
  std::string name, algorithm, program;
  std::optional<double> timeout_seconds;
  bool pbt = false;  // method: pbt
};

StatusOr<SweepFacts> ReadFacts(Source& source, int64_t sweep_id) {
  auto progress = source.GetProgress(sweep_id);
  if (!progress.ok()) return progress.status();
  if (progress->sweeps.empty()) return Status::NotFound(fmt::format("no sweep {}", sweep_id));
  const SweepCounts& counts = progress->sweeps.front();
  SweepFacts facts{counts.name, counts.algorithm, counts.program, std::nullopt, false};
  auto file = source.GetSweepFile(sweep_id);
  if (!file.ok()) return file.status();
  if (*file) {
    if (auto spec = ParseSweepSpec(**file, counts.name, RegisteredAlgorithms()); spec.ok()) {
      facts.program = spec->program;
      facts.pbt = spec->pbt.has_value();
      if (!spec->program.empty()) facts.timeout_seconds = spec->timeout_seconds;
    }
  }
  return facts;
}

// An objective as a sweep file spells it.
std::string ObjectiveYaml(const Objective& o) {
  return fmt::format("{{metric: {}, mode: {}, window: {}, over_seeds: {}}}", o.MetricName(),
                     o.Mode(), o.window, o.OverSeedsName());
}

std::string SweepFile(const SweepFacts& facts, int64_t sweep_id, const ConfigScore& best,
                      const std::vector<uint64_t>& seeds, const std::vector<Objective>& all) {
  const Objective& metric = all.front();
  const bool program = facts.algorithm == kProgramAlgorithm;
  std::string out = fmt::format(
      "# The best configuration of sweep {} ({}): {} {} over seeds {}, {} episodes.\n"
      "# Configurations {}.\n"
      "# mcsweep run this file to train it again: the same seeds give the same episodes, bit "
      "for bit.\n",
      sweep_id, facts.name, metric.OverSeedsName() + " " + metric.Column(),
      FormatDouble(best.score), fmt::join(seeds, ", "), best.episodes, RankingRule(metric));
  out += "name: " + nlohmann::json(facts.name + "-best").dump() + "\n";
  out += "algorithm: " + facts.algorithm + "\n";
  if (program) {
    out += "program: " + facts.program + "\n";
    if (facts.timeout_seconds) out += "timeout: " + FormatDouble(*facts.timeout_seconds) + "\n";
  }
  // Strings quoted (as JSON, which YAML reads): "1e-3" or "yes" stays the string it was.
  const nlohmann::json params = nlohmann::json::parse(best.params_json, nullptr, false);
  std::vector<std::pair<std::string, std::string>> fields = ParamFields(best.params_json);
  for (auto& [k, v] : fields) {
    if (params.is_object() && params.contains(k) && params[k].is_string()) v = params[k].dump();
  }
  for (const auto& [k, v] : fields) {
    if (TopLevel(k, program)) out += k + ": " + v + "\n";
  }
  // What ranked it, where a file of it alone would not rank by the same.
  const Objective& o = metric;
  const bool steps = o.kind == Objective::Kind::kSteps || o.kind == Objective::Kind::kEnvSteps;
  if (all.size() > 1) {
    std::vector<std::string> each;
    for (const Objective& one : all) each.push_back(ObjectiveYaml(one));
    out += fmt::format("objectives: [{}]\n", fmt::join(each, ", "));
  } else if (o.kind == Objective::Kind::kMetric || steps || o.minimize != steps ||
             o.window != kScoreWindow || o.over_seeds != Objective::OverSeeds::kMean) {
    out += "objective: " + ObjectiveYaml(o) + "\n";
  }
  out += fmt::format("seeds: [{}]\nparameters:\n", fmt::join(seeds, ", "));
  for (const auto& [k, v] : fields) {
    if (!TopLevel(k, program)) out += "  " + k + ": " + v + "\n";
  }
  return out;
}

// `mcsweep train` for the best seed: built-in trainers only.
std::string TrainCommand(const SweepFacts& facts, const ConfigScore& best) {
  std::string out = "mcsweep train --algo " + facts.algorithm;
  for (const auto& [k, v] : ParamFields(best.params_json)) {
    const bool quoted = v.size() >= 2 && v.front() == '"';
    out += " --set " + k + "=" + (quoted ? v.substr(1, v.size() - 2) : v);
  }
  return out + " --seed " + std::to_string(best.best_seed) + "\n";
}

// "alpha = 0.1, gamma = 0.9: final_ma100 -150.2, steps_ma100 151.3": a point of a front.
std::string FrontLine(const ParetoConfig& p, const std::vector<std::string>& swept,
                      const std::vector<Objective>& objectives) {
  std::vector<std::string> params, scores;
  for (const std::string& k : swept)
    params.push_back(k + " = " + ParamText(p.config.params_json, k));
  for (size_t k = 0; k < objectives.size(); ++k) {
    scores.push_back(objectives[k].Column() + " " + FormatScore(p.scores[k]));
  }
  return fmt::format("{}: {}", fmt::join(params, ", "), fmt::join(scores, ", "));
}

// The configuration `best` writes: the `pick`-th best (0: the best); under several objectives
// the `pick`-th of the Pareto front (without one: InvalidArgument listing the front).
StatusOr<ConfigScore> Chosen(const Ranked& ranked, int64_t sweep_id, int64_t pick) {
  if (ranked.objectives.size() > 1) {
    std::vector<ParetoConfig> front;
    for (ParetoConfig& p : ParetoFronts(ranked.jobs, ranked.objectives)) {
      if (p.front == 0 && p.config.seeds > 0) front.push_back(std::move(p));
    }
    if (front.empty()) {
      return Status::NotFound(fmt::format("sweep {} has no scored configuration yet", sweep_id));
    }
    if (pick >= 1 && pick <= static_cast<int64_t>(front.size())) {
      return front[static_cast<size_t>(pick - 1)].config;
    }
    std::string list;
    for (size_t i = 0; i < front.size(); ++i) {
      list += fmt::format("\n  --pick {}: {}", i + 1,
                          FrontLine(front[i], SweptParameters(ranked.jobs), ranked.objectives));
    }
    return Status::InvalidArgument(
        fmt::format("sweep {} has {} objectives; its Pareto front has {} configurations{}{}",
                    sweep_id, ranked.objectives.size(), front.size(),
                    pick > 0 ? fmt::format(", not {}", pick) : std::string(), list));
  }
  const std::vector<ConfigScore> configs = ScoreConfigurations(ranked.jobs, ranked.objective);
  const std::vector<size_t> order = BestFirst(configs);
  const size_t at = pick > 0 ? static_cast<size_t>(pick - 1) : 0;
  if (order.empty() || configs[order.front()].seeds == 0) {
    return Status::NotFound(fmt::format("sweep {} has no scored configuration yet", sweep_id));
  }
  if (at >= order.size() || configs[order[at]].seeds == 0) {
    return Status::InvalidArgument(
        fmt::format("--pick {}: sweep {} has fewer scored configurations", pick, sweep_id));
  }
  return configs[order[at]];
}

}  // namespace

int RunBest(const BestOptions& options, std::ostream& out, std::ostream& err) {
  if (options.format != "yaml" && options.format != "train") {
    return Fail(
        err, "best",
        Status::InvalidArgument("--format: expected yaml or train, got '" + options.format + "'"));
  }
  auto source = Source::Open(options.source, err);
  if (!source.ok()) return Fail(err, "best", source.status());
  auto sweep = SweepOrLatest(**source, options.sweep_id, err);
  if (!sweep.ok()) return Fail(err, "best", sweep.status());
  auto facts = ReadFacts(**source, *sweep);
  if (!facts.ok()) return Fail(err, "best", facts.status());
  auto ranked = RankedResults(**source, *sweep, options.metric);
  if (!ranked.ok()) return Fail(err, "best", ranked.status());
  const std::vector<JobResult>* jobs = &ranked->jobs;
  const Objective& metric = ranked->objective;
  if (facts->pbt) {
    // A member took others' states and parameters: its last parameters train something else.
    const JobResult* top = nullptr;
    for (const JobResult& j : *jobs) {
      const double score = JobScore(j);
      if (!std::isnan(score) && (top == nullptr || metric.Better(score, JobScore(*top)))) top = &j;
    }
    return Fail(err, "best",
                Status::InvalidArgument(fmt::format(
                    "sweep {} is population-based training: a member's last parameters do not "
                    "train it again; mcsweep replay JOB writes the schedule that does{}",
                    *sweep,
                    top == nullptr ? std::string()
                                   : fmt::format(" (its best job: mcsweep replay {} --out "
                                                 "member.yaml)",
                                                 top->job_id))));
  }
  auto chosen = Chosen(*ranked, *sweep, options.pick);
  if (!chosen.ok()) return Fail(err, "best", chosen.status());
  if (options.format == "train" && facts->algorithm == kProgramAlgorithm) {
    return Fail(err, "best",
                Status::InvalidArgument("--format train: a program's sweep trains through "
                                        "mcsweep run; give --format yaml"));
  }
  const ConfigScore& best = *chosen;
  std::vector<uint64_t> seeds;  // the seeds that scored, in job order
  for (const JobResult& j : *jobs) {
    if (j.params_json == best.params_json && !std::isnan(JobScore(j))) {
      seeds.push_back(j.seed);
    }
  }
  const std::string text = options.format == "train"
                               ? TrainCommand(*facts, best)
                               : SweepFile(*facts, *sweep, best, seeds, ranked->objectives);
  return WriteOutput(text, options.out, "best", out, err);
}

}  // namespace mcsweep
