#include "coordinator/pbt.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/distribution.h"
#include "common/rng.h"

namespace mcsweep {
namespace {

// The generator of generation `g`'s draws: its own stream of the sweep's seed.
Rng GenerationRng(uint64_t sweep_seed, int64_t g) {
  uint64_t state = sweep_seed ^ (0x9e3779b97f4a7c15ULL * static_cast<uint64_t>(g + 1));
  return Rng(SplitMix64(state));
}

// A number of `p`'s type, `v` kept within [lo, hi].
ParamValue Clamped(const ParamSpec& p, double v, double lo, double hi) {
  v = std::clamp(v, lo, hi);
  if (p.type == ParamType::kInt) {
    const auto i = static_cast<int64_t>(std::llround(v));
    return std::clamp(i, static_cast<int64_t>(std::ceil(lo)), static_cast<int64_t>(std::floor(hi)));
  }
  return v;
}

// A member: its jobs by seed position, whether all of them wait at the generation (only whole
// members are ranked), whether every one's state can be copied, and its score there.
struct Member {
  int64_t index = 0;
  std::vector<const Pbt::Job*> jobs;
  bool whole = true;
  bool has_state = true;
  std::optional<double> score;
};

std::map<int64_t, Member> GroupMembers(const std::vector<Pbt::Job>& jobs, int64_t seeds,
                                       int64_t at) {
  std::map<int64_t, Member> members;
  for (const Pbt::Job& j : jobs) {
    Member& m = members[j.index / seeds];
    m.index = j.index / seeds;
    m.jobs.push_back(&j);
    if (IsFinal(j.status) || j.episodes != at) m.whole = false;
    if (!j.has_state) m.has_state = false;
  }
  for (auto& [index, m] : members) {
    std::sort(m.jobs.begin(), m.jobs.end(),
              [](const Pbt::Job* a, const Pbt::Job* b) { return a->index < b->index; });
  }
  return members;
}

// The whole members, best first: by their mean score over their seeds at `at` (none last), ties
// to the lower member.
std::vector<Member*> RankWhole(std::map<int64_t, Member>& members, const Pbt::MetricFn& metric,
                               int64_t at) {
  std::vector<Member*> ranked;
  for (auto& [index, m] : members) {
    if (!m.whole) continue;
    double sum = 0;
    bool all = true;
    for (const Pbt::Job* j : m.jobs) {
      const std::optional<double> v = metric(j->job_id, at);
      if (!v || !std::isfinite(*v)) all = false;
      if (all) sum += *v;
    }
    if (all) m.score = sum / static_cast<double>(m.jobs.size());
    ranked.push_back(&m);
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const Member* a, const Member* b) {
    if (a->score.has_value() != b->score.has_value()) return a->score.has_value();
    if (a->score && *a->score != *b->score) return *a->score > *b->score;
    return a->index < b->index;
  });
  return ranked;
}

// A generation is complete when every job not ended waits at it: its episode (the lowest a
// job waits at), or nullopt while one is queued or running.
std::optional<int64_t> CompleteAt(const std::vector<Pbt::Job>& jobs) {
  std::optional<int64_t> at;
  for (const Pbt::Job& j : jobs) {
    if (IsFinal(j.status)) continue;
    if (j.status != JobStatus::kPaused) return std::nullopt;
    at = std::min(at.value_or(INT64_MAX), j.episodes);
  }
  return at;
}

}  // namespace

Pbt::Pbt(const SweepSpec& spec, std::vector<ParamSpec> params, int64_t episodes)
    : spec_(spec),
      pbt_(*spec.pbt),
      params_(std::move(params)),
      episodes_(episodes),
      seeds_(std::max<int64_t>(1, static_cast<int64_t>(spec.seeds.size()))) {}

StatusOr<std::string> Pbt::Explore(const std::string& params_json, Rng& rng) const {
  auto set = ParamSetFromJson(spec_.algorithm, params_, params_json);
  if (!set.ok()) return set.status();
  for (const ParamDistribution& d : pbt_.mutations) {
    const ParamSpec* p = FindParamSpec(params_, d.name);
    const bool resample = rng.NextDouble() < pbt_.resample_probability;
    ParamValue next;
    if (d.draw == ParamDraw::kChoice) {
      // A list moves to a neighbouring value (Ray Tune's way), one past either end staying.
      const auto at = std::find(d.choices.begin(), d.choices.end(), set->values().at(d.name));
      const int64_t n = static_cast<int64_t>(d.choices.size());
      const int64_t step = rng.NextDouble() < 0.5 ? -1 : 1;
      int64_t i = resample || at == d.choices.end()
                      ? static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(n)))
                      : std::clamp<int64_t>((at - d.choices.begin()) + step, 0, n - 1);
      next = d.choices[static_cast<size_t>(i)];
    } else {
      const double factor = pbt_.factors[rng.UniformInt(pbt_.factors.size())];
      if (resample) {
        next = SampleDistribution(d, *p, rng);
      } else {
        const ParamValue& now = set->values().at(d.name);
        const double v = std::holds_alternative<int64_t>(now)
                             ? static_cast<double>(std::get<int64_t>(now))
                             : std::get<double>(now);
        next = Clamped(*p, v * factor, d.lo, d.hi);
      }
    }
    auto checked = CheckParamValue(*p, next);
    if (!checked.ok()) return checked.status();
    set->Set(d.name, std::move(checked).value());
  }
  return set->ToJson();
}

StatusOr<std::optional<Pbt::Decision>> Pbt::Decide(int64_t sweep_id, const std::vector<Job>& jobs,
                                                   const std::map<int64_t, int64_t>& stored,
                                                   const MetricFn& metric) const {
  using Result = std::optional<Decision>;
  const std::optional<int64_t> waits = CompleteAt(jobs);
  if (!waits || *waits % pbt_.interval != 0) return Result();
  const int64_t at = *waits;
  const int64_t g = at / pbt_.interval;
  Decision d;
  d.generation = g;
  std::vector<const Job*> waiting;
  for (const Job& j : jobs) {
    if (j.status == JobStatus::kPaused && j.episodes == at) {
      waiting.push_back(&j);
      d.resume.push_back(j.job_id);
    }
  }
  const auto reached = [&](const Job* j) {
    const auto it = stored.find(j->job_id);
    return it != stored.end() && it->second >= g;
  };
  if (std::all_of(waiting.begin(), waiting.end(), reached)) return Result(std::move(d));

  auto step = [&](const Job& j, int64_t generation) {
    LineageStep s;
    s.sweep_id = sweep_id;
    s.job_id = j.job_id;
    s.generation = generation;
    s.episode = EpisodeOf(generation);
    s.member = j.index / seeds_;
    s.params_json = j.params_json;
    s.score = NAN;
    return s;
  };
  for (const Job& j : jobs) {
    if (stored.count(j.job_id) == 0) d.steps.push_back(step(j, 0));
  }

  std::map<int64_t, Member> members = GroupMembers(jobs, seeds_, at);
  std::vector<Member*> ranked = RankWhole(members, metric, at);
  const auto q = static_cast<size_t>(pbt_.QuantileMembers(static_cast<int64_t>(ranked.size())));
  std::vector<const Member*> donors;
  for (size_t i = 0; i < q; ++i) {
    if (ranked[i]->has_state) donors.push_back(ranked[i]);
  }
  std::vector<Member*> bottom(ranked.end() - static_cast<std::ptrdiff_t>(q), ranked.end());
  std::sort(bottom.begin(), bottom.end(),
            [](const Member* a, const Member* b) { return a->index < b->index; });
  std::map<int64_t, std::pair<const Member*, std::string>> takes;  // member: donor, parameters
  Rng rng = GenerationRng(spec_.sampler_seed, g);
  for (const Member* m : donors.empty() ? std::vector<Member*>{} : bottom) {
    const Member* donor = donors[rng.UniformInt(donors.size())];
    auto params = Explore(donor->jobs.front()->params_json, rng);
    if (!params.ok()) return params.status();
    takes[m->index] = {donor, *params};
  }
  d.exploited = static_cast<int>(takes.size());
  for (const Job* j : waiting) {
    if (reached(j)) continue;
    LineageStep s = step(*j, g);
    s.parent_job_id = j->job_id;
    s.parent_member = s.member;
    const auto m = members.find(s.member);
    if (m->second.score) s.score = *m->second.score;
    if (const auto t = takes.find(s.member); t != takes.end()) {
      const size_t seed_position = static_cast<size_t>(j->index % seeds_);
      const Member* donor = t->second.first;
      if (seed_position >= donor->jobs.size()) {
        return Status::Internal("a PBT donor lacks the job of a seed");
      }
      s.parent_job_id = donor->jobs[seed_position]->job_id;
      s.parent_member = donor->index;
      s.params_json = t->second.second;
    }
    d.steps.push_back(std::move(s));
  }
  return Result(std::move(d));
}

}  // namespace mcsweep
