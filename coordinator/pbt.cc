#include "coordinator/pbt.h"

#include <fmt/format.h>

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

// The generator of member `member`'s draws at generation `g` when members are decided one by
// one (asynchronously): its own stream of the sweep's seed.
Rng MemberRng(uint64_t sweep_seed, int64_t g, int64_t member) {
  uint64_t state = sweep_seed ^ (0x9e3779b97f4a7c15ULL * static_cast<uint64_t>(g + 1)) ^
                   (0xbf58476d1ce4e5b9ULL * static_cast<uint64_t>(member + 1));
  return Rng(SplitMix64(state));
}

// A member: its jobs by seed position, whether it is ranked at the generation (`whole`), whether
// every one's checkpoint holds its state there (so it can be copied), and its score there.
struct Member {
  int64_t index = 0;
  std::vector<const Pbt::Job*> jobs;
  bool whole = true;
  bool has_state = true;
  std::optional<double> score;
};

// The members at episode `at`. Ranked (`whole`) together: every job waits there, none ended; as
// one arrives: every job has reached it and none failed, was cancelled or stopped.
std::map<int64_t, Member> GroupMembers(const std::vector<Pbt::Job>& jobs, int64_t seeds,
                                       int64_t interval, int64_t at, bool together) {
  std::map<int64_t, Member> members;
  for (const Pbt::Job& j : jobs) {
    Member& m = members[j.index / seeds];
    m.index = j.index / seeds;
    m.jobs.push_back(&j);
    const bool in = together
                        ? !IsFinal(j.status) && j.episodes == at
                        : (!IsFinal(j.status) || j.status == JobStatus::kDone) && j.episodes >= at;
    if (!in) m.whole = false;
    const bool holds = j.state_episodes == at || std::count(j.held.begin(), j.held.end(), at) > 0;
    if (!holds || std::count(j.took.begin(), j.took.end(), at / interval) > 0) {
      m.has_state = false;
    }
  }
  for (auto& [index, m] : members) {
    std::sort(m.jobs.begin(), m.jobs.end(),
              [](const Pbt::Job* a, const Pbt::Job* b) { return a->index < b->index; });
  }
  return members;
}

// The whole members, best first: by their seeds' values of the objective at `at` (higher
// better, as `metric` gives them), aggregated as the objective says (none last), ties to the
// lower member. A member's score is its objective's value, as a view shows it.
std::vector<Member*> RankWhole(std::map<int64_t, Member>& members, const Pbt::MetricFn& metric,
                               const Objective& objective, int64_t at) {
  Objective higher_better = objective;
  higher_better.minimize = false;
  std::vector<Member*> ranked;
  for (auto& [index, m] : members) {
    if (!m.whole) continue;
    std::vector<double> values;
    bool all = true;
    for (const Pbt::Job* j : m.jobs) {
      const std::optional<double> v = metric(j->job_id, at);
      if (!v || !std::isfinite(*v)) all = false;
      if (all) values.push_back(*v);
    }
    if (all && !values.empty()) m.score = higher_better.OverSeedsOf(std::move(values));
    ranked.push_back(&m);
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const Member* a, const Member* b) {
    if (a->score.has_value() != b->score.has_value()) return a->score.has_value();
    if (a->score && *a->score != *b->score) return *a->score > *b->score;
    return a->index < b->index;
  });
  return ranked;
}

// The members of the top quantile of `ranked` whose state can be copied.
std::vector<const Member*> Donors(const std::vector<Member*>& ranked, size_t q) {
  std::vector<const Member*> donors;
  for (size_t i = 0; i < q && i < ranked.size(); ++i) {
    if (ranked[i]->has_state) donors.push_back(ranked[i]);
  }
  return donors;
}

// A generation is complete when every job not ended waits at it: its episode (the lowest a
// job waits at), or nullopt while one is queued or running.
std::optional<int64_t> CompleteAt(const std::vector<const Pbt::Job*>& jobs) {
  std::optional<int64_t> at;
  for (const Pbt::Job* j : jobs) {
    if (IsFinal(j->status)) continue;
    if (j->status != JobStatus::kPaused) return std::nullopt;
    at = std::min(at.value_or(INT64_MAX), j->episodes);
  }
  return at;
}

// What a member takes when it exploits: the donor, and the parameters explored from its.
struct Take {
  const Member* donor = nullptr;
  std::string params_json;
};

bool Reached(const std::map<int64_t, int64_t>& stored, const Pbt::Job& j, int64_t g) {
  const auto it = stored.find(j.job_id);
  return it != stored.end() && it->second >= g;
}

LineageStep StepOf(const Pbt& pbt, int64_t sweep_id, const Pbt::Job& j, int64_t g) {
  LineageStep s;
  s.sweep_id = sweep_id;
  s.job_id = j.job_id;
  s.generation = g;
  s.episode = pbt.EpisodeOf(g);
  s.member = j.index / pbt.seeds();
  s.params_json = j.params_json;
  s.score = NAN;
  return s;
}

// Generation 0 of every job with no lineage yet: the parameters it started with.
void AppendFirstSteps(const Pbt& pbt, int64_t sweep_id, const std::vector<Pbt::Job>& jobs,
                      const std::map<int64_t, int64_t>& stored, Pbt::Decision* d) {
  for (const Pbt::Job& j : jobs) {
    if (stored.count(j.job_id) == 0) d->steps.push_back(StepOf(pbt, sweep_id, j, 0));
  }
}

// The steps of `m`'s jobs that wait at generation `g` with none stored there: each its own
// parent with the member's score, or when it takes another's state (`take`), the donor's job of
// its seed and the parameters explored from the donor's.
Status AppendSteps(const Pbt& pbt, int64_t sweep_id, const Member& m, int64_t g,
                   const std::map<int64_t, int64_t>& stored, const Take* take, Pbt::Decision* d) {
  for (const Pbt::Job* j : m.jobs) {
    if (j->status != JobStatus::kPaused || j->episodes != pbt.EpisodeOf(g)) continue;
    if (Reached(stored, *j, g)) continue;
    LineageStep s = StepOf(pbt, sweep_id, *j, g);
    s.parent_job_id = j->job_id;
    s.parent_member = s.member;
    if (m.score) s.score = pbt.objective().Oriented(*m.score);
    if (take != nullptr) {
      const auto seed_position = static_cast<size_t>(j->index % pbt.seeds());
      if (seed_position >= take->donor->jobs.size()) {
        return Status::Internal("a PBT donor lacks the job of a seed");
      }
      s.parent_job_id = take->donor->jobs[seed_position]->job_id;
      s.parent_member = take->donor->index;
      s.params_json = take->params_json;
    }
    d->steps.push_back(std::move(s));
  }
  return Status::Ok();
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

Pbt::Result Pbt::Decide(int64_t sweep_id, const std::vector<Job>& jobs,
                        const std::map<int64_t, int64_t>& stored, const MetricFn& metric) const {
  return pbt_.synchronous ? DecideTogether(sweep_id, jobs, stored, metric)
                          : DecideAsOneArrives(sweep_id, jobs, stored, metric);
}

Pbt::Result Pbt::DecideTogether(int64_t sweep_id, const std::vector<Job>& jobs,
                                const std::map<int64_t, int64_t>& stored,
                                const MetricFn& metric) const {
  std::vector<const Job*> all;
  for (const Job& j : jobs) all.push_back(&j);
  const std::optional<int64_t> waits = CompleteAt(all);
  if (!waits || *waits % pbt_.interval != 0) return std::optional<Decision>();
  const int64_t at = *waits;
  const int64_t g = at / pbt_.interval;
  Decision d;
  d.generation = g;
  bool all_reached = true;
  for (const Job& j : jobs) {
    if (j.status != JobStatus::kPaused || j.episodes != at) continue;
    d.resume.push_back(j.job_id);
    if (!Reached(stored, j, g)) all_reached = false;
  }
  if (all_reached) return std::optional<Decision>(std::move(d));
  AppendFirstSteps(*this, sweep_id, jobs, stored, &d);

  std::map<int64_t, Member> members =
      GroupMembers(jobs, seeds_, pbt_.interval, at, /*together=*/true);
  std::vector<Member*> ranked = RankWhole(members, metric, spec_.objective, at);
  const auto q = static_cast<size_t>(pbt_.QuantileMembers(static_cast<int64_t>(ranked.size())));
  const std::vector<const Member*> donors = Donors(ranked, q);
  std::vector<Member*> bottom(ranked.end() - static_cast<std::ptrdiff_t>(q), ranked.end());
  std::sort(bottom.begin(), bottom.end(),
            [](const Member* a, const Member* b) { return a->index < b->index; });
  std::map<int64_t, Take> takes;  // by member
  Rng rng = GenerationRng(spec_.sampler_seed, g);
  for (const Member* m : donors.empty() ? std::vector<Member*>{} : bottom) {
    const Member* donor = donors[rng.UniformInt(donors.size())];
    auto params = Explore(donor->jobs.front()->params_json, rng);
    if (!params.ok()) return params.status();
    takes[m->index] = {donor, *params};
  }
  d.exploited = static_cast<int>(takes.size());
  for (const auto& [index, m] : members) {
    const auto t = takes.find(index);
    MCSWEEP_RETURN_IF_ERROR(
        AppendSteps(*this, sweep_id, m, g, stored, t == takes.end() ? nullptr : &t->second, &d));
  }
  return std::optional<Decision>(std::move(d));
}

Pbt::Result Pbt::DecideAsOneArrives(int64_t sweep_id, const std::vector<Job>& jobs,
                                    const std::map<int64_t, int64_t>& stored,
                                    const MetricFn& metric) const {
  std::map<int64_t, std::vector<const Job*>> by_member;
  for (const Job& j : jobs) by_member[j.index / seeds_].push_back(&j);
  Decision d;
  AppendFirstSteps(*this, sweep_id, jobs, stored, &d);
  for (const auto& [index, own] : by_member) {
    // Ready: every job of it not ended waits at one generation's episode.
    const std::optional<int64_t> at = CompleteAt(own);
    if (!at || *at % pbt_.interval != 0 || *at == 0 ||
        std::any_of(own.begin(), own.end(), [&](const Job* j) {
          return j->status == JobStatus::kPaused && j->episodes != *at;
        })) {
      continue;
    }
    const int64_t g = *at / pbt_.interval;
    d.generation = std::max(d.generation, g);
    bool all_reached = true;
    for (const Job* j : own) {
      if (j->status != JobStatus::kPaused) continue;
      d.resume.push_back(j->job_id);
      if (!Reached(stored, *j, g)) all_reached = false;
    }
    if (all_reached) continue;
    std::map<int64_t, Member> members =
        GroupMembers(jobs, seeds_, pbt_.interval, *at, /*together=*/false);
    const Member& m = members.at(index);
    const bool whole =
        std::none_of(own.begin(), own.end(), [](const Job* j) { return IsFinal(j->status); });
    std::vector<Member*> ranked = RankWhole(members, metric, spec_.objective, *at);
    const auto q = static_cast<size_t>(pbt_.QuantileMembers(static_cast<int64_t>(ranked.size())));
    const auto place = std::find(ranked.begin(), ranked.end(), &m) - ranked.begin();
    const std::vector<const Member*> donors = Donors(ranked, q);
    std::optional<Take> take;
    if (whole && !donors.empty() && static_cast<size_t>(place) + q >= ranked.size() &&
        static_cast<size_t>(place) < ranked.size()) {
      Rng rng = MemberRng(spec_.sampler_seed, g, index);
      const Member* donor = donors[rng.UniformInt(donors.size())];
      auto params = Explore(donor->jobs.front()->params_json, rng);
      if (!params.ok()) return params.status();
      take = Take{donor, *params};
      ++d.exploited;
    }
    MCSWEEP_RETURN_IF_ERROR(
        AppendSteps(*this, sweep_id, m, g, stored, take ? &*take : nullptr, &d));
  }
  if (d.steps.empty() && d.resume.empty()) return std::optional<Decision>();
  // A held state is needed while a job not ended has yet to be decided at its episode.
  std::map<int64_t, int64_t> reached = stored;
  for (const LineageStep& s : d.steps) {
    reached[s.job_id] = std::max(reached[s.job_id], s.generation);
  }
  d.drop_held_before = INT64_MAX;
  for (const Job& j : jobs) {
    if (!IsFinal(j.status)) {
      d.drop_held_before = std::min(d.drop_held_before, EpisodeOf(reached[j.job_id] + 1));
    }
  }
  return std::optional<Decision>(std::move(d));
}

int Pbt::RungOf(const std::string&, int64_t episodes) const {
  const bool at = episodes > 0 && episodes < episodes_ && episodes % pbt_.interval == 0;
  return at ? static_cast<int>(episodes / pbt_.interval) : 0;
}

int64_t Pbt::NextPause(const std::string&, int64_t done) const {
  const int64_t next = (std::max<int64_t>(done, 0) / pbt_.interval + 1) * pbt_.interval;
  return next < episodes_ ? next : 0;
}

std::vector<PauseOutcome::Rerun> Pbt::RegainStates(const std::vector<Job>& members,
                                                   const std::map<int64_t, int64_t>& reached) {
  std::vector<PauseOutcome::Rerun> out;
  for (const Job& m : members) {
    if (m.status != JobStatus::kPaused || m.state_episodes == m.episodes) continue;
    const auto decided = reached.find(m.job_id);
    if (decided != reached.end() && decided->second >= m.episodes / pbt_.interval) continue;
    if (!regained_.insert({m.job_id, m.episodes}).second) continue;  // once: it may keep none
    out.push_back({m.job_id, fmt::format("paused at episode {} without its state there; runs "
                                         "again from {} to pause there with it",
                                         m.episodes,
                                         m.state_episodes > 0 ? "its state after episode " +
                                                                    std::to_string(m.state_episodes)
                                                              : std::string("episode 0"))});
  }
  return out;
}

StatusOr<PauseOutcome> Pbt::DecidePaused(int64_t sweep_id, const std::vector<SweepJob>& jobs,
                                         PauseReads& reads) {
  // Nothing to decide while a job still runs (or waits to), when every member waits for the
  // others; as one arrives, while none waits: the store is read only then.
  const auto waits = [](const SweepJob& j) { return j.status == JobStatus::kPaused; };
  if (pbt_.synchronous
          ? std::any_of(jobs.begin(), jobs.end(),
                        [&](const SweepJob& j) { return !IsFinal(j.status) && !waits(j); })
          : std::none_of(jobs.begin(), jobs.end(), waits)) {
    return PauseOutcome{};
  }
  auto stored = reads.ReadPbt(sweep_id, !pbt_.synchronous);
  if (!stored.ok()) {
    return Status::Unavailable("reading its checkpoints and lineage failed (" +
                               stored.status().message() + ")");
  }
  std::vector<Job> members;
  members.reserve(jobs.size());
  for (const SweepJob& j : jobs) {
    const auto state = stored->checkpoint_episodes.find(j.id);
    const auto of = [&](const std::map<int64_t, std::vector<int64_t>>& by) {
      const auto it = by.find(j.id);
      return it != by.end() ? it->second : std::vector<int64_t>();
    };
    members.push_back({j.id, j.index, j.params_json, j.status, j.episodes,
                       state != stored->checkpoint_episodes.end() ? state->second : -1,
                       of(stored->held), of(stored->took)});
  }
  PauseOutcome out;
  out.rerun = RegainStates(members, stored->reached);
  if (!out.rerun.empty()) return out;
  Status unreadable = Status::Ok();
  auto decision = Decide(sweep_id, members, stored->reached, [&](int64_t job, int64_t episode) {
    auto v = reads.Metric(job, episode, 0);
    if (!v.ok()) unreadable = v.status();
    return v.ok() ? *v : std::nullopt;
  });
  if (!unreadable.ok()) return Status::Unavailable(unreadable.message());
  if (!decision.ok()) {
    return Status::InvalidArgument("its PBT generation cannot be decided: " +
                                   decision.status().message());
  }
  if (!decision->has_value()) return out;
  Decision& d = **decision;
  out.steps = std::move(d.steps);
  out.hold_states = !pbt_.synchronous;
  out.drop_held_before = d.drop_held_before;
  out.note_is_detail = !pbt_.synchronous;
  out.note = pbt_.synchronous
                 ? fmt::format("PBT generation {} of {}: {} members took the state of better ones",
                               d.generation, Generations(), d.exploited)
                 : fmt::format("PBT, up to generation {} of {}: {} members took better ones' state",
                               d.generation, Generations(), d.exploited);
  out.promote = std::move(d.resume);
  return out;
}

}  // namespace mcsweep
