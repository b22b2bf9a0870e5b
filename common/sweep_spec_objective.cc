// The sweep file's objective: `objective:` and what the tpe, scheduler and pbt sections say of
// it, reconciled into the one objective everything ranks by.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "common/program_params.h"
#include "common/sweep_spec_parts.h"
#include "common/yaml_nodes.h"

namespace mcsweep {
namespace {

// Whether every job of `spec` evaluates: eval_every positive wherever it is set, not sampled.
// The reason it does not when it does not.
std::optional<std::string> WhyNotEveryJobEvaluates(const SweepSpec& spec,
                                                   const std::vector<ParamSpec>& params) {
  if (!spec.program.empty()) return "a program's jobs run no greedy evaluation";
  for (const SweepSpec::Axis& a : spec.axes) {
    if (a.name != "eval_every") continue;
    for (const ParamValue& v : a.values) {
      if (std::get<int64_t>(v) <= 0) {
        return "eval needs greedy evaluations in every job; eval_every takes 0 here";
      }
    }
    return std::nullopt;
  }
  const std::optional<ParamValue> every = FixedValue(spec, params, "eval_every");
  if (!every) return "eval needs the same eval_every in every job; it is sampled here";
  if (!std::holds_alternative<int64_t>(*every) || std::get<int64_t>(*every) <= 0) {
    return "eval needs greedy evaluations: set eval_every to a positive number of episodes";
  }
  return std::nullopt;
}

// What a section says of the objective, with where it says it, for messages. A key it does not
// have is an invalid node (false).
struct Claim {
  std::string section;  // "objective", "tpe", "scheduler", "pbt"
  YAML::Node metric, mode, window;
};

// `section[key]` where the section has it; an invalid node (false) otherwise. (A default
// YAML::Node is a valid null, and a mutable lookup of a missing key adds one.)
YAML::Node Key(const YAML::Node& section, const char* key) {
  const YAML::Node map(YAML::NodeType::Map);  // its own, so parses on other threads share none
  if (!section || !section.IsMap()) return map["none"];
  const YAML::Node& found = section[key];
  return found ? found : map["none"];
}

// `metric:` at `key`: reward, eval, steps or, in a program's sweep, one of its metrics.
Status ParseMetric(const YAML::Node& node, const std::string& file, const std::string& key,
                   const SweepSpec& spec, const std::vector<ParamSpec>& params, Objective* out) {
  const std::string text = node.IsScalar() ? node.Scalar() : "";
  if (const std::optional<Objective::Kind> kind = KindFromName(text);
      kind && *kind != Objective::Kind::kMetric) {
    out->kind = *kind;
    out->metric.clear();
    if (*kind == Objective::Kind::kEval) {
      if (const auto why = WhyNotEveryJobEvaluates(spec, params)) return Bad(file, node, key, *why);
    }
    return Status::Ok();
  }
  if (!spec.program.empty() && IsMetricName(text)) {
    out->kind = Objective::Kind::kMetric;
    out->metric = text;
    return Status::Ok();
  }
  return Bad(file, node, key,
             spec.program.empty()
                 ? "expected reward, eval, steps or env_steps"
                 : "expected reward, steps, env_steps or the name of a metric the program "
                   "reports");
}

// `mode:` at `key`: max or min; true for min.
StatusOr<bool> ParseMode(const YAML::Node& node, const std::string& file, const std::string& key) {
  if (!node.IsScalar() || (node.Scalar() != "min" && node.Scalar() != "max")) {
    return Bad(file, node, key, "expected min or max");
  }
  return node.Scalar() == "min";
}

// What `claim` says, over `base`: its metric (with the direction a metric has when no mode is
// given: steps min, the others max), its mode, its window.
StatusOr<Objective> Said(const Claim& claim, const Objective& base, const std::string& file,
                         const SweepSpec& spec, const std::vector<ParamSpec>& params,
                         int64_t max_window) {
  Objective o = base;
  if (claim.metric) {
    MCSWEEP_RETURN_IF_ERROR(
        ParseMetric(claim.metric, file, claim.section + ".metric", spec, params, &o));
    o.minimize = o.kind == Objective::Kind::kSteps || o.kind == Objective::Kind::kEnvSteps;
  }
  if (claim.mode) {
    auto minimize = ParseMode(claim.mode, file, claim.section + ".mode");
    if (!minimize.ok()) return minimize.status();
    o.minimize = *minimize;
  }
  if (claim.window) {
    auto window = IntFromNode(claim.window, file, claim.section + ".window", 1, max_window);
    if (!window.ok()) return window.status();
    o.window = *window;
  }
  return o;
}

// `objective:` itself: a metric alone (`objective: eval`) or {metric, mode, window, over_seeds}.
StatusOr<Claim> ObjectiveClaim(const YAML::Node& node, const std::string& file) {
  if (node.IsScalar()) return Claim{"objective", node, Key(node, "mode"), Key(node, "window")};
  Claim claim{"objective", Key(node, "metric"), Key(node, "mode"), Key(node, "window")};
  if (!node.IsMap()) {
    return Bad(file, node, "objective",
               "expected a metric or a mapping {metric, mode, window, over_seeds}");
  }
  for (const auto& kv : node) {
    static const std::set<std::string> kKeys = {"metric", "mode", "window", "over_seeds"};
    if (kKeys.count(kv.first.Scalar()) == 0) {
      return Bad(file, kv.first, "objective." + kv.first.Scalar(),
                 "unknown key; expected one of metric, mode, over_seeds, window");
    }
  }
  if (!claim.metric) return Bad(file, node, "objective.metric", "missing");
  return claim;
}

// A contradiction: `node` (claim.section.key) says otherwise than `earlier` said at `where`.
Status Contradiction(const std::string& file, const Claim& claim, const YAML::Node& node,
                     const std::string& key, const std::string& theirs, const Claim& earlier,
                     const YAML::Node& where) {
  return Bad(file, node, claim.section + "." + key,
             fmt::format("{} here, but {}.{} is {} (line {}): the objective is declared once; "
                         "drop this key or make them agree",
                         node.Scalar(), earlier.section, key, theirs, where.Mark().line + 1));
}

// `over_seeds:` of the mapping `node` (an objective's) onto `objective`; as it was without one.
Status OverSeeds(const YAML::Node& node, const std::string& file, const std::string& key,
                 Objective* objective) {
  const YAML::Node n = Key(node, "over_seeds");
  if (!n) return Status::Ok();
  const std::optional<Objective> with =
      WithOverSeeds(*objective, n.IsScalar() ? n.Scalar() : std::string());
  if (!with) return Bad(file, n, key, "expected mean, median, min or quantile(q) with q in [0, 1]");
  *objective = *with;
  return Status::Ok();
}

// `objectives: [{metric: reward}, {metric: steps, mode: min}]`: several, each as `objective:`
// takes it; the sections then say nothing of them.
Status ParseSeveral(const YAML::Node& root, const std::string& file,
                    const std::vector<ParamSpec>& params, int64_t max_window, SweepSpec* spec) {
  const YAML::Node list = root["objectives"];
  if (root["objective"]) {
    return Bad(file, root["objective"], "objective", "one of objective: and objectives:, not both");
  }
  if (!list.IsSequence() || list.size() < 2 || list.size() > kMaxObjectives) {
    return Bad(
        file, list, "objectives",
        fmt::format("expected a list of 2 to {} objectives (one: objective:)", kMaxObjectives));
  }
  for (const char* section : {"tpe", "scheduler", "pbt"}) {
    for (const char* key : {"metric", "mode", "window"}) {
      if (const YAML::Node n = Key(Key(root, section), key)) {
        return Bad(file, n, std::string(section) + "." + key,
                   "with several objectives (objectives:) every part ranks by them all; drop "
                   "this key");
      }
    }
  }
  if (root["pbt"]) {
    return Bad(file, root["pbt"], "pbt",
               "population-based training ranks its members by one objective: give objective:");
  }

  spec->objectives.clear();
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string key = fmt::format("objectives[{}]", i);
    auto claim = ObjectiveClaim(list[i], file);
    if (!claim.ok()) return claim.status();
    claim->section = key;
    auto o = Said(*claim, Objective(), file, *spec, params, max_window);
    if (!o.ok()) return o.status();
    MCSWEEP_RETURN_IF_ERROR(OverSeeds(list[i], file, key + ".over_seeds", &*o));
    for (const Objective& before : spec->objectives) {
      if (before.MetricName() == o->MetricName() && before.window == o->window) {
        return Bad(file, list[i], key, o->MetricName() + " is an objective twice");
      }
    }
    spec->objectives.push_back(*o);
  }
  spec->objective = spec->objectives.front();
  spec->objective_declared = true;
  return Status::Ok();
}

}  // namespace

Status ParseObjective(const YAML::Node& root, const std::string& file,
                      const std::vector<ParamSpec>& params, SweepSpec* spec) {
  const std::optional<ParamValue> episodes = FixedValue(*spec, params, "episodes");
  const int64_t max_window = episodes ? std::get<int64_t>(*episodes) : 100000000;
  if (root["objectives"]) return ParseSeveral(root, file, params, max_window, spec);
  // The sections that may speak of it, in the order their word counts.
  std::vector<Claim> claims;
  if (root["objective"]) {
    auto claim = ObjectiveClaim(root["objective"], file);
    if (!claim.ok()) return claim.status();
    claims.push_back(*claim);
    spec->objective_declared = true;
  }
  const YAML::Node none = Key(root, "");
  if (const YAML::Node t = Key(root, "tpe")) {
    claims.push_back({"tpe", Key(t, "metric"), Key(t, "mode"), Key(t, "window")});
  }
  if (const YAML::Node s = Key(root, "scheduler")) {
    claims.push_back({"scheduler", Key(s, "metric"), Key(s, "mode"), none});
  }
  if (const YAML::Node p = Key(root, "pbt"))
    claims.push_back({"pbt", Key(p, "metric"), none, none});

  Objective objective;
  const Claim* by_metric = nullptr;  // the first to name the metric (and its direction)
  const Claim* by_window = nullptr;
  for (const Claim& claim : claims) {
    if (claim.mode && !claim.metric && by_metric == nullptr) {
      return Bad(file, claim.mode, claim.section + ".mode",
                 "only with a metric (" + claim.section + ".metric), or in objective:");
    }
    auto said = Said(claim, objective, file, *spec, params, max_window);
    if (!said.ok()) return said.status();
    if (claim.metric && by_metric == nullptr) {
      objective.kind = said->kind;
      objective.metric = said->metric;
      objective.minimize = said->minimize;
      by_metric = &claim;
    } else if (claim.metric && said->MetricName() != objective.MetricName()) {
      return Contradiction(file, claim, claim.metric, "metric", objective.MetricName(), *by_metric,
                           by_metric->metric);
    } else if (claim.mode && said->minimize != objective.minimize) {
      return Contradiction(file, claim, claim.mode, "mode", std::string(objective.Mode()),
                           *by_metric, by_metric->mode ? by_metric->mode : by_metric->metric);
    }
    if (claim.window && by_window == nullptr) {
      objective.window = said->window;
      by_window = &claim;
    } else if (claim.window && said->window != objective.window) {
      return Contradiction(file, claim, claim.window, "window", std::to_string(objective.window),
                           *by_window, by_window->window);
    }
  }
  // No word on it: what the sections score by when they say nothing (reward), or, without any,
  // the greedy evaluation where every job runs one within its episodes.
  if (by_metric == nullptr && !root["tpe"] && !root["scheduler"] && !root["pbt"] &&
      !WhyNotEveryJobEvaluates(*spec, params)) {
    const std::optional<ParamValue> every = FixedValue(*spec, params, "eval_every");
    const bool reached = !episodes || !every || !std::holds_alternative<int64_t>(*every) ||
                         std::get<int64_t>(*every) <= std::get<int64_t>(*episodes);
    if (reached) objective.kind = Objective::Kind::kEval;
  }
  MCSWEEP_RETURN_IF_ERROR(
      OverSeeds(Key(root, "objective"), file, "objective.over_seeds", &objective));
  spec->objective = objective;
  return Status::Ok();
}

}  // namespace mcsweep
