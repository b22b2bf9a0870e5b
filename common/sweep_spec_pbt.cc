// The parts of a sweep file that change parameters during a run: population-based training's
// `pbt:` section, and parameter schedules (`lr: {schedule: {0: 0.001, 500: 0.0005}}`).
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "common/sweep_spec_parts.h"
#include "common/text.h"
#include "common/yaml_nodes.h"

namespace mcsweep {
namespace {

// "alpha, gamma, epsilon": the parameters of `params` a run can change.
std::string ChangeableNames(const std::vector<ParamSpec>& params) {
  std::string out;
  for (const ParamSpec& p : params) {
    if (p.can_change) out += (out.empty() ? "" : ", ") + p.name;
  }
  return out.empty() ? std::string("none") : out;
}

// OK when `p` can change during a run of `spec`'s trainer; else "NAME cannot change ...".
Status CheckChangeable(const ParamSpec& p, const std::vector<ParamSpec>& params,
                       const SweepSpec& spec, const std::string& file, const YAML::Node& at,
                       const std::string& key) {
  if (!spec.program.empty()) {
    return Bad(file, at, key, "a program's parameters cannot change during a run");
  }
  if (p.can_change) return Status::Ok();
  return Bad(file, at, key,
             p.name + " cannot change during a run; " + spec.algorithm +
                 " can change: " + ChangeableNames(params));
}

// The jobs' episodes, when every job has the same.
std::optional<int64_t> FixedEpisodes(const SweepSpec& spec, const std::vector<ParamSpec>& params) {
  const std::optional<ParamValue> v = FixedValue(spec, params, "episodes");
  if (!v || !std::holds_alternative<int64_t>(*v)) return std::nullopt;
  return std::get<int64_t>(*v);
}

// pbt.KEY as a real number in [lo, hi] (lo excluded when `lo_open`) into `out`, kept when absent.
Status PbtReal(const YAML::Node& section, const std::string& file, const char* key, double lo,
               bool lo_open, double hi, const std::string& why, double* out) {
  const YAML::Node node = section[key];
  if (!node) return Status::Ok();
  const std::optional<double> v = node.IsScalar() ? ParseDouble(node.Scalar()) : std::nullopt;
  if (!v || !std::isfinite(*v) || (lo_open ? *v <= lo : *v < lo) || *v > hi) {
    return Bad(file, node, std::string("pbt.") + key,
               fmt::format("expected a number in {}{:g}, {:g}]{}, got '{}'", lo_open ? "(" : "[",
                           lo, hi, why, node.IsScalar() ? node.Scalar() : "a collection"));
  }
  *out = *v;
  return Status::Ok();
}

// The node of parameters.NAME's key, for messages.
YAML::Node ParameterKey(const YAML::Node& root, const std::string& name) {
  const YAML::Node ps = root["parameters"];
  if (ps && ps.IsMap()) {
    for (const auto& kv : ps) {
      if (kv.first.Scalar() == name) return kv.first;
    }
  }
  return root;
}

// The `mutations` of the pbt section `section`.
Status ParseMutations(const YAML::Node& section, const std::string& file,
                      const std::vector<ParamSpec>& params, SweepSpec* spec, PbtSpec* pbt) {
  const YAML::Node node = section["mutations"];
  if (!node) {  // named at the section: a missing node has no place of its own
    return Bad(file, section, "pbt.mutations",
               "missing: which parameters may change, each with what to resample it from "
               "(can change: " +
                   ChangeableNames(params) + ")");
  }
  if (!node.IsMap() || node.size() == 0) {
    return Bad(file, node, "pbt.mutations",
               "expected a mapping of parameters to distributions or lists");
  }
  for (const auto& kv : node) {
    const std::string name = kv.first.Scalar();
    const std::string key = "pbt.mutations." + name;
    const ParamSpec* p = FindParamSpec(params, name);
    if (p == nullptr) {
      return Bad(file, kv.first, key,
                 "unknown parameter for " + spec->algorithm +
                     "; those that can change: " + ChangeableNames(params));
    }
    MCSWEEP_RETURN_IF_ERROR(CheckChangeable(*p, params, *spec, file, kv.first, key));
    ParamDistribution d;
    d.name = name;
    MCSWEEP_RETURN_IF_ERROR(ParseDistribution(*p, kv.second, file, key, &d));
    // Not given under parameters: its members start from draws of it (as Ray Tune's do).
    const bool given = std::any_of(spec->fixed.begin(), spec->fixed.end(),
                                   [&](const auto& f) { return f.first == name; }) ||
                       std::any_of(spec->distributions.begin(), spec->distributions.end(),
                                   [&](const ParamDistribution& g) { return g.name == name; });
    if (!given) spec->distributions.push_back(d);
    pbt->mutations.push_back(std::move(d));
  }
  return Status::Ok();
}

Status ParseFactors(const YAML::Node& node, const std::string& file, PbtSpec* pbt) {
  if (!node) return Status::Ok();
  constexpr size_t kMaxFactors = 16;
  if (!node.IsSequence() || node.size() == 0 || node.size() > kMaxFactors) {
    return Bad(file, node, "pbt.factors",
               fmt::format("expected a list of 1 to {} positive numbers", kMaxFactors));
  }
  pbt->factors.clear();
  for (const YAML::Node& item : node) {
    const std::optional<double> v = item.IsScalar() ? ParseDouble(item.Scalar()) : std::nullopt;
    if (!v || !std::isfinite(*v) || !(*v > 0) || *v > 1000) {
      return Bad(file, item, "pbt.factors", "expected a positive number up to 1000");
    }
    pbt->factors.push_back(*v);
  }
  return Status::Ok();
}

// pbt.window: the episodes before a generation its members' objective averages (pbt.metric is
// the objective's, ParseObjective).
Status ParseWindow(const YAML::Node& t, const std::string& file, PbtSpec* out) {
  PbtSpec& pbt = *out;
  pbt.window = std::min<int64_t>(100, pbt.interval);
  if (t["window"]) {
    // Within the interval: before the generation where a member took another's state, its
    // stored episodes are its own, not those of the line it now continues.
    auto window = IntFromNode(t["window"], file, "pbt.window", 1, pbt.interval);
    if (!window.ok()) return window.status();
    pbt.window = *window;
  }
  return Status::Ok();
}

}  // namespace

int64_t PbtSpec::QuantileMembers(int64_t members) const {
  const auto n = static_cast<int64_t>(std::ceil(static_cast<double>(members) * quantile - 1e-9));
  return std::min(n, members / 2);
}

Status ParseSchedule(const ParamSpec& p, const std::vector<ParamSpec>& params,
                     const YAML::Node& value, const std::string& file, const std::string& path,
                     SweepSpec* spec) {
  const YAML::Node points = value["schedule"];
  const std::string key = path + ".schedule";
  MCSWEEP_RETURN_IF_ERROR(CheckChangeable(p, params, *spec, file, value, path));
  if (!points.IsMap() || points.size() == 0) {
    return Bad(file, points, key, "expected a mapping of episodes to values, {0: ..., 500: ...}");
  }
  if (static_cast<int64_t>(points.size()) > kMaxScheduleChanges + 1) {
    return Bad(file, points, key,
               fmt::format("{} points; at most {}", points.size(), kMaxScheduleChanges + 1));
  }
  ParamScheduleSpec schedule;
  schedule.name = p.name;
  for (const auto& kv : points) {
    const std::optional<int64_t> episode =
        kv.first.IsScalar() ? ParseInt(kv.first.Scalar()) : std::nullopt;
    if (!episode || *episode < 0) {
      return Bad(file, kv.first, key,
                 "expected an episode number (0 or more) as each key, got '" +
                     (kv.first.IsScalar() ? kv.first.Scalar() : std::string("a collection")) + "'");
    }
    if (schedule.points.empty() && *episode != 0) {
      return Bad(file, kv.first, key,
                 fmt::format("starts at episode {}; a schedule starts at 0 (the value the run "
                             "begins with)",
                             *episode));
    }
    if (!schedule.points.empty() && *episode <= schedule.points.back().first) {
      return Bad(file, kv.first, key,
                 fmt::format("episode {} after episode {}; the episodes ascend", *episode,
                             schedule.points.back().first));
    }
    auto v = ValueFromNode(p, kv.second, file, key + "." + kv.first.Scalar());
    if (!v.ok()) return v.status();
    schedule.points.emplace_back(*episode, *v);
  }
  spec->fixed.emplace_back(p.name, schedule.points.front().second);
  spec->schedules.push_back(std::move(schedule));
  return Status::Ok();
}

Status CheckSchedules(const YAML::Node& root, const std::string& file,
                      const std::vector<ParamSpec>& params, const SweepSpec& spec) {
  if (spec.schedules.empty()) return Status::Ok();
  const ParamScheduleSpec& first = spec.schedules.front();
  const std::string key = "parameters." + first.name;
  if (spec.method == SweepSpec::Method::kPbt) {
    return Bad(file, ParameterKey(root, first.name), key,
               "a pbt sweep changes its parameters by its mutations; a schedule is for a sweep "
               "of its own (mcsweep replay writes one)");
  }
  const std::optional<int64_t> episodes = FixedEpisodes(spec, params);
  if (!episodes) {
    return Bad(file, ParameterKey(root, first.name), key,
               "a schedule needs the same episodes in every job; episodes is swept here");
  }
  for (const ParamScheduleSpec& s : spec.schedules) {
    if (s.points.back().first >= *episodes) {
      return Bad(file, ParameterKey(root, s.name), "parameters." + s.name + ".schedule",
                 fmt::format("episode {} is past the jobs' last (episodes: {}, counted from 0)",
                             s.points.back().first, *episodes));
    }
  }
  return Status::Ok();
}

Status ParsePbt(const YAML::Node& root, const std::string& file,
                const std::vector<ParamSpec>& params, SweepSpec* spec) {
  const YAML::Node t = root["pbt"];
  if (!t.IsMap()) return Bad(file, t, "pbt", "expected a mapping with population and interval");
  static const std::set<std::string> kKeys = {
      "population", "interval", "quantile", "resample_probability", "factors",
      "mutations",  "metric",   "window",   "synchronous"};
  for (const auto& kv : t) {
    if (kKeys.count(kv.first.Scalar()) == 0) {
      return Bad(file, kv.first, "pbt." + kv.first.Scalar(),
                 "unknown key; expected one of factors, interval, metric, mutations, population, "
                 "quantile, resample_probability, synchronous, window");
    }
  }
  if (!spec->program.empty()) {
    return Bad(file, t, "pbt", "a program's parameters cannot change during a run");
  }
  const std::optional<int64_t> episodes = FixedEpisodes(*spec, params);
  if (!episodes) {
    return Bad(file, t, "pbt", "needs the same episodes in every job; episodes is swept here");
  }
  PbtSpec pbt;
  if (!t["population"]) return Bad(file, t, "pbt.population", "missing");
  auto population = IntFromNode(t["population"], file, "pbt.population", 1, 100000);
  if (!population.ok()) return population.status();
  if (*population < 2) {
    return Bad(file, t["population"], "pbt.population",
               "a population of 1 has no other member to learn from; at least 2");
  }
  pbt.population = *population;
  if (!t["interval"]) return Bad(file, t, "pbt.interval", "missing");
  auto interval = IntFromNode(t["interval"], file, "pbt.interval", 1, INT64_MAX);
  if (!interval.ok()) return interval.status();
  if (*interval >= *episodes) {
    return Bad(file, t["interval"], "pbt.interval",
               fmt::format("{} episodes: no generation fits in the jobs' {}; expected fewer",
                           *interval, *episodes));
  }
  pbt.interval = *interval;
  if ((*episodes - 1) / pbt.interval > kMaxScheduleChanges) {
    return Bad(file, t["interval"], "pbt.interval",
               fmt::format("{} generations in {} episodes; at most {}: take a longer interval",
                           (*episodes - 1) / pbt.interval, *episodes, kMaxScheduleChanges));
  }
  MCSWEEP_RETURN_IF_ERROR(PbtReal(t, file, "quantile", 0, true, 0.5,
                                  " (the bottom and top quantiles may not overlap)",
                                  &pbt.quantile));
  MCSWEEP_RETURN_IF_ERROR(
      PbtReal(t, file, "resample_probability", 0, false, 1, "", &pbt.resample_probability));
  MCSWEEP_RETURN_IF_ERROR(ParseFactors(t["factors"], file, &pbt));
  MCSWEEP_RETURN_IF_ERROR(ParseWindow(t, file, &pbt));
  if (const YAML::Node sync = t["synchronous"]) {
    if (!sync.IsScalar() || (sync.Scalar() != "true" && sync.Scalar() != "false")) {
      return Bad(file, sync, "pbt.synchronous",
                 "expected true (every member waits for each generation; replayable) or false "
                 "(Ray Tune's asynchronous way; not replayable)");
    }
    pbt.synchronous = sync.Scalar() == "true";
  }
  MCSWEEP_RETURN_IF_ERROR(ParseMutations(t, file, params, spec, &pbt));
  spec->count = pbt.population;
  spec->pbt = std::move(pbt);
  return Status::Ok();
}

}  // namespace mcsweep
