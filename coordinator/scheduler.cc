#include "coordinator/scheduler.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "common/pareto.h"
#include "common/score.h"

namespace mcsweep {
namespace {

// The rungs of a halving bracket with s rungs: episodes / eta^k for k = s .. 1.
std::vector<int64_t> HalvingRungs(int64_t episodes, int64_t eta, int s) {
  std::vector<int64_t> rungs;
  for (int k = s; k >= 1; --k) {
    int64_t r = episodes;
    for (int i = 0; i < k; ++i) r /= eta;
    if (r >= 1 && (rungs.empty() || r > rungs.back()) && r < episodes) rungs.push_back(r);
  }
  return rungs;
}

// The 1-based index of `episodes` among `rungs`; 0 when it is none of them.
int RungIndex(const std::vector<int64_t>& rungs, int64_t episodes) {
  const auto it = std::find(rungs.begin(), rungs.end(), episodes);
  return it == rungs.end() ? 0 : static_cast<int>(it - rungs.begin()) + 1;
}

// A 64-bit hash of `text` (FNV-1a, then SplitMix64's finaliser so its high bits are mixed too).
uint64_t Hash(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ULL;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebULL;
  return h ^ (h >> 31);
}

// What a group's value at a rung is, in words: higher is better, so a minimised objective's
// value is negated.
std::string MetricText(const SchedulerSpec& spec, const Objective& objective) {
  if (objective.kind == Objective::Kind::kEval) return "the last greedy evaluation";
  return fmt::format("the mean {} of the last {} episodes{}", objective.MetricName(), spec.window,
                     objective.minimize ? " (negated: lower is better)" : "");
}

std::string ValueText(std::optional<double> v) {
  return v && std::isfinite(*v) ? fmt::format("{:.1f}", *v) : std::string("no value");
}

}  // namespace

struct Scheduler::Group {
  std::string key;
  int bracket = 0;
  int64_t index = 0;                // its lowest job index
  std::vector<const Member*> jobs;  // those not failed
  std::optional<double> value;      // the first objective's
  std::vector<double> values;       // every objective's (higher better); empty without all

  bool Alive() const {
    return std::any_of(jobs.begin(), jobs.end(), [](const Member* m) { return !m->final(); });
  }
  bool Active() const {
    return std::any_of(jobs.begin(), jobs.end(), [](const Member* m) { return m->active(); });
  }
  // Every job not final is paused at `rung`.
  bool PausedAt(int64_t rung) const {
    bool any = false;
    for (const Member* m : jobs) {
      if (m->final()) continue;
      if (!m->paused() || m->episodes != rung) return false;
      any = true;
    }
    return any;
  }
  // Every job got at least `rung` episodes.
  bool Reached(int64_t rung) const {
    return std::all_of(jobs.begin(), jobs.end(),
                       [&](const Member* m) { return m->episodes >= rung; });
  }
};

Scheduler::Scheduler(const SchedulerSpec& spec, const Objective& objective, std::string sweep_name,
                     int64_t episodes)
    : Scheduler(spec, std::vector<Objective>{objective}, std::move(sweep_name), episodes) {}

Scheduler::Scheduler(const SchedulerSpec& spec, std::vector<Objective> objectives,
                     std::string sweep_name, int64_t episodes)
    : spec_(spec),
      objective_(objectives.at(0)),
      objectives_(std::move(objectives)),
      sweep_name_(std::move(sweep_name)),
      episodes_(episodes) {
  if (spec_.kind == SchedulerSpec::Kind::kMedian) {
    std::vector<int64_t> rungs;
    for (int64_t r = spec_.grace_episodes; r < episodes_; r += spec_.interval) rungs.push_back(r);
    bracket_rungs_.push_back(std::move(rungs));
    return;
  }
  // s_max: the most rungs whose first is at least min_episodes.
  int s_max = 0;
  for (int64_t r = episodes_ / spec_.eta; r >= spec_.min_episodes && r >= 1; r /= spec_.eta) {
    ++s_max;
  }
  if (spec_.kind != SchedulerSpec::Kind::kHyperband) {
    bracket_rungs_.push_back(HalvingRungs(episodes_, spec_.eta, s_max));
    return;
  }
  double total = 0;
  std::vector<double> weights;
  for (int s = 0; s <= s_max; ++s) {
    bracket_rungs_.push_back(HalvingRungs(episodes_, spec_.eta, s));
    weights.push_back(std::ceil((s_max + 1.0) / (s + 1.0) * std::pow(spec_.eta, s)));
    total += weights.back();
  }
  double sum = 0;
  for (const double w : weights) bracket_cdf_.push_back((sum += w) / total);
}

int Scheduler::Bracket(const std::string& params_json) const {
  if (bracket_cdf_.empty()) return 0;
  const double u = static_cast<double>(Hash(sweep_name_ + "\n" + params_json) >> 11) * 0x1.0p-53;
  for (size_t s = 0; s < bracket_cdf_.size(); ++s) {
    if (u < bracket_cdf_[s]) return static_cast<int>(s);
  }
  return static_cast<int>(bracket_cdf_.size()) - 1;
}

const std::vector<int64_t>& Scheduler::Rungs(const std::string& params_json) const {
  return bracket_rungs_[static_cast<size_t>(Bracket(params_json))];
}

int64_t Scheduler::NextPause(const std::string& params_json, int64_t done) const {
  for (const int64_t r : Rungs(params_json)) {
    if (r > done) return r;
  }
  return 0;
}

int Scheduler::RungOf(const std::string& params_json, int64_t episodes) const {
  return RungIndex(Rungs(params_json), episodes);
}

std::string Scheduler::GroupKey(const Member& m) const {
  return spec_.per_job ? m.params_json + "\n#" + std::to_string(m.job_id) : m.params_json;
}

std::vector<Scheduler::Decision> Scheduler::Decide(const std::vector<Member>& members,
                                                   const MetricFn& metric) const {
  return Decide(members,
                [&](int64_t job, int64_t episode, size_t) { return metric(job, episode); });
}

void Scheduler::ValueAt(Group& g, int64_t rung, bool paused_only,
                        const ObjectivesFn& metric) const {
  g.values.clear();
  for (size_t k = 0; k < objectives_.size(); ++k) {
    std::vector<double> values;
    bool missing = false;
    for (const Member* m : g.jobs) {
      if (paused_only && !m->paused()) continue;
      const std::optional<double> v = metric(m->job_id, rung, k);
      if (!v || !std::isfinite(*v)) missing = true;
      values.push_back(v.value_or(0));
    }
    if (missing || values.empty()) {
      g.values.clear();
      return;
    }
    Objective higher_better = objectives_[k];
    higher_better.minimize = false;
    g.values.push_back(higher_better.OverSeedsOf(std::move(values)));
    if (k == 0) g.value = g.values[0];
  }
}

std::vector<Scheduler::Decision> Scheduler::Decide(const std::vector<Member>& members,
                                                   const ObjectivesFn& metric) const {
  std::map<std::string, Group> by_key;
  for (const Member& m : members) {
    Group& g = by_key[GroupKey(m)];
    if (g.jobs.empty() && g.key.empty()) {
      g.key = GroupKey(m);
      g.bracket = Bracket(m.params_json);
      g.index = m.index;
    }
    g.index = std::min(g.index, m.index);
    if (HasResult(m.status)) g.jobs.push_back(&m);
  }
  std::map<int, std::vector<Group>> brackets;
  for (auto& [key, g] : by_key) {
    if (!g.jobs.empty()) brackets[g.bracket].push_back(std::move(g));
  }
  std::vector<Decision> out;
  for (auto& [bracket, groups] : brackets) {
    std::sort(groups.begin(), groups.end(),
              [](const Group& a, const Group& b) { return a.index < b.index; });
    const std::vector<int64_t>& rungs = bracket_rungs_[static_cast<size_t>(bracket)];
    if (spec_.kind == SchedulerSpec::Kind::kAsha) {
      DecideAsha(groups, rungs, metric, &out);
      continue;
    }
    // A rung is complete when every group still in the bracket waits at it.
    std::vector<Group*> alive;
    for (Group& g : groups) {
      if (g.Alive()) alive.push_back(&g);
    }
    if (alive.empty() ||
        std::any_of(alive.begin(), alive.end(), [](const Group* g) { return g->Active(); })) {
      continue;
    }
    int64_t rung = INT64_MAX;
    for (const Group* g : alive) {
      for (const Member* m : g->jobs) {
        if (m->paused()) rung = std::min(rung, m->episodes);
      }
    }
    std::vector<Group> at_rung;
    for (Group* g : alive) {
      if (!g->PausedAt(rung)) continue;  // (waits for a later decision)
      ValueAt(*g, rung, /*paused_only=*/true, metric);
      at_rung.push_back(*g);
    }
    DecideRung(at_rung, rung, RungIndex(rungs, rung), &out);
  }
  return out;
}

namespace {

// Best first, as every score ranks (common/score.h): higher values, a missing value last, then
// the one earlier in the sweep.
template <typename G>
bool Better(const G& a, const G& b) {
  const auto as_score = [](const G& g) {
    ConfigScore c;
    c.first_job = g.index;
    c.seeds = g.value.has_value() ? 1 : 0;
    c.score = g.value.value_or(NAN);
    return c;
  };
  return RanksAbove(as_score(a), as_score(b));
}

}  // namespace

std::string Scheduler::RankText() const {
  if (objectives_.size() == 1) return MetricText(spec_, objective_);
  return fmt::format("front, then crowding distance, in its {} objectives; the first",
                     objectives_.size());
}

void Scheduler::Rank(std::vector<Group>& groups) const {
  if (objectives_.size() == 1) {
    std::sort(groups.begin(), groups.end(), Better<Group>);
    return;
  }
  // The groups with every value, by front and crowding; the others after, in sweep order.
  std::stable_sort(groups.begin(), groups.end(),
                   [](const Group& a, const Group& b) { return a.index < b.index; });
  std::vector<Group> valued, rest;
  for (Group& g : groups) (g.values.empty() ? rest : valued).push_back(std::move(g));
  std::vector<Point> points;
  for (const Group& g : valued) points.push_back(g.values);
  groups.clear();
  for (const size_t i : Nsga2Order(points)) groups.push_back(std::move(valued[i]));
  for (Group& g : rest) groups.push_back(std::move(g));
}

void Scheduler::DecideRung(std::vector<Group>& groups, int64_t rung, int rung_index,
                           std::vector<Decision>* out) const {
  Rank(groups);
  const size_t n = groups.size();
  const std::string kind = SchedulerKindName(spec_.kind);
  const std::string where = fmt::format("{}: rung {} (episode {})", kind, rung_index, rung);
  for (size_t i = 0; i < n; ++i) {
    const Group& g = groups[i];
    bool promote = true;
    std::string reason;
    if (spec_.kind == SchedulerSpec::Kind::kMedian && objectives_.size() > 1) {
      size_t peers = 0, dominating = 0;
      for (size_t j = 0; j < n; ++j) {
        if (j == i || groups[j].values.empty()) continue;
        ++peers;
        dominating += !g.values.empty() && Dominates(groups[j].values, g.values);
      }
      if (static_cast<int64_t>(peers) >= spec_.min_peers &&
          (g.values.empty() || 2 * dominating >= peers)) {
        promote = false;
        reason = g.values.empty()
                     ? fmt::format("{}: no value of every objective", where)
                     : fmt::format("{}: dominated in its {} objectives by {} of the {} others",
                                   where, objectives_.size(), dominating, peers);
      }
    } else if (spec_.kind == SchedulerSpec::Kind::kMedian) {
      std::vector<double> others;
      for (size_t j = 0; j < n; ++j) {
        if (j != i && groups[j].value) others.push_back(*groups[j].value);
      }
      if (static_cast<int64_t>(others.size()) >= spec_.min_peers) {
        std::sort(others.begin(), others.end());
        const size_t h = others.size() / 2;
        const double median = others.size() % 2 == 1 ? others[h] : (others[h - 1] + others[h]) / 2;
        if (!g.value || *g.value < median) {
          promote = false;
          reason =
              fmt::format("{}: {} of {} is below the median of the {} others ({:.1f})", where,
                          ValueText(g.value), MetricText(spec_, objective_), others.size(), median);
        }
      }
    } else {
      const size_t keep = std::max<size_t>(1, n / static_cast<size_t>(spec_.eta));
      if (i >= keep) {
        promote = false;
        reason = fmt::format("{}: ranked {} of {} by {} ({}); the top {} went on", where, i + 1, n,
                             RankText(), ValueText(g.value), keep);
      }
    }
    for (const Member* m : g.jobs) {
      if (m->paused()) {
        out->push_back({m->job_id, promote, rung_index, reason});
      }
    }
  }
}

void Scheduler::DecideAsha(std::vector<Group>& groups, const std::vector<int64_t>& rungs,
                           const ObjectivesFn& metric, std::vector<Decision>* out) const {
  std::set<std::string> stopped;  // in this pass
  for (size_t k = 0; k < rungs.size(); ++k) {
    const int64_t rung = rungs[k];
    std::vector<Group*> waiting;
    for (Group& g : groups) {
      if (g.PausedAt(rung)) waiting.push_back(&g);
    }
    if (waiting.empty()) continue;
    // Those that reached the rung, with their value there, best first.
    std::vector<Group> reached;
    for (const Group& g : groups) {
      if (!g.Reached(rung)) continue;
      Group r = g;
      ValueAt(r, rung, /*paused_only=*/false, metric);
      reached.push_back(std::move(r));
    }
    Rank(reached);
    // Could another group still get here? One not stopped with a job below the rung.
    const bool more = std::any_of(groups.begin(), groups.end(), [&](const Group& g) {
      if (stopped.count(g.key) || !g.Alive()) return false;
      return std::any_of(g.jobs.begin(), g.jobs.end(),
                         [&](const Member* m) { return !m->final() && m->episodes < rung; });
    });
    const size_t n = reached.size();
    const size_t keep = more ? n / static_cast<size_t>(spec_.eta)
                             : std::max<size_t>(1, n / static_cast<size_t>(spec_.eta));
    for (Group* g : waiting) {
      size_t rank = 0;
      while (rank < n && reached[rank].key != g->key) ++rank;
      const bool promote = rank < keep;
      if (!promote && more) continue;  // waits: later arrivals may lift it into the top
      std::string reason;
      if (!promote) {
        stopped.insert(g->key);
        reason = fmt::format(
            "asha: rung {} (episode {}): ranked {} of the {} that reached it, by {} ({}); the "
            "top {} went on",
            k + 1, rung, rank + 1, n, RankText(), ValueText(reached[rank].value), keep);
      }
      for (const Member* m : g->jobs) {
        if (m->paused()) {
          out->push_back({m->job_id, promote, static_cast<int>(k) + 1, reason});
        }
      }
    }
  }
}

std::string Scheduler::Name() const { return SchedulerKindName(spec_.kind) + " scheduler"; }

StatusOr<PauseOutcome> Scheduler::DecidePaused(int64_t, const std::vector<SweepJob>& jobs,
                                               PauseReads& reads) {
  std::vector<Member> members;
  members.reserve(jobs.size());
  for (const SweepJob& j : jobs)
    members.push_back({j.id, j.index, j.params_json, j.status, j.episodes});
  Status unreadable = Status::Ok();
  const std::vector<Decision> decisions =
      Decide(members, ObjectivesFn([&](int64_t job, int64_t episode, size_t k) {
               auto v = reads.Metric(job, episode, k);
               if (!v.ok()) unreadable = v.status();
               return v.ok() ? *v : std::nullopt;
             }));
  if (!unreadable.ok()) return Status::Unavailable(unreadable.message());
  PauseOutcome out;
  for (const Decision& d : decisions) {
    if (d.promote) {
      out.promote.push_back(d.job_id);
    } else {
      out.stop.push_back({d.job_id, d.rung, d.reason});
    }
  }
  return out;
}

}  // namespace mcsweep
