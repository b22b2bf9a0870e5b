// Conditional parameters in a sweep file: `when:` on a parameter, and the trainer's own
// conditions (ParamSpec::only_when), checked and put in an order where each parameter comes
// after those it depends on. Internal to ParseSweepSpec (sweep_spec_parts.h), but for
// RemoveAbsent and WithoutAbsent, which every expansion of a conditional sweep uses.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <functional>
#include <map>
#include <set>
#include <string>

#include "common/sweep_spec_parts.h"
#include "common/text.h"
#include "common/yaml_nodes.h"

namespace mcsweep {
namespace {

// What a parameter that exists only where another has a value says of it, for messages.
std::string ValuesText(const std::vector<ParamValue>& values) {
  std::string out;
  for (const ParamValue& v : values) out += (out.empty() ? "" : " or ") + FormatParamValue(v);
  return out;
}

// Whether parameter `name` varies across the sweep's jobs (an axis or a distribution).
bool Varies(const SweepSpec& spec, const std::string& name) {
  return std::any_of(spec.axes.begin(), spec.axes.end(),
                     [&](const SweepSpec::Axis& a) { return a.name == name; }) ||
         std::any_of(spec.distributions.begin(), spec.distributions.end(),
                     [&](const SweepSpec::Distribution& d) { return d.name == name; });
}

// Whether the file gives parameter `name` (a value, an axis or a distribution).
bool Mentioned(const SweepSpec& spec, const std::string& name) {
  return Varies(spec, name) || std::any_of(spec.fixed.begin(), spec.fixed.end(),
                                           [&](const auto& f) { return f.first == name; });
}

// Whether `name` can have `v` in some job of `spec`: its fixed value (given or the trainer's
// default), one of its axis's values, a value its distribution can give.
bool CanTake(const SweepSpec& spec, const std::vector<ParamSpec>& params, const std::string& name,
             const ParamValue& v) {
  for (const SweepSpec::Axis& a : spec.axes) {
    if (a.name == name) return std::find(a.values.begin(), a.values.end(), v) != a.values.end();
  }
  for (const SweepSpec::Distribution& d : spec.distributions) {
    if (d.name == name) return DistributionHolds(d, v);
  }
  const std::optional<ParamValue> fixed = FixedValue(spec, params, name);
  return fixed && *fixed == v;
}

// One `when:` (at `path`, of parameter `name`): each parameter it names and the values that
// let `name` exist.
StatusOr<std::vector<ParamCondition>> ParseWhen(const std::string& name, const YAML::Node& when,
                                                const std::string& file, const std::string& path,
                                                const std::vector<ParamSpec>& params,
                                                const SweepSpec& spec) {
  if (!when.IsMap() || when.size() == 0) {
    return Bad(file, when, path, "expected a mapping of parameters to the values it exists at");
  }
  std::vector<ParamCondition> out;
  for (const auto& kv : when) {
    const std::string parent = kv.first.Scalar();
    const std::string key = path + "." + parent;
    const ParamSpec* p = FindParamSpec(params, parent);
    if (p == nullptr) return Bad(file, kv.first, key, "unknown parameter");
    if (parent == name) return Bad(file, kv.first, key, "a parameter cannot depend on itself");
    ParamCondition c;
    c.param = parent;
    const bool many = kv.second.IsSequence() && p->type != ParamType::kIntList;
    std::vector<YAML::Node> items;
    if (many) {
      for (const YAML::Node& item : kv.second) items.push_back(item);
    } else {
      items.push_back(kv.second);
    }
    if (items.empty()) return Bad(file, kv.second, key, "expected a value or a list of values");
    for (const YAML::Node& item : items) {
      auto v = ValueFromNode(*p, item, file, key);
      if (!v.ok()) return v.status();
      if (!CanTake(spec, params, parent, *v)) {
        return Bad(file, item, key,
                   FormatParamValue(*v) + " is a value " + parent + " has in no job of this sweep");
      }
      c.values.push_back(*std::move(v));
    }
    out.push_back(std::move(c));
  }
  return out;
}

// The trainer's conditions on the sweep's parameters where the sweep varies what they name; a
// parameter the file gives that the trainer reads in none of its jobs is refused.
Status AddTrainersConditions(const std::string& file, const std::vector<ParamSpec>& params,
                             std::map<std::string, ConditionalParam>* by_name,
                             const SweepSpec& spec) {
  for (const ParamSpec& p : params) {
    for (const ParamCondition& c : p.only_when) {
      if (!Varies(spec, c.param)) {
        // The same in every job: it always holds, or never (then none lists the parameter).
        const std::optional<ParamValue> fixed = FixedValue(spec, params, c.param);
        if (fixed && std::find(c.values.begin(), c.values.end(), *fixed) != c.values.end()) {
          continue;
        }
        if (Mentioned(spec, p.name)) {
          return Status::InvalidArgument(
              file + ": parameters." + p.name + ": " + spec.algorithm + " reads it only where " +
              c.param + " is " + ValuesText(c.values) + ", and " + c.param + " is " +
              (fixed ? FormatParamValue(*fixed) : std::string("absent")) +
              " in every job; leave it out");
        }
      }
      ConditionalParam& cp = (*by_name)[p.name];
      cp.name = p.name;
      cp.when.push_back(c);
    }
  }
  return Status::Ok();
}

// A condition on a parameter the same in every job that has the value always holds: dropped,
// so each left names a parameter that varies, is itself conditional, or never has the value.
void DropConditionsThatAlwaysHold(const SweepSpec& spec, const std::vector<ParamSpec>& params,
                                  std::map<std::string, ConditionalParam>* by_name) {
  for (bool changed = true; changed;) {  // until none is dropped (one may free another)
    changed = false;
    for (auto it = by_name->begin(); it != by_name->end();) {
      std::vector<ParamCondition>& when = it->second.when;
      when.erase(std::remove_if(when.begin(), when.end(),
                                [&](const ParamCondition& c) {
                                  if (Varies(spec, c.param) || by_name->count(c.param) > 0) {
                                    return false;
                                  }
                                  const auto fixed = FixedValue(spec, params, c.param);
                                  return fixed && std::find(c.values.begin(), c.values.end(),
                                                            *fixed) != c.values.end();
                                }),
                 when.end());
      changed = changed || when.empty();
      it = when.empty() ? by_name->erase(it) : std::next(it);
    }
  }
}

}  // namespace

Status SplitWhen(const YAML::Node& value, const std::string& file, const std::string& path,
                 YAML::Node* inner, YAML::Node* when) {
  static const std::set<std::string> kKinds = {"uniform", "log_uniform", "choice", "values",
                                               "value"};
  std::string kind;
  for (const auto& kv : value) {
    const std::string k = kv.first.Scalar();
    if (k == "when") continue;
    if (!kind.empty() || kKinds.count(k) == 0) {
      return Bad(file, kv.first, path + "." + k,
                 "with when:, expected one of uniform, log_uniform, choice (a search), values (a "
                 "list) or value (one value)");
    }
    kind = k;
  }
  if (kind.empty()) {
    return Bad(file, value, path,
               "when: needs what the parameter is where it exists: values, "
               "value, or a search's uniform, log_uniform or choice");
  }
  *when = value["when"];
  if (kind == "values" || kind == "value") {
    *inner = value[kind];
  } else {
    YAML::Node rebuilt(YAML::NodeType::Map);
    rebuilt[kind] = value[kind];
    *inner = rebuilt;
  }
  return Status::Ok();
}

Status ParseConditions(const std::vector<std::pair<std::string, YAML::Node>>& pending,
                       const std::string& file, const std::vector<ParamSpec>& params,
                       SweepSpec* spec) {
  using M = SweepSpec::Method;
  const bool allowed =
      spec->method == M::kGrid || spec->method == M::kRandom || spec->method == M::kTpe;
  if (!pending.empty() && !allowed) {
    return Bad(file, pending.front().second, "parameters." + pending.front().first + ".when",
               "conditional parameters need method grid, random or tpe");
  }
  if (!pending.empty() && spec->tpe_multivariate) {
    return Bad(file, pending.front().second, "parameters." + pending.front().first + ".when",
               "the multivariate TPE models every parameter at once; conditional parameters "
               "need the univariate one (tpe.multivariate: false)");
  }
  std::map<std::string, ConditionalParam> by_name;
  std::map<std::string, YAML::Node> nodes;
  for (const auto& [name, when] : pending) {
    const std::string path = "parameters." + name + ".when";
    if (name == "episodes" || name == "max_steps") {
      return Bad(file, when, path, "every job needs its " + name);
    }
    auto conditions = ParseWhen(name, when, file, path, params, *spec);
    if (!conditions.ok()) return conditions.status();
    by_name[name] = {name, *std::move(conditions), true};
    nodes[name] = when;
  }
  // PBT and NSGA-II give every member every parameter.
  if (allowed) MCSWEEP_RETURN_IF_ERROR(AddTrainersConditions(file, params, &by_name, *spec));

  DropConditionsThatAlwaysHold(*spec, params, &by_name);
  // Each after the ones it names (depth first, in file order); a cycle is refused.
  std::map<std::string, int> state;  // 1: being visited, 2: done
  std::function<Status(const std::string&, std::vector<std::string>&)> visit =
      [&](const std::string& name, std::vector<std::string>& chain) -> Status {
    const auto it = by_name.find(name);
    if (it == by_name.end() || state[name] == 2) return Status::Ok();
    chain.push_back(name);
    if (state[name] == 1) {
      std::string cycle;
      for (const std::string& c : chain) cycle += (cycle.empty() ? "" : " when ") + c;
      const std::string& first = chain.front();
      return Bad(file, nodes.count(first) ? nodes[first] : YAML::Node(),
                 "parameters." + first + ".when", "a cycle: " + cycle);
    }
    state[name] = 1;
    for (const ParamCondition& c : it->second.when) MCSWEEP_RETURN_IF_ERROR(visit(c.param, chain));
    state[name] = 2;
    chain.pop_back();
    spec->conditions.push_back(it->second);
    return Status::Ok();
  };
  for (const auto& [name, when] : pending) {
    std::vector<std::string> chain;
    MCSWEEP_RETURN_IF_ERROR(visit(name, chain));
  }
  for (const auto& [name, unused] : by_name) {
    std::vector<std::string> chain;
    MCSWEEP_RETURN_IF_ERROR(visit(name, chain));
  }
  return Status::Ok();
}

void RemoveAbsent(const std::vector<ConditionalParam>& conditions,
                  std::map<std::string, ParamValue>* values) {
  for (const ConditionalParam& c : conditions) {
    for (const ParamCondition& when : c.when) {
      const auto it = values->find(when.param);
      if (it == values->end() ||
          std::find(when.values.begin(), when.values.end(), it->second) == when.values.end()) {
        values->erase(c.name);
        break;
      }
    }
  }
}

ParamSet WithoutAbsent(const SweepSpec& spec, const ParamSet& set) {
  if (spec.conditions.empty()) return set;
  std::map<std::string, ParamValue> values = set.values();
  RemoveAbsent(spec.conditions, &values);
  ParamSet out;
  for (auto& [name, value] : values) out.Set(name, std::move(value));
  return out;
}

}  // namespace mcsweep
