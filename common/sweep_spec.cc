#include "common/sweep_spec.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "common/program_params.h"
#include "common/sweep_spec_parts.h"
#include "common/text.h"
#include "common/yaml_guard.h"
#include "common/yaml_nodes.h"

namespace mcsweep {

// One value of `spec` from a YAML scalar (or, for list parameters, a sequence of scalars).
StatusOr<ParamValue> ValueFromNode(const ParamSpec& spec, const YAML::Node& node,
                                   const std::string& file, const std::string& key) {
  StatusOr<ParamValue> value = Status::InvalidArgument("");
  if (spec.type == ParamType::kIntList && node.IsSequence()) {
    std::vector<int64_t> list;
    for (const YAML::Node& item : node) {
      const auto v = item.IsScalar() ? ParseInt(item.Scalar()) : std::nullopt;
      if (!v) return Bad(file, item, key, "expected " + spec.Allowed());
      list.push_back(*v);
    }
    value = CheckParamValue(spec, list);
  } else if (node.IsScalar()) {
    value = ParseParamValue(spec, node.Scalar());
  } else {
    return Bad(file, node, key, "expected " + spec.Allowed());
  }
  if (!value.ok()) return Bad(file, node, key, value.status().message());
  return value;
}

namespace {

const std::vector<std::string> kDistributions = {"uniform", "log_uniform", "choice"};

std::string UnknownDistribution(const std::string& kind) {
  const std::optional<std::string> near = Nearest(kind, kDistributions);
  return "unknown distribution '" + kind + "'" + (near ? " (did you mean " + *near + "?)" : "");
}

}  // namespace

Status ParseDistribution(const ParamSpec& spec, const YAML::Node& node, const std::string& file,
                         const std::string& key, SweepSpec::Distribution* d) {
  if (node.IsSequence()) {  // a plain list: a choice
    d->draw = SweepSpec::Draw::kChoice;
  } else if (node.IsMap() && node.size() == 1) {
    const std::string kind = node.begin()->first.Scalar();
    const YAML::Node args = node.begin()->second;
    if (kind == "choice") {
      d->draw = SweepSpec::Draw::kChoice;
      if (!args.IsSequence() || args.size() == 0) {
        return Bad(file, args, key + ".choice", "expected a non-empty list");
      }
      for (const YAML::Node& item : args) {
        auto v = ValueFromNode(spec, item, file, key);
        if (!v.ok()) return v.status();
        d->choices.push_back(*v);
      }
      return Status::Ok();
    }
    if (kind != "uniform" && kind != "log_uniform") {
      return Bad(file, node, key,
                 UnknownDistribution(kind) + "; expected uniform, log_uniform or choice");
    }
    d->draw = kind == "uniform" ? SweepSpec::Draw::kUniform : SweepSpec::Draw::kLogUniform;
    if (spec.type != ParamType::kDouble && spec.type != ParamType::kInt) {
      return Bad(file, node, key, kind + " needs a numeric parameter; use choice");
    }
    if (!args.IsSequence() || args.size() != 2) {
      return Bad(file, args, key + "." + kind, "expected [low, high]");
    }
    for (int i = 0; i < 2; ++i) {
      auto v = ValueFromNode(spec, args[i], file, key);
      if (!v.ok()) return v.status();
      const auto* integer = std::get_if<int64_t>(&*v);
      (i == 0 ? d->lo : d->hi) =
          integer != nullptr ? static_cast<double>(*integer) : std::get<double>(*v);
    }
    if (!(d->lo <= d->hi)) return Bad(file, args, key + "." + kind, "expected low <= high");
    if (d->draw == SweepSpec::Draw::kLogUniform && !(d->lo > 0)) {
      return Bad(file, args, key + ".log_uniform", "expected 0 < low");
    }
    return Status::Ok();
  } else {
    return Bad(file, node, key, "expected a value, a list or {uniform|log_uniform|choice: ...}");
  }
  for (const YAML::Node& item : node) {
    auto v = ValueFromNode(spec, item, file, key);
    if (!v.ok()) return v.status();
    d->choices.push_back(*v);
  }
  if (d->choices.empty()) return Bad(file, node, key, "expected a non-empty list");
  return Status::Ok();
}

namespace {

// A key given twice in one mapping (yaml-cpp keeps both, and the second axis would double the
// grid) is an error naming both lines.
Status CheckNoDuplicateKeys(const YAML::Node& node, const std::string& file,
                            const std::string& path) {
  if (node.IsMap()) {
    std::map<std::string, YAML::Node> seen;
    for (const auto& kv : node) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "";
      const std::string at = path.empty() ? key : path + "." + key;
      const auto [it, fresh] = seen.emplace(key, kv.first);
      if (!fresh) {
        return Bad(file, kv.first, at, "given twice (first at " + Where(file, it->second) + ")");
      }
      MCSWEEP_RETURN_IF_ERROR(CheckNoDuplicateKeys(kv.second, file, at));
    }
  } else if (node.IsSequence()) {
    for (const YAML::Node& item : node) {
      MCSWEEP_RETURN_IF_ERROR(CheckNoDuplicateKeys(item, file, path));
    }
  }
  return Status::Ok();
}

const std::set<std::string>& TopLevelKeys() {
  static const std::set<std::string> kKeys = {
      "name",   "algorithm", "episodes",   "max_steps",  "seeds",          "repeats",
      "method", "count",     "seed",       "parameters", "scheduler",      "tpe",
      "models", "program",   "timeout",    "pbt",        "objective",      "objectives",
      "nsga2",  "enqueue",   "start_from", "budget",     "max_concurrent", "cmaes",
      "resources"};
  return kKeys;
}

Status CheckTopLevelKeys(const YAML::Node& root, const std::string& file) {
  if (!root.IsMap()) return Status::InvalidArgument(file + ": expected a mapping of keys");
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    if (TopLevelKeys().count(key) == 0) {
      std::string known;
      for (const std::string& k : TopLevelKeys()) known += (known.empty() ? "" : ", ") + k;
      const auto near =
          Nearest(key, std::vector<std::string>(TopLevelKeys().begin(), TopLevelKeys().end()));
      return Bad(file, kv.first, key,
                 "unknown key" + (near ? " (did you mean " + *near + "?)" : std::string()) +
                     "; expected one of " + known);
    }
  }
  return Status::Ok();
}

// algorithm: program: the program's name, its timeout and the parameters the file gives it.
StatusOr<const std::vector<ParamSpec>*> ParseProgram(const YAML::Node& root,
                                                     const std::string& file, SweepSpec* spec) {
  if (!root["program"]) {
    return Status::InvalidArgument(file +
                                   ": program: missing (algorithm: program names the "
                                   "program its workers run, as program: NAME)");
  }
  auto program = StringFromNode(root["program"], file, "program");
  if (!program.ok()) return program.status();
  if (Status s = CheckProgramName(*program); !s.ok()) {
    const std::string shown = program->size() > 80 ? program->substr(0, 80) + "..." : *program;
    return Bad(file, root["program"], "program", s.message() + ", got '" + shown + "'");
  }
  spec->program = *program;
  if (const YAML::Node t = root["timeout"]) {
    const auto seconds = t.IsScalar() ? ParseDouble(t.Scalar()) : std::nullopt;
    if (!seconds || !(*seconds > 0) || *seconds > kMaxProgramTimeoutSeconds) {
      return Bad(file, t, "timeout",
                 fmt::format("expected seconds in (0, {:g}]", kMaxProgramTimeoutSeconds));
    }
    spec->timeout_seconds = *seconds;
  }
  if (root["max_steps"]) {
    return Bad(file, root["max_steps"], "max_steps",
               "a program keeps its own step limit; give it as a parameter");
  }
  auto params = ProgramParams(root["parameters"], file);
  if (!params.ok()) return params.status();
  spec->program_params = std::move(params).value();
  return &spec->program_params;
}

// name and algorithm; returns the algorithm's parameters.
StatusOr<const std::vector<ParamSpec>*> ParseNameAndAlgorithm(const YAML::Node& root,
                                                              const std::string& file,
                                                              const AlgorithmParams& algorithms,
                                                              SweepSpec* spec) {
  if (!root["name"]) return Status::InvalidArgument(file + ": name: missing");
  auto name = StringFromNode(root["name"], file, "name");
  if (!name.ok()) return name.status();
  spec->name = *name;
  if (!root["algorithm"]) return Status::InvalidArgument(file + ": algorithm: missing");
  auto algorithm = StringFromNode(root["algorithm"], file, "algorithm");
  if (!algorithm.ok()) return algorithm.status();
  if (*algorithm == kProgramAlgorithm) {
    spec->algorithm = *algorithm;
    return ParseProgram(root, file, spec);
  }
  for (const char* key : {"program", "timeout"}) {
    if (root[key]) return Bad(file, root[key], key, "only with algorithm: program");
  }
  const auto algo = algorithms.find(*algorithm);
  if (algo == algorithms.end()) {
    std::string known;
    for (const auto& [n, p] : algorithms) known += (known.empty() ? "" : ", ") + n;
    return Bad(file, root["algorithm"], "algorithm",
               "unknown algorithm '" + *algorithm + "'; expected one of " + known +
                   " (or program, with program: NAME, for a trainer of one's own)");
  }
  spec->algorithm = *algorithm;
  return &algo->second;
}

// method: grid, random, tpe or pbt.
StatusOr<SweepSpec::Method> MethodOf(const YAML::Node& node, const std::string& file) {
  auto method = StringFromNode(node, file, "method");
  if (!method.ok()) return method.status();
  static const std::map<std::string, SweepSpec::Method> kMethods = {
      {"grid", SweepSpec::Method::kGrid},   {"random", SweepSpec::Method::kRandom},
      {"tpe", SweepSpec::Method::kTpe},     {"nsga2", SweepSpec::Method::kNsga2},
      {"cmaes", SweepSpec::Method::kCmaes}, {"pbt", SweepSpec::Method::kPbt}};
  const auto known = kMethods.find(*method);
  if (known == kMethods.end()) {
    return Bad(file, node, "method",
               "expected grid, random, tpe, nsga2, cmaes or pbt, got '" + *method + "'");
  }
  return known->second;
}

// method: pbt has a pbt: section and no count (its population is its count); no other method
// has one.
Status CheckPbtKeys(const YAML::Node& root, const std::string& file, const SweepSpec& spec) {
  if (spec.method != SweepSpec::Method::kPbt) {
    return root["pbt"] ? Bad(file, root["pbt"], "pbt", "only with method: pbt") : Status::Ok();
  }
  if (root["count"]) {
    return Bad(file, root["count"], "count",
               "a pbt sweep's members are its pbt.population, not count");
  }
  if (!root["pbt"]) return Status::InvalidArgument(file + ": pbt: missing (method: pbt)");
  return Status::Ok();
}

// method: cmaes's section, `cmaes: {population: N, restarts: true|false}`.
Status ParseCmaes(const YAML::Node& root, const std::string& file, SweepSpec* spec) {
  const YAML::Node c = root["cmaes"];
  if (c && spec->method != SweepSpec::Method::kCmaes) {
    return Bad(file, c, "cmaes", "only with method: cmaes");
  }
  if (!c) return Status::Ok();
  if (!c.IsMap()) return Bad(file, c, "cmaes", "expected {population: N, restarts: BOOL}");
  for (const auto& kv : c) {
    const std::string key = kv.first.Scalar();
    if (key == "population") {
      auto v = IntFromNode(kv.second, file, "cmaes.population", 2, 1000);
      if (!v.ok()) return v.status();
      spec->cma_population = *v;
    } else if (key == "restarts") {
      if (!kv.second.IsScalar() ||
          (kv.second.Scalar() != "true" && kv.second.Scalar() != "false")) {
        return Bad(file, kv.second, "cmaes.restarts", "expected true or false");
      }
      spec->cma_restarts = kv.second.Scalar() == "true";
    } else {
      return Bad(file, kv.first, "cmaes." + key, "unknown key; expected population or restarts");
    }
  }
  return Status::Ok();
}

// method, count and the sampler's seed.
Status ParseMethod(const YAML::Node& root, const std::string& file, SweepSpec* spec) {
  if (root["method"]) {
    auto method = MethodOf(root["method"], file);
    if (!method.ok()) return method.status();
    spec->method = *method;
  }
  MCSWEEP_RETURN_IF_ERROR(CheckPbtKeys(root, file, *spec));
  if (spec->sampled() && spec->method != SweepSpec::Method::kPbt) {
    if (!root["count"]) {
      return Status::InvalidArgument(file + ": count: missing (method: " + root["method"].Scalar() +
                                     ")");
    }
    auto count = IntFromNode(root["count"], file, "count", 1, 100000000);
    if (!count.ok()) return count.status();
    spec->count = *count;
  } else if (root["count"] && !spec->sampled()) {
    return Bad(file, root["count"], "count",
               "only with a search (method: random, tpe, nsga2 or cmaes)");
  }
  if (root["tpe"] && spec->method != SweepSpec::Method::kTpe) {
    return Bad(file, root["tpe"], "tpe", "only with method: tpe");
  }
  MCSWEEP_RETURN_IF_ERROR(ParseCmaes(root, file, spec));
  if (root["nsga2"] && spec->method != SweepSpec::Method::kNsga2) {
    return Bad(file, root["nsga2"], "nsga2", "only with method: nsga2");
  }
  if (const YAML::Node n = root["nsga2"]) {
    if (!n.IsMap()) return Bad(file, n, "nsga2", "expected a mapping {population: N}");
    for (const auto& kv : n) {
      if (kv.first.Scalar() != "population") {
        return Bad(file, kv.first, "nsga2." + kv.first.Scalar(),
                   "unknown key; expected population");
      }
    }
    auto population = IntFromNode(n["population"], file, "nsga2.population", 2, 1000);
    if (!population.ok()) return population.status();
    spec->tpe_batch = *population;
  }
  if (const YAML::Node t = root["tpe"]) {
    if (!t.IsMap()) return Bad(file, t, "tpe", "expected a mapping");
    static const std::set<std::string> kKeys = {"batch",  "startup", "candidates", "multivariate",
                                                "metric", "window",  "mode"};
    for (const auto& kv : t) {
      if (kKeys.count(kv.first.Scalar()) == 0) {
        return Bad(file, kv.first, "tpe." + kv.first.Scalar(),
                   "unknown key; expected one of batch, candidates, metric, mode, multivariate, "
                   "startup, window");
      }
    }
    // A batch is proposed in the coordinator's thread, in time batch x candidates x the
    // configurations so far: both bounded so no proposal holds it up for long.
    struct Key {
      const char* name;
      int64_t* out;
      int64_t lo, hi;
    };
    const Key ints[] = {{"batch", &spec->tpe_batch, 1, 1000},
                        {"startup", &spec->tpe_startup, 0, 10000},
                        {"candidates", &spec->tpe_candidates, 1, 1000}};
    for (const Key& k : ints) {
      if (!t[k.name]) continue;
      auto v = IntFromNode(t[k.name], file, std::string("tpe.") + k.name, k.lo, k.hi);
      if (!v.ok()) return v.status();
      *k.out = *v;
    }
    if (const YAML::Node b = t["multivariate"]) {
      if (!b.IsScalar() || (b.Scalar() != "true" && b.Scalar() != "false")) {
        return Bad(file, b, "tpe.multivariate", "expected true or false");
      }
      spec->tpe_multivariate = b.Scalar() == "true";
    }
    // metric, mode and window: the objective's (ParseObjective).
  }
  if (root["seed"]) {
    auto seed = IntFromNode(root["seed"], file, "seed", 0, INT64_MAX);
    if (!seed.ok()) return seed.status();
    spec->sampler_seed = static_cast<uint64_t>(*seed);
  }
  return Status::Ok();
}

// seeds: [..] or repeats: N.
Status ParseSeeds(const YAML::Node& root, const std::string& file, SweepSpec* spec) {
  if (root["seeds"] && root["repeats"]) {
    return Bad(file, root["repeats"], "repeats", "give seeds or repeats, not both");
  }
  if (root["seeds"]) {
    const YAML::Node seeds = root["seeds"];
    if (!seeds.IsSequence() || seeds.size() == 0) {
      return Bad(file, seeds, "seeds", "expected a non-empty list of non-negative integers");
    }
    spec->seeds.clear();
    std::set<uint64_t> seen;
    for (const YAML::Node& s : seeds) {
      auto seed = IntFromNode(s, file, "seeds", 0, INT64_MAX);
      if (!seed.ok()) return seed.status();
      if (!seen.insert(*seed).second) {
        return Bad(file, s, "seeds", "seed " + std::to_string(*seed) + " is listed twice");
      }
      spec->seeds.push_back(static_cast<uint64_t>(*seed));
    }
  } else if (root["repeats"]) {
    auto repeats = IntFromNode(root["repeats"], file, "repeats", 1, 1000000);
    if (!repeats.ok()) return repeats.status();
    spec->seeds.clear();
    for (int64_t i = 0; i < *repeats; ++i) spec->seeds.push_back(static_cast<uint64_t>(i));
  }
  return Status::Ok();
}

// One entry of `parameters:`: a fixed value, a grid axis or (random search) a distribution.
Status ParseParameter(const ParamSpec& p, const YAML::Node& value, const std::string& file,
                      const std::string& path, SweepSpec* spec) {
  const bool is_axis = p.type == ParamType::kIntList ? IsListOfLists(value) : value.IsSequence();
  if (!spec->sampled() && value.IsMap()) {
    // A distribution in a grid, or a misspelt one: say which, not "expected a number".
    const std::string kind = value.size() == 1 ? value.begin()->first.Scalar() : "";
    if (std::find(kDistributions.begin(), kDistributions.end(), kind) != kDistributions.end()) {
      return Bad(
          file, value, path,
          "{" + kind +
              ": ...} is a distribution, drawn from only by a search: add "
              "method: random (or method: tpe) and count: N; a grid takes a value or a list");
    }
    return Bad(file, value, path,
               (kind.empty() ? std::string("got a mapping") : UnknownDistribution(kind)) +
                   "; a parameter takes a value, a list of values, or with method: random or "
                   "tpe {uniform|log_uniform|choice: ...}");
  }
  if (spec->sampled() && (is_axis || value.IsMap())) {
    SweepSpec::Distribution d;
    d.name = p.name;
    MCSWEEP_RETURN_IF_ERROR(ParseDistribution(p, value, file, path, &d));
    spec->distributions.push_back(std::move(d));
  } else if (is_axis) {
    SweepSpec::Axis axis;
    axis.name = p.name;
    if (value.size() == 0) return Bad(file, value, path, "an empty list makes an empty grid");
    for (const YAML::Node& item : value) {
      auto v = ValueFromNode(p, item, file, path);
      if (!v.ok()) return v.status();
      axis.values.push_back(*v);
    }
    spec->axes.push_back(std::move(axis));
  } else {
    auto v = ValueFromNode(p, value, file, path);
    if (!v.ok()) return v.status();
    spec->fixed.emplace_back(p.name, *v);
  }
  return Status::Ok();
}

Status ParseParameters(const YAML::Node& ps, const std::string& file,
                       const std::vector<ParamSpec>& params, SweepSpec* spec) {
  if (!ps.IsMap()) return Bad(file, ps, "parameters", "expected a mapping of parameter names");
  std::vector<std::pair<std::string, YAML::Node>> conditional;  // each one's when:
  for (const auto& kv : ps) {
    const std::string key = kv.first.Scalar();
    const std::string path = "parameters." + key;
    const ParamSpec* p = FindParamSpec(params, key);
    if (p == nullptr) {
      std::string known;
      std::vector<std::string> names;
      for (const ParamSpec& s : params) {
        known += (known.empty() ? "" : ", ") + s.name;
        names.push_back(s.name);
      }
      const auto near = Nearest(key, names);
      return Bad(file, kv.first, path,
                 "unknown parameter for " + spec->algorithm +
                     (near ? " (did you mean " + *near + "?)" : std::string()) +
                     "; known: " + known);
    }
    for (const auto& [fixed_name, v] : spec->fixed) {
      if (fixed_name == key) return Bad(file, kv.first, path, "also given at the top level");
    }
    if (IsSchedule(kv.second)) {
      MCSWEEP_RETURN_IF_ERROR(ParseSchedule(*p, params, kv.second, file, path, spec));
    } else if (HasWhen(kv.second)) {
      YAML::Node inner, when;
      MCSWEEP_RETURN_IF_ERROR(SplitWhen(kv.second, file, path, &inner, &when));
      MCSWEEP_RETURN_IF_ERROR(ParseParameter(*p, inner, file, path, spec));
      conditional.emplace_back(key, when);
    } else {
      MCSWEEP_RETURN_IF_ERROR(ParseParameter(*p, kv.second, file, path, spec));
    }
  }
  return ParseConditions(conditional, file, params, spec);
}

}  // namespace

std::optional<ParamValue> FixedValue(const SweepSpec& spec, const std::vector<ParamSpec>& params,
                                     const std::string& name) {
  for (const auto& [n, v] : spec.fixed) {
    if (n == name) return v;
  }
  for (const SweepSpec::Axis& a : spec.axes) {
    if (a.name == name) return std::nullopt;
  }
  for (const SweepSpec::Distribution& d : spec.distributions) {
    if (d.name == name) return std::nullopt;
  }
  const ParamSpec* p = FindParamSpec(params, name);
  return p == nullptr ? std::nullopt : std::optional<ParamValue>(p->default_value);
}

namespace {

// scheduler.type, with the keys that kind takes (no other is allowed).
StatusOr<SchedulerSpec::Kind> ParseSchedulerKind(const YAML::Node& node, const std::string& file) {
  if (!node.IsMap()) return Bad(file, node, "scheduler", "expected a mapping with a type");
  if (!node["type"]) return Bad(file, node, "scheduler.type", "missing");
  auto type = StringFromNode(node["type"], file, "scheduler.type");
  if (!type.ok()) return type.status();
  static const std::map<std::string, SchedulerSpec::Kind> kKinds = {
      {"median", SchedulerSpec::Kind::kMedian},
      {"successive_halving", SchedulerSpec::Kind::kSuccessiveHalving},
      {"hyperband", SchedulerSpec::Kind::kHyperband},
      {"asha", SchedulerSpec::Kind::kAsha}};
  const auto kind = kKinds.find(*type);
  if (kind == kKinds.end()) {
    return Bad(file, node["type"], "scheduler.type",
               "expected median, successive_halving, hyperband or asha, got '" + *type + "'");
  }
  const std::set<std::string> keys =
      kind->second == SchedulerSpec::Kind::kMedian
          ? std::set<std::string>{"type", "metric",         "window",   "per_job",
                                  "mode", "grace_episodes", "interval", "min_peers"}
          : std::set<std::string>{"type", "metric", "window",      "per_job",
                                  "eta",  "mode",   "min_episodes"};
  for (const auto& kv : node) {
    const std::string key = kv.first.Scalar();
    if (keys.count(key) == 0) {
      std::string known;
      for (const std::string& k : keys) known += (known.empty() ? "" : ", ") + k;
      return Bad(file, kv.first, "scheduler." + key,
                 "unknown key for " + *type + "; expected one of " + known);
    }
  }
  return kind->second;
}

// scheduler.KEY as an integer in [lo, hi] into `out`, which keeps its default when KEY is absent.
Status SchedulerInt(const YAML::Node& node, const std::string& file, const char* key, int64_t lo,
                    int64_t hi, int64_t* out) {
  if (!node[key]) return Status::Ok();
  auto v = IntFromNode(node[key], file, std::string("scheduler.") + key, lo, hi);
  if (!v.ok()) return v.status();
  *out = *v;
  return Status::Ok();
}

// Where the rungs are, for jobs of `episodes` episodes: the median's grace and interval, or the
// halving kinds' eta and first rung.
Status ParseRungs(const YAML::Node& node, const std::string& file, int64_t episodes,
                  SchedulerSpec* s) {
  if (s->kind == SchedulerSpec::Kind::kMedian) {
    s->grace_episodes = s->interval = std::max<int64_t>(1, episodes / 10);
    MCSWEEP_RETURN_IF_ERROR(
        SchedulerInt(node, file, "grace_episodes", 1, episodes - 1, &s->grace_episodes));
    MCSWEEP_RETURN_IF_ERROR(SchedulerInt(node, file, "interval", 1, episodes, &s->interval));
    // Every job pauses at every rung (and the coordinator keeps the list): a bounded number.
    const int64_t rungs = (episodes - 1 - s->grace_episodes) / s->interval + 1;
    if (rungs > kMaxSchedulerRungs) {
      return Bad(file, node, "scheduler",
                 fmt::format("{} rungs (from grace_episodes {} every interval {} up to {} "
                             "episodes); at most {}: take a larger interval",
                             rungs, s->grace_episodes, s->interval, episodes, kMaxSchedulerRungs));
    }
    return SchedulerInt(node, file, "min_peers", 1, 1000000, &s->min_peers);
  }
  MCSWEEP_RETURN_IF_ERROR(SchedulerInt(node, file, "eta", 2, 100, &s->eta));
  s->min_episodes = std::max<int64_t>(1, episodes / (s->eta * s->eta * s->eta));
  MCSWEEP_RETURN_IF_ERROR(
      SchedulerInt(node, file, "min_episodes", 1, episodes - 1, &s->min_episodes));
  if (episodes / s->eta < s->min_episodes) {
    return Bad(file, node, "scheduler.min_episodes",
               fmt::format("no rung fits: the first rung is at least {} episodes and the "
                           "last at most episodes / eta = {}",
                           s->min_episodes, episodes / s->eta));
  }
  return Status::Ok();
}

// scheduler: {type: ..., ...}, every default resolved against the sweep's episodes.
Status ParseScheduler(const YAML::Node& node, const std::string& file,
                      const std::vector<ParamSpec>& params, SweepSpec* spec) {
  auto kind = ParseSchedulerKind(node, file);
  if (!kind.ok()) return kind.status();
  SchedulerSpec s;
  s.kind = *kind;
  const std::optional<ParamValue> episodes_value = FixedValue(*spec, params, "episodes");
  if (!episodes_value) {
    return Bad(file, node, "scheduler",
               "needs the same episodes in every job; episodes is swept here");
  }
  const int64_t episodes = std::get<int64_t>(*episodes_value);
  if (episodes < 2) return Bad(file, node, "scheduler", "needs at least 2 episodes per job");
  MCSWEEP_RETURN_IF_ERROR(SchedulerInt(node, file, "window", 1, episodes, &s.window));
  if (node["per_job"]) {
    const YAML::Node b = node["per_job"];
    if (!b.IsScalar() || (b.Scalar() != "true" && b.Scalar() != "false")) {
      return Bad(file, b, "scheduler.per_job", "expected true or false");
    }
    s.per_job = b.Scalar() == "true";
  }
  MCSWEEP_RETURN_IF_ERROR(ParseRungs(node, file, episodes, &s));
  spec->scheduler = s;
  return Status::Ok();
}

// models: all | none | {best: N, per: sweep | configuration}.
Status ParseModels(const YAML::Node& node, const std::string& file, ModelsRule* rule) {
  constexpr const char* kExpected =
      "expected all, none or a mapping {best: N, per: sweep | configuration}";
  if (node.IsScalar()) {
    if (node.Scalar() == "all") {
      rule->keep = ModelsRule::Keep::kAll;
    } else if (node.Scalar() == "none") {
      rule->keep = ModelsRule::Keep::kNone;
    } else {
      return Bad(file, node, "models", std::string(kExpected) + ", got '" + node.Scalar() + "'");
    }
    return Status::Ok();
  }
  if (!node.IsMap()) return Bad(file, node, "models", kExpected);
  for (const auto& kv : node) {
    const std::string key = kv.first.Scalar();
    if (key != "best" && key != "per") {
      return Bad(file, kv.first, "models." + key, "unknown key; expected best or per");
    }
  }
  if (!node["best"]) return Bad(file, node, "models.best", "missing");
  auto best = IntFromNode(node["best"], file, "models.best", 1, 1000000);
  if (!best.ok()) return best.status();
  rule->keep = ModelsRule::Keep::kBest;
  rule->best = *best;
  if (const YAML::Node per = node["per"]) {
    if (!per.IsScalar() || (per.Scalar() != "sweep" && per.Scalar() != "configuration")) {
      return Bad(file, per, "models.per", "expected sweep or configuration");
    }
    rule->per_configuration = per.Scalar() == "configuration";
  }
  return Status::Ok();
}

StatusOr<SweepSpec> ParseRoot(const YAML::Node& root, const std::string& file,
                              const AlgorithmParams& algorithms) {
  MCSWEEP_RETURN_IF_ERROR(CheckTopLevelKeys(root, file));
  SweepSpec spec;
  auto params = ParseNameAndAlgorithm(root, file, algorithms, &spec);
  if (!params.ok()) return params.status();
  MCSWEEP_RETURN_IF_ERROR(ParseMethod(root, file, &spec));
  MCSWEEP_RETURN_IF_ERROR(ParseSeeds(root, file, &spec));
  for (const char* key : {"episodes", "max_steps"}) {
    if (!root[key]) continue;
    auto v = ValueFromNode(*FindParamSpec(**params, key), root[key], file, key);
    if (!v.ok()) return v.status();
    spec.fixed.emplace_back(key, *v);
  }
  if (root["parameters"]) {
    MCSWEEP_RETURN_IF_ERROR(ParseParameters(root["parameters"], file, **params, &spec));
  }
  const YAML::Node ps = root["parameters"];
  if (!spec.program.empty() && !root["episodes"] && !(ps && ps.IsMap() && ps["episodes"])) {
    return Status::InvalidArgument(file +
                                   ": episodes: missing (a program's jobs need their "
                                   "episode count)");
  }
  if (root["scheduler"]) {
    if (spec.method == SweepSpec::Method::kPbt) {
      return Bad(file, root["scheduler"], "scheduler",
                 "a pbt sweep pauses at its own intervals; it takes no scheduler");
    }
    MCSWEEP_RETURN_IF_ERROR(ParseScheduler(root["scheduler"], file, **params, &spec));
  }
  if (spec.method == SweepSpec::Method::kPbt) {
    MCSWEEP_RETURN_IF_ERROR(ParsePbt(root, file, **params, &spec));
  }
  MCSWEEP_RETURN_IF_ERROR(ParseSearchExtras(root, file, **params, &spec));
  MCSWEEP_RETURN_IF_ERROR(ParseObjective(root, file, **params, &spec));
  MCSWEEP_RETURN_IF_ERROR(CheckSearchObjectives(root, file, &spec));
  MCSWEEP_RETURN_IF_ERROR(CheckSchedules(root, file, **params, spec));
  if (root["models"]) MCSWEEP_RETURN_IF_ERROR(ParseModels(root["models"], file, &spec.models));
  return spec;
}

}  // namespace

std::string SchedulerKindName(SchedulerSpec::Kind kind) {
  switch (kind) {
    case SchedulerSpec::Kind::kMedian:
      return "median";
    case SchedulerSpec::Kind::kSuccessiveHalving:
      return "successive_halving";
    case SchedulerSpec::Kind::kHyperband:
      return "hyperband";
    case SchedulerSpec::Kind::kAsha:
      return "asha";
  }
  return "?";
}

int64_t GridConfigurations(const SweepSpec& spec) {
  std::set<std::map<std::string, ParamValue>> seen;
  std::vector<size_t> index(spec.axes.size(), 0);
  for (bool more = true; more;) {
    std::map<std::string, ParamValue> values(spec.fixed.begin(), spec.fixed.end());
    for (size_t a = 0; a < spec.axes.size(); ++a) {
      values[spec.axes[a].name] = spec.axes[a].values[index[a]];
    }
    RemoveAbsent(spec.conditions, &values);
    seen.insert(std::move(values));
    more = NextGridPoint(spec, &index);
  }
  return static_cast<int64_t>(seen.size());
}

bool NextGridPoint(const SweepSpec& spec, std::vector<size_t>* index) {
  for (size_t a = spec.axes.size(); a-- > 0;) {
    if (++(*index)[a] < spec.axes[a].values.size()) return true;
    (*index)[a] = 0;
  }
  return false;
}

StatusOr<const std::vector<ParamSpec>*> SpecParams(const SweepSpec& spec,
                                                   const AlgorithmParams& algorithms) {
  if (spec.algorithm == kProgramAlgorithm) return &spec.program_params;
  const auto algo = algorithms.find(spec.algorithm);
  if (algo == algorithms.end()) {
    return Status::InvalidArgument("unknown algorithm '" + spec.algorithm + "'");
  }
  return &algo->second;
}

std::string MethodName(SweepSpec::Method method) {
  switch (method) {
    case SweepSpec::Method::kGrid:
      return "grid";
    case SweepSpec::Method::kRandom:
      return "random";
    case SweepSpec::Method::kTpe:
      return "tpe";
    case SweepSpec::Method::kPbt:
      return "pbt";
    case SweepSpec::Method::kNsga2:
      return "nsga2";
    case SweepSpec::Method::kCmaes:
      return "cmaes";
  }
  return "?";
}

bool ValuesSpanDecades(const std::vector<double>& values) {
  if (values.empty()) return false;
  double lowest = INFINITY, highest = -INFINITY;
  for (const double v : values) {
    if (!(v > 0) || !std::isfinite(v)) return false;
    lowest = std::min(lowest, v);
    highest = std::max(highest, v);
  }
  return highest / lowest > 100;
}

std::vector<std::string> LogScaleParameters(const SweepSpec& spec) {
  std::vector<std::string> out;
  for (const SweepSpec::Distribution& d : spec.distributions) {
    if (d.draw == SweepSpec::Draw::kLogUniform) out.push_back(d.name);
  }
  for (const SweepSpec::Axis& axis : spec.axes) {
    std::vector<double> numbers;
    for (const ParamValue& v : axis.values) {
      if (const auto* i = std::get_if<int64_t>(&v)) numbers.push_back(static_cast<double>(*i));
      if (const auto* d = std::get_if<double>(&v)) numbers.push_back(*d);
    }
    if (numbers.size() == axis.values.size() && ValuesSpanDecades(numbers)) {
      out.push_back(axis.name);
    }
  }
  return out;
}

int64_t SweepSpec::JobCount() const {
  constexpr int64_t kCap = INT64_MAX / 4;
  int64_t configs = 1;
  if (sampled()) {
    configs = count;
  } else {
    for (const Axis& a : axes) {
      configs = configs > kCap / static_cast<int64_t>(a.values.size())
                    ? kCap
                    : configs * static_cast<int64_t>(a.values.size());
    }
    // With conditional parameters, the combinations that exist (counted where there are few
    // enough to walk; more are over any job limit).
    if (!conditions.empty() && configs <= kMaxWalkedGrid) configs = GridConfigurations(*this);
  }
  const int64_t n = static_cast<int64_t>(seeds.size());
  return configs > kCap / n ? kCap : configs * n;
}

namespace {

StatusOr<std::string> SetTopLevelInt(const std::string& text, const std::string& key, int64_t value,
                                     bool must_exist) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Status::InvalidArgument("line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  const YAML::Node node = root.IsMap() ? root[key] : YAML::Node();
  if (!node && !must_exist && root.IsMap()) {
    return text + (text.empty() || text.back() == '\n' ? "" : "\n") + key + ": " +
           std::to_string(value) + "\n";
  }
  if (!node || !node.IsScalar()) return Status::InvalidArgument(key + ": not in the file");
  const auto at = static_cast<size_t>(node.Mark().pos);
  size_t end = at;
  while (end < text.size() && text[end] >= '0' && text[end] <= '9') ++end;
  if (end == at || node.Scalar() != text.substr(at, end - at)) {
    return Status::InvalidArgument("line " + std::to_string(node.Mark().line + 1) + ": " + key +
                                   ": not written as a plain integer");
  }
  return text.substr(0, at) + std::to_string(value) + text.substr(end);
}

}  // namespace

StatusOr<std::string> WithCount(const std::string& text, int64_t count) {
  return SetTopLevelInt(text, "count", count, /*must_exist=*/true);
}

StatusOr<std::string> WithTopLevelInt(const std::string& text, const std::string& key,
                                      int64_t value) {
  return SetTopLevelInt(text, key, value, /*must_exist=*/false);
}

StatusOr<SweepSpec> ParseSweepSpec(const std::string& text, const std::string& file,
                                   const AlgorithmParams& algorithms) {
  if (text.size() > kMaxSweepFileBytes) {
    return Status::InvalidArgument(file + ": " + std::to_string(text.size()) +
                                   " bytes; a sweep file has at most 1 MiB");
  }
  MCSWEEP_RETURN_IF_ERROR(CheckUtf8(text, file));
  std::vector<YAML::Node> documents;
  try {
    MCSWEEP_RETURN_IF_ERROR(CheckAliases(text, file, kMaxSweepNodes));
    documents = YAML::LoadAll(text);
  } catch (const YAML::Exception& e) {
    return Status::InvalidArgument(file + ":" + std::to_string(e.mark.line + 1) +
                                   ": YAML syntax error: " + e.msg);
  }
  if (documents.size() > 1) {
    return Status::InvalidArgument(Where(file, documents[1]) +
                                   ": a second YAML document; a sweep file holds one");
  }
  const YAML::Node root = documents.empty() ? YAML::Node() : documents[0];
  try {
    MCSWEEP_RETURN_IF_ERROR(CheckNoDuplicateKeys(root, file, ""));
    return ParseRoot(root, file, algorithms);
  } catch (const YAML::Exception& e) {
    return Status::InvalidArgument(file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

}  // namespace mcsweep
