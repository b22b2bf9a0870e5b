// A search's extras in a sweep file: the configurations it runs first (`enqueue:`), the earlier
// sweep it learns from (`start_from:`), where it stops (`budget:`) and how many of its jobs run at
// once (`max_concurrent:`). Internal to ParseSweepSpec (sweep_spec_parts.h).
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <string>

#include "common/cmaes.h"
#include "common/sweep_spec_parts.h"
#include "common/text.h"
#include "common/yaml_nodes.h"

namespace mcsweep {
namespace {

// The longest path `start_from.db` may name.
constexpr size_t kMaxPathBytes = 4096;

const SweepSpec::Distribution* FindDistribution(const SweepSpec& spec, const std::string& name) {
  for (const SweepSpec::Distribution& d : spec.distributions) {
    if (d.name == name) return &d;
  }
  return nullptr;
}

// One item of `enqueue:` (at `path`): a mapping of sampled parameters to values they can take.
StatusOr<GivenConfiguration> ParseGiven(const YAML::Node& item, const std::string& file,
                                        const std::string& path,
                                        const std::vector<ParamSpec>& params,
                                        const SweepSpec& spec) {
  if (!item.IsMap() || item.size() == 0) {
    return Bad(file, item, path, "expected a mapping of sampled parameters to values");
  }
  GivenConfiguration given;
  for (const auto& kv : item) {
    const std::string name = kv.first.Scalar();
    const std::string key = path + "." + name;
    const SweepSpec::Distribution* d = FindDistribution(spec, name);
    if (d == nullptr) {
      std::string sampled;
      for (const auto& s : spec.distributions) sampled += (sampled.empty() ? "" : ", ") + s.name;
      return Bad(
          file, kv.first, key,
          FindParamSpec(params, name) == nullptr
              ? "unknown parameter; expected one of the sampled ones: " + sampled
              : "not sampled in this sweep (the same in every job); expected one of " + sampled);
    }
    auto v = ValueFromNode(*FindParamSpec(params, name), kv.second, file, key);
    if (!v.ok()) return v.status();
    if (!DistributionHolds(*d, *v)) {
      return Bad(file, kv.second, key,
                 FormatParamValue(*v) + " is outside its distribution (" +
                     (d->draw == ParamDraw::kChoice
                          ? std::string("one of its choices")
                          : "[" + FormatDouble(d->lo) + ", " + FormatDouble(d->hi) + "]") +
                     ")");
    }
    given.emplace_back(name, *std::move(v));
  }
  return given;
}

Status ParseEnqueue(const YAML::Node& node, const std::string& file,
                    const std::vector<ParamSpec>& params, SweepSpec* spec) {
  using M = SweepSpec::Method;
  if (!spec->sampled() || spec->method == M::kPbt) {
    return Bad(file, node, "enqueue", "only with method: random, tpe, nsga2 or cmaes");
  }
  if (!node.IsSequence() || node.size() == 0) {
    return Bad(file, node, "enqueue", "expected a non-empty list of configurations");
  }
  if (static_cast<int64_t>(node.size()) > spec->count) {
    return Bad(file, node, "enqueue",
               std::to_string(node.size()) + " configurations; expected at most its count, " +
                   std::to_string(spec->count));
  }
  for (size_t i = 0; i < node.size(); ++i) {
    auto given = ParseGiven(node[i], file, "enqueue[" + std::to_string(i) + "]", params, *spec);
    if (!given.ok()) return given.status();
    spec->enqueued.push_back(*std::move(given));
  }
  return Status::Ok();
}

Status ParseStartFrom(const YAML::Node& node, const std::string& file, SweepSpec* spec) {
  if (spec->method != SweepSpec::Method::kTpe) {
    return Bad(file, node, "start_from", "only with method: tpe");
  }
  if (!node.IsMap()) return Bad(file, node, "start_from", "expected {db: FILE, sweep: ID}");
  for (const auto& kv : node) {
    const std::string key = kv.first.Scalar();
    if (key != "db" && key != "sweep") {
      return Bad(file, kv.first, "start_from." + key, "unknown key; expected db or sweep");
    }
  }
  if (!node["db"]) return Bad(file, node, "start_from.db", "missing: the database file to read");
  if (!node["sweep"]) return Bad(file, node, "start_from.sweep", "missing: the sweep's id there");
  auto db = StringFromNode(node["db"], file, "start_from.db");
  if (!db.ok()) return db.status();
  if (db->size() > kMaxPathBytes || db->find('\0') != std::string::npos) {
    return Bad(file, node["db"], "start_from.db",
               "expected a file's path of at most " + std::to_string(kMaxPathBytes) + " bytes");
  }
  auto sweep = IntFromNode(node["sweep"], file, "start_from.sweep", 1, INT64_MAX);
  if (!sweep.ok()) return sweep.status();
  spec->start_from = WarmStart{*db, *sweep};
  return Status::Ok();
}

Status ParseBudget(const YAML::Node& node, const std::string& file, SweepSpec* spec) {
  using M = SweepSpec::Method;
  if (!spec->sampled() || spec->method == M::kPbt) {
    return Bad(file, node, "budget", "only with method: random, tpe, nsga2 or cmaes");
  }
  if (!node.IsMap() || node.size() == 0) {
    return Bad(file, node, "budget", "expected a mapping of seconds, target or max_failed");
  }
  SearchBudget budget;
  for (const auto& kv : node) {
    const std::string key = "budget." + kv.first.Scalar();
    const std::string name = kv.first.Scalar();
    if (name == "max_failed") {
      auto v = IntFromNode(kv.second, file, key, 1, 100000000);
      if (!v.ok()) return v.status();
      budget.max_failed = *v;
    } else if (name == "batch") {
      if (spec->method != M::kRandom) {
        return Bad(file, kv.first, key,
                   "only for a random search (a search's batch is its tpe.batch or "
                   "nsga2.population)");
      }
      auto v = IntFromNode(kv.second, file, key, 1, 1000);
      if (!v.ok()) return v.status();
      spec->tpe_batch = *v;
    } else if (name == "seconds" || name == "target") {
      const auto v = kv.second.IsScalar() ? ParseDouble(kv.second.Scalar()) : std::nullopt;
      if (!v || !std::isfinite(*v) || (name == "seconds" && (*v <= 0 || *v > 1e9))) {
        return Bad(file, kv.second, key,
                   name == "seconds" ? "expected a number of seconds in (0, 1e9]"
                                     : "expected a finite number (the objective's value)");
      }
      (name == "seconds" ? budget.seconds : budget.target.emplace()) = *v;
    } else {
      return Bad(file, kv.first, key, "unknown key; expected seconds, target, max_failed or batch");
    }
  }
  spec->budget = budget;
  return Status::Ok();
}

// `resources: {cpus: N, gpus: K, memory_mib: M}`, each a count in its bounds or `{param: NAME}`,
// an integer parameter of the trainer (or of the program) whose value each job has.
Status ParseResources(const YAML::Node& node, const std::string& file,
                      const std::vector<ParamSpec>& params, SweepSpec* spec) {
  if (!node.IsMap()) {
    return Bad(file, node, "resources", "expected a mapping of cpus, gpus and memory_mib");
  }
  struct Key {
    const char* name;
    int64_t lo, hi;
    ResourceAmount* amount;
  };
  ResourcesSpec& r = spec->resources;
  const Key keys[] = {{"cpus", 1, kMaxJobCpus, &r.cpus},
                      {"gpus", 0, kMaxJobGpus, &r.gpus},
                      {"memory_mib", 0, kMaxJobMemoryMib, &r.memory_mib}};
  for (const auto& kv : node) {
    const std::string name = kv.first.Scalar();
    const Key* key = nullptr;
    for (const Key& k : keys) {
      if (name == k.name) key = &k;
    }
    const std::string path = "resources." + name;
    if (key == nullptr)
      return Bad(file, kv.first, path, "unknown key; expected cpus, gpus or memory_mib");
    if (kv.second.IsMap()) {
      const YAML::Node p = kv.second["param"];
      if (kv.second.size() != 1 || !p || !p.IsScalar()) {
        return Bad(file, kv.second, path, "expected a count or {param: NAME}");
      }
      const ParamSpec* found = FindParamSpec(params, p.Scalar());
      if (found == nullptr || found->type != ParamType::kInt) {
        return Bad(file, p, path + ".param",
                   "'" + p.Scalar() + "' is no integer parameter of the sweep's " +
                       (spec->program.empty() ? "trainer" : "program"));
      }
      *key->amount = {0, p.Scalar()};
      continue;
    }
    auto v = IntFromNode(kv.second, file, path, key->lo, key->hi);
    if (!v.ok()) return v.status();
    *key->amount = {*v, ""};
  }
  r.given = true;
  return Status::Ok();
}

}  // namespace

Status ParseSearchExtras(const YAML::Node& root, const std::string& file,
                         const std::vector<ParamSpec>& params, SweepSpec* spec) {
  if (root["enqueue"]) MCSWEEP_RETURN_IF_ERROR(ParseEnqueue(root["enqueue"], file, params, spec));
  if (root["start_from"]) MCSWEEP_RETURN_IF_ERROR(ParseStartFrom(root["start_from"], file, spec));
  if (root["budget"]) MCSWEEP_RETURN_IF_ERROR(ParseBudget(root["budget"], file, spec));
  if (root["resources"]) {
    MCSWEEP_RETURN_IF_ERROR(ParseResources(root["resources"], file, params, spec));
  }
  if (const YAML::Node n = root["max_concurrent"]) {
    auto v = IntFromNode(n, file, "max_concurrent", 0, kMaxConcurrentLimit);
    if (!v.ok()) return v.status();
    spec->max_concurrent = *v;
  }
  return Status::Ok();
}

Status CheckSearchObjectives(const YAML::Node& root, const std::string& file, SweepSpec* spec) {
  // The target is the first objective's value; with several, no one score reaches it.
  if (spec->budget && spec->budget->target && !spec->objectives.empty()) {
    return Bad(
        file, root["budget"]["target"], "budget.target",
        "a target needs one objective; this sweep has " + std::to_string(spec->objectives.size()));
  }
  if (spec->method != SweepSpec::Method::kCmaes) return Status::Ok();
  // CMA-ES moves a mean through a space of numbers, ranked by one score.
  if (!spec->objectives.empty()) {
    return Bad(file, root["objectives"], "objectives",
               "CMA-ES ranks by one objective; for several use method: tpe or nsga2");
  }
  for (const SweepSpec::Distribution& d : spec->distributions) {
    if (d.draw == ParamDraw::kChoice) {
      return Bad(file, root["parameters"][d.name], "parameters." + d.name,
                 "CMA-ES covers real and integer ranges ({uniform: ...} or {log_uniform: ...}); "
                 "a choice needs method: tpe");
    }
  }
  if (spec->distributions.empty()) {
    return Bad(file, root["method"], "method", "cmaes needs a parameter to search");
  }
  spec->tpe_batch = spec->cma_population > 0 ? spec->cma_population
                                             : CmaDefaultPopulation(spec->distributions.size());
  return Status::Ok();
}

}  // namespace mcsweep
