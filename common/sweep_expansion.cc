#include "common/sweep_expansion.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "common/cmaes.h"
#include "common/nsga2.h"
#include "common/rng.h"
#include "common/tpe.h"

namespace mcsweep {
namespace {

// Every configuration of `configs` with every seed, its parameters that do not exist in it
// taken out (a grid's combinations that differ only there are one), each checked by `check`
// first as a worker runs it (what it does not list at the trainer's default).
StatusOr<std::vector<JobSpec>> WithSeeds(const SweepSpec& spec, const std::string& file,
                                         const std::vector<ParamSpec>& params,
                                         const std::vector<ParamSet>& configs,
                                         const JobCheck& check) {
  std::vector<ParamSet> present;
  std::set<std::string> seen;
  for (const ParamSet& config : configs) {
    ParamSet p = WithoutAbsent(spec, config);
    if (!spec.conditions.empty() && !spec.sampled() && !seen.insert(p.ToJson()).second) continue;
    present.push_back(std::move(p));
  }
  // What each configuration's jobs ask of a worker (a parameter may be the count).
  if (spec.resources.given) {
    for (const ParamSet& config : present) {
      auto asked = JobResources(spec.resources, config.ToJson());
      if (!asked.ok()) return asked.status().WithContext(file);
    }
  }
  if (check) {
    for (const ParamSet& config : present) {
      std::vector<std::pair<std::string, ParamValue>> given(config.values().begin(),
                                                            config.values().end());
      auto run = spec.conditions.empty() ? StatusOr<ParamSet>(config)
                                         : ResolveParams(spec.algorithm, params, given);
      if (!run.ok()) return run.status().WithContext(file);
      const Status s = check(spec.algorithm, *run);
      if (!s.ok()) return s.WithContext(file);
    }
  }
  std::vector<JobSpec> jobs;
  for (const ParamSet& config : present) {
    for (const uint64_t seed : spec.seeds) jobs.push_back({config, seed});
  }
  return jobs;
}

// Configuration `index`'s given values (`enqueue:`), over what was drawn for it.
void ApplyGiven(const SweepSpec& spec, size_t index, ParamSet* set) {
  if (index >= spec.enqueued.size()) return;
  for (const auto& [name, value] : spec.enqueued[index]) set->Set(name, value);
}

// A random search's first `end` configurations: drawn one after another from its seed (the
// given ones' draws made too, then set aside), so the first ones never depend on how many follow.
StatusOr<std::vector<ParamSet>> RandomConfigurations(const SweepSpec& spec, const std::string& file,
                                                     const std::vector<ParamSpec>& params,
                                                     const ParamSet& base, int64_t end) {
  std::vector<ParamSet> configs;
  Rng rng(spec.sampler_seed);
  for (int64_t i = 0; i < end; ++i) {
    ParamSet set = base;
    for (const SweepSpec::Distribution& d : spec.distributions) {
      const ParamSpec* p = FindParamSpec(params, d.name);
      auto v = CheckParamValue(*p, SampleDistribution(d, *p, rng));
      if (!v.ok()) {
        return Status::InvalidArgument(
            file + ": parameters." + d.name +
            ": a sampled value is out of range: " + v.status().message());
      }
      set.Set(d.name, std::move(v).value());
    }
    ApplyGiven(spec, static_cast<size_t>(i), &set);
    configs.push_back(std::move(set));
  }
  return configs;
}

// CMA-ES's next members after `history` (every configuration tried, in order; unscored ones
// with a score that is not finite), each a value per distribution: the unit cube mapped to each
// range (a log scale's logarithm; an integer's range half a step wider each side, rounded).
std::vector<std::vector<ParamValue>> ProposeCma(const SweepSpec& spec,
                                                const std::vector<const ParamSpec*>& specs,
                                                const std::vector<TpeTrial>& history) {
  struct Range {
    double lo, hi;
    bool log, integer;
  };
  std::vector<Range> ranges;
  for (size_t i = 0; i < specs.size(); ++i) {
    const SweepSpec::Distribution& d = spec.distributions[i];
    const bool integer = specs[i]->type == ParamType::kInt;
    const bool log = d.draw == ParamDraw::kLogUniform;
    double lo = integer ? d.lo - 0.5 : d.lo, hi = integer ? d.hi + 0.5 : d.hi;
    if (log) lo = std::log(integer ? std::max(lo, d.lo / 2) : lo), hi = std::log(hi);
    ranges.push_back({lo, hi, log, integer});
  }
  std::vector<CmaTrial> trials;
  for (const TpeTrial& t : history) {
    CmaTrial c;
    for (size_t i = 0; i < ranges.size(); ++i) {
      const ParamValue& v = t.values[i];
      double x = std::holds_alternative<int64_t>(v) ? static_cast<double>(std::get<int64_t>(v))
                                                    : std::get<double>(v);
      if (ranges[i].log) x = std::log(x);
      const double width = ranges[i].hi - ranges[i].lo;
      c.x.push_back(width > 0 ? std::clamp((x - ranges[i].lo) / width, 0.0, 1.0) : 0.5);
    }
    c.score = t.score;
    trials.push_back(std::move(c));
  }
  CmaOptions options;
  options.population = spec.tpe_batch;
  options.restarts = spec.cma_restarts;
  const CmaProposal next = ProposeCmaGeneration(ranges.size(), trials, spec.sampler_seed, options);
  std::vector<std::vector<ParamValue>> out;
  for (const std::vector<double>& point : next.points) {
    std::vector<ParamValue> values;
    for (size_t i = 0; i < ranges.size(); ++i) {
      const SweepSpec::Distribution& d = spec.distributions[i];
      double x = ranges[i].lo + point[i] * (ranges[i].hi - ranges[i].lo);
      if (ranges[i].log) x = std::exp(x);
      if (ranges[i].integer) {
        values.push_back(std::clamp(static_cast<int64_t>(std::llround(x)),
                                    static_cast<int64_t>(std::ceil(d.lo)),
                                    static_cast<int64_t>(d.hi)));
      } else {
        values.push_back(std::clamp(x, d.lo, d.hi));
      }
    }
    out.push_back(std::move(values));
  }
  return out;
}

// TPE's options for proposals [first, first + n) of `spec`: the given configurations among
// them (each value in the distributions' order), and, with conditional parameters, which of a
// proposal's values do not exist in it (over `base`, which must outlive them).
TpeOptions TpeOptionsFor(const SweepSpec& spec, const ParamSet& base, int64_t first, int64_t n) {
  TpeOptions options;
  options.startup = spec.tpe_startup;
  options.candidates = spec.tpe_candidates;
  options.multivariate = spec.tpe_multivariate;
  for (int64_t j = 0; j < n; ++j) {
    std::vector<std::optional<ParamValue>> given(spec.distributions.size());
    if (first + j < static_cast<int64_t>(spec.enqueued.size())) {
      for (const auto& [name, value] : spec.enqueued[static_cast<size_t>(first + j)]) {
        for (size_t i = 0; i < spec.distributions.size(); ++i) {
          if (spec.distributions[i].name == name) given[i] = value;
        }
      }
    }
    options.given.push_back(std::move(given));
  }
  if (!spec.conditions.empty()) {
    options.absent_of = [&spec, &base](const std::vector<ParamValue>& values) {
      std::map<std::string, ParamValue> all = base.values();
      for (size_t i = 0; i < values.size(); ++i) all[spec.distributions[i].name] = values[i];
      RemoveAbsent(spec.conditions, &all);
      std::vector<bool> absent;
      for (const SweepSpec::Distribution& d : spec.distributions) {
        absent.push_back(all.count(d.name) == 0);
      }
      return absent;
    };
  }
  return options;
}

}  // namespace

StatusOr<std::vector<JobSpec>> ExpandSweep(const SweepSpec& spec, const std::string& file,
                                           const AlgorithmParams& algorithms, int64_t max_jobs,
                                           const JobCheck& check) {
  const int64_t total = spec.JobCount();
  if (total > max_jobs) {
    return Status::InvalidArgument(
        file + ": the sweep has " +
        (total >= INT64_MAX / 4 ? std::string("too many") : std::to_string(total)) +
        " jobs, over the limit of " + std::to_string(max_jobs));
  }
  const auto found = SpecParams(spec, algorithms);
  if (!found.ok()) return found.status().WithContext(file);
  const std::vector<ParamSpec>& params = **found;

  auto base = ResolveParams(spec.algorithm, params, spec.fixed);
  if (!base.ok()) return base.status().WithContext(file);

  std::vector<ParamSet> configs;
  if (spec.batched()) {
    // Only the first batch: the next ones depend on its results (ExpandTpeBatch).
    return ExpandTpeBatch(spec, file, algorithms, {}, 0, check);
  }
  if (spec.method == SweepSpec::Method::kRandom || spec.method == SweepSpec::Method::kPbt) {
    auto drawn = RandomConfigurations(spec, file, params, *base, spec.count);
    if (!drawn.ok()) return drawn.status();
    configs = *std::move(drawn);
  } else {
    // Odometer over the axes: the last axis moves fastest.
    std::vector<size_t> index(spec.axes.size(), 0);
    for (bool more = true; more;) {
      ParamSet set = *base;
      for (size_t a = 0; a < spec.axes.size(); ++a) {
        set.Set(spec.axes[a].name, spec.axes[a].values[index[a]]);
      }
      configs.push_back(std::move(set));
      more = NextGridPoint(spec, &index);
    }
  }

  return WithSeeds(spec, file, params, configs, check);
}

std::vector<std::pair<int64_t, ParamSet>> ScheduledChanges(
    const ParamSet& base, const std::vector<ParamScheduleSpec>& schedules) {
  std::set<int64_t> episodes;
  for (const ParamScheduleSpec& s : schedules) {
    for (const auto& [episode, value] : s.points) {
      if (episode > 0) episodes.insert(episode);
    }
  }
  std::vector<std::pair<int64_t, ParamSet>> out;
  for (const int64_t e : episodes) {
    ParamSet set = out.empty() ? base : out.back().second;
    for (const ParamScheduleSpec& s : schedules) {
      for (const auto& [episode, value] : s.points) {
        if (episode == e) set.Set(s.name, value);
      }
    }
    out.emplace_back(e, std::move(set));
  }
  return out;
}

int64_t TpeBatchCount(const SweepSpec& spec) {
  return (spec.count + spec.tpe_batch - 1) / spec.tpe_batch;
}

StatusOr<std::vector<JobSpec>> ExpandTpeBatch(const SweepSpec& spec, const std::string& file,
                                              const AlgorithmParams& algorithms,
                                              const std::vector<TpeTrial>& history,
                                              int64_t batch_index, const JobCheck& check) {
  const auto found = SpecParams(spec, algorithms);
  if (!found.ok()) return found.status().WithContext(file);
  const std::vector<ParamSpec>& params = **found;
  if (batch_index < 0 || batch_index >= TpeBatchCount(spec)) {
    return Status::InvalidArgument(file + ": no batch " + std::to_string(batch_index));
  }
  auto base = ResolveParams(spec.algorithm, params, spec.fixed);
  if (!base.ok()) return base.status().WithContext(file);
  std::vector<const ParamSpec*> specs;
  for (const SweepSpec::Distribution& d : spec.distributions) {
    specs.push_back(FindParamSpec(params, d.name));
  }
  const int64_t first = batch_index * spec.tpe_batch;
  const int64_t n = std::min(spec.tpe_batch, spec.count - first);
  std::vector<ParamSet> configs;
  if (spec.method == SweepSpec::Method::kRandom) {
    auto drawn = RandomConfigurations(spec, file, params, *base, first + n);
    if (!drawn.ok()) return drawn.status();
    configs.assign(std::make_move_iterator(drawn->begin() + first),
                   std::make_move_iterator(drawn->end()));
    return WithSeeds(spec, file, params, configs, check);
  }
  std::vector<std::vector<ParamValue>> proposed;
  TpeOptions options;
  if (spec.method == SweepSpec::Method::kCmaes) {
    // A generation's next members, from where the history ends (it may be cut part-way).
    const int64_t from = static_cast<int64_t>(history.size());
    proposed = ProposeCma(spec, specs, history);
    if (static_cast<int64_t>(proposed.size()) > spec.count - from) {
      proposed.resize(static_cast<size_t>(std::max<int64_t>(0, spec.count - from)));
    }
    options = TpeOptionsFor(spec, *base, from, static_cast<int64_t>(proposed.size()));
  } else {
    options = TpeOptionsFor(spec, *base, first, n);
    proposed = spec.method == SweepSpec::Method::kNsga2
                   ? ProposeNsga2Batch(spec.distributions, specs, history, n, spec.sampler_seed,
                                       batch_index, spec.tpe_batch)
                   : ProposeTpeBatch(spec.distributions, specs, history, n, spec.sampler_seed,
                                     batch_index, options);
  }
  for (size_t j = 0; j < proposed.size(); ++j) {
    std::vector<ParamValue>& values = proposed[j];
    for (size_t i = 0; i < values.size(); ++i) {
      if (options.given[j][i]) values[i] = *options.given[j][i];
    }
    ParamSet set = *base;
    for (size_t i = 0; i < values.size(); ++i) {
      auto v = CheckParamValue(*specs[i], values[i]);
      if (!v.ok()) {
        return Status::InvalidArgument(
            file + ": parameters." + spec.distributions[i].name +
            ": a proposed value is out of range: " + v.status().message());
      }
      set.Set(spec.distributions[i].name, std::move(v).value());
    }
    configs.push_back(std::move(set));
  }
  return WithSeeds(spec, file, params, configs, check);
}

}  // namespace mcsweep
