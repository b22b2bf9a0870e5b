#include "coordinator/sweep_planner.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <climits>
#include <cmath>

#include "common/job_status.h"
#include "common/model_retention.h"
#include "common/program_params.h"
#include "common/sweep_identity.h"
#include "coordinator/pbt.h"
#include "coordinator/scheduler.h"

namespace mcsweep {

SweepPlanner::SweepPlanner(Store& store, JobTable& jobs, const AlgorithmParams& algorithms,
                           PlannerOptions options, std::function<double()> clock)
    : store_(store),
      jobs_(jobs),
      algorithms_(algorithms),
      options_(std::move(options)),
      clock_(std::move(clock)) {}

StatusOr<SweepPlanner::Submitted> SweepPlanner::Submit(const std::string& yaml,
                                                       const std::string& file, bool force_new,
                                                       int64_t max_jobs) {
  auto spec = ParseSweepSpec(yaml, file, algorithms_);
  if (!spec.ok()) return Status::InvalidArgument(spec.status().message());
  auto jobs = ExpandSweep(*spec, file, algorithms_, max_jobs, options_.check_job);
  if (!jobs.ok()) return Status::InvalidArgument(jobs.status().message());
  const std::string identity = CanonicalSpec(*spec);
  if (!force_new) {
    // The same sweep in other words (comments, layout) is the same sweep.
    auto existing = store_.FindSweep(yaml, identity, [this](const std::string& text) {
      auto stored = ParseSweepSpec(text, "stored sweep", algorithms_);
      return stored.ok() ? CanonicalSpec(*stored) : std::string();
    });
    if (!existing.ok()) return Status::Internal(existing.status().message());
    if (*existing != 0) {
      Submitted found;
      found.sweep_id = *existing;
      found.jobs = spec->JobCount();
      found.existing = true;
      return found;
    }
  }
  // What an earlier sweep gives its search: read now, kept in its database; its first batch
  // learns from it.
  NewSweep sweep;
  Submitted submitted;
  if (spec->start_from) {
    const std::vector<ParamSpec>& params = **SpecParams(*spec, algorithms_);
    auto warm = ReadWarmStart(*spec, params, file);
    if (!warm.ok()) return warm.status();
    std::vector<TpeTrial> history;
    for (const WarmTrial& t : warm->trials) history.push_back(*TrialOf(*spec, params, t));
    jobs = ExpandTpeBatch(*spec, file, algorithms_, history, 0, options_.check_job);
    if (!jobs.ok()) return Status::InvalidArgument(jobs.status().message());
    submitted.warm_trials = static_cast<int64_t>(warm->trials.size());
    submitted.warm_skipped = warm->skipped;
    submitted.skip_note = warm->first_skipped;
    sweep.warm = std::move(warm->trials);
  }
  sweep.name = spec->name;
  sweep.algorithm = spec->algorithm;
  sweep.spec_text = yaml;
  sweep.identity = identity;
  sweep.episodes_per_job = jobs->front().params.Int("episodes");
  sweep.created_at = clock_();
  sweep.planned_jobs = spec->JobCount();
  sweep.objectives = spec->AllObjectives();
  QueuedJobs created;
  auto id = store_.CreateSweep(sweep, *jobs, &created);
  if (!id.ok()) return Status::Internal(id.status().message());
  SetPlan(*id, *spec, file, sweep.episodes_per_job);
  jobs_.AddQueued(created);
  spdlog::info("sweep {} '{}': {} jobs queued{}", *id, spec->name, jobs->size(),
               spec->scheduler ? ", scheduler " + SchedulerKindName(spec->scheduler->kind) : "");
  if (spec->start_from) {
    spdlog::info("sweep {}: starts from {} scored configurations of sweep {} in {}{}", *id,
                 submitted.warm_trials, spec->start_from->sweep, spec->start_from->db,
                 submitted.warm_skipped == 0
                     ? std::string()
                     : fmt::format(" ({} skipped; the first: {})", submitted.warm_skipped,
                                   submitted.skip_note));
  }
  submitted.sweep_id = *id;
  submitted.jobs = spec->JobCount();
  return submitted;
}

namespace {

// Why `spec` cannot be extended to `count` configurations exactly; "" when it can.
std::string WhyNotExtended(const SweepSpec& spec, int64_t count) {
  using M = SweepSpec::Method;
  if (spec.method == M::kGrid) {
    return "a grid's configurations are its lists' combinations; add values to them and run it "
           "as a new sweep";
  }
  if (spec.method == M::kPbt) return "a PBT population does not grow; run a larger one anew";
  if (count < spec.count) {
    return "count " + std::to_string(count) + ": expected at least its " +
           std::to_string(spec.count) + " configurations";
  }
  if (spec.scheduler && spec.method == M::kRandom) {
    return "its scheduler ranks every configuration at each rung, so the new ones would have "
           "changed the decisions already taken";
  }
  // (CMA-ES's generation goes on from the same state and streams, whatever it was cut at.)
  if (spec.searched() && spec.method != SweepSpec::Method::kCmaes &&
      spec.count % spec.tpe_batch != 0) {
    return "its last batch was cut short at " + std::to_string(spec.count % spec.tpe_batch) +
           " of " + std::to_string(spec.tpe_batch) +
           " configurations: the rest of that batch, proposed now, would learn from its results, "
           "which a search of the larger count from the start had not seen";
  }
  return "";
}

}  // namespace

StatusOr<SweepPlanner::Extended> SweepPlanner::Extend(int64_t sweep_id, int64_t count,
                                                      int64_t max_jobs) {
  auto stored = store_.GetSweep(sweep_id);
  if (!stored.ok()) return stored.status();
  if (stored->status == SweepStatus::kCancelled) {
    return Status::InvalidArgument("sweep " + std::to_string(sweep_id) +
                                   " was cancelled: submit it again to resume it first");
  }
  auto spec = ParseSweepSpec(stored->spec_text, stored->name, algorithms_);
  if (!spec.ok()) return Status::Internal("its stored file: " + spec.status().message());
  std::string why = WhyNotExtended(*spec, count);
  if (auto ended = store_.SearchEnd(sweep_id); !ended.ok()) {
    return Status::Internal(ended.status().message());
  } else if (why.empty() && *ended) {
    why = "its budget ended the search (" + **ended + "); start a new one from it with start_from";
  }
  if (!why.empty()) {
    return Status::InvalidArgument("sweep " + std::to_string(sweep_id) +
                                   " cannot be extended: " + why);
  }
  if (count == spec->count) return Extended{spec->JobCount(), 0};  // done before: resumed
  auto text = WithCount(stored->spec_text, count);
  if (!text.ok()) return Status::InvalidArgument(stored->name + ": " + text.status().message());
  auto grown = ParseSweepSpec(*text, stored->name, algorithms_);
  if (!grown.ok()) return Status::InvalidArgument(grown.status().message());
  auto jobs = store_.SweepJobs(sweep_id);
  if (!jobs.ok()) return Status::Internal(jobs.status().message());
  std::vector<JobSpec> added;
  if (!grown->batched()) {
    // A random search's configurations are drawn one after another from its seed: the first
    // ones are those it has, the rest are new.
    auto all = ExpandSweep(*grown, stored->name, algorithms_, max_jobs, options_.check_job);
    if (!all.ok()) return Status::InvalidArgument(all.status().message());
    for (size_t i = 0; i < all->size(); ++i) {
      if (i < jobs->size() && (*all)[i].params.ToJson() != (*jobs)[i].params_json) {
        return Status::Internal("its stored jobs are not the ones its file draws");
      }
      if (i >= jobs->size()) added.push_back((*all)[i]);
    }
  } else if (grown->JobCount() > max_jobs) {
    return Status::InvalidArgument(stored->name + ": the sweep would have " +
                                   std::to_string(grown->JobCount()) + " jobs, over the limit of " +
                                   std::to_string(max_jobs));
  }
  QueuedJobs created;
  if (const Status s = store_.ExtendSweep(sweep_id, *text, CanonicalSpec(*grown), grown->JobCount(),
                                          added, &created);
      !s.ok()) {
    return Status::Internal(s.message());
  }
  SetPlan(sweep_id, *grown, stored->name, stored->episodes_per_job);
  config_index_.erase(sweep_id);  // it has new jobs
  jobs_.AddQueued(created);
  if (grown->batched()) to_propose_.insert(sweep_id);
  spdlog::info("sweep {} extended from {} to {} configurations", sweep_id, spec->count, count);
  return Extended{grown->JobCount(), count - spec->count};
}

StatusOr<SweepPlanner::Updated> SweepPlanner::Update(int64_t sweep_id,
                                                     std::optional<int64_t> max_concurrent,
                                                     std::optional<int64_t> count,
                                                     int64_t max_jobs) {
  auto stored = store_.GetSweep(sweep_id);
  if (!stored.ok()) return stored.status();
  auto spec = ParseSweepSpec(stored->spec_text, stored->name, algorithms_);
  if (!spec.ok()) return Status::Internal("its stored file: " + spec.status().message());
  const std::string id = "sweep " + std::to_string(sweep_id);
  if (max_concurrent && (*max_concurrent < 0 || *max_concurrent > kMaxConcurrentLimit)) {
    return Status::InvalidArgument("--max-concurrent " + std::to_string(*max_concurrent) +
                                   ": expected 0 (no limit) to " +
                                   std::to_string(kMaxConcurrentLimit));
  }
  if (!count && stored->status != SweepStatus::kActive) {
    return Status::InvalidArgument(id + " has ended (" +
                                   std::string(SweepStatusName(stored->status)) +
                                   "): nothing of it runs to limit");
  }
  Updated out;
  out.jobs = spec->JobCount();
  if (max_concurrent && *max_concurrent != spec->max_concurrent) {
    auto text = WithTopLevelInt(stored->spec_text, "max_concurrent", *max_concurrent);
    if (!text.ok()) return Status::InvalidArgument(stored->name + ": " + text.status().message());
    auto changed = ParseSweepSpec(*text, stored->name, algorithms_);
    if (!changed.ok() || changed->max_concurrent != *max_concurrent ||
        CanonicalSpec(*changed) != CanonicalSpec(*spec)) {
      return Status::Internal("its stored file did not take max_concurrent");
    }
    if (const Status s = store_.SetSpecText(sweep_id, *text); !s.ok()) {
      return Status::Internal(s.message());
    }
    const auto limit = [](int64_t n) { return n == 0 ? std::string("none") : std::to_string(n); };
    out.changes.push_back("max_concurrent: " + limit(spec->max_concurrent) + " -> " +
                          limit(*max_concurrent));
    SetPlan(sweep_id, *changed, stored->name, stored->episodes_per_job);
    spdlog::info("{}: {}", id, out.changes.back());
  }
  if (count) {
    auto extended = Extend(sweep_id, *count, max_jobs);
    if (!extended.ok()) return extended.status();
    if (extended->added > 0) {
      out.changes.push_back("count: " + std::to_string(spec->count) + " -> " +
                            std::to_string(*count));
    }
    out.jobs = extended->jobs;
  }
  return out;
}

void SweepPlanner::SetPlan(int64_t sweep_id, const SweepSpec& spec, const std::string& file,
                           int64_t episodes) {
  SweepPlan plan;
  if (spec.scheduler) {
    plan.pauses =
        std::make_unique<Scheduler>(*spec.scheduler, spec.AllObjectives(), spec.name, episodes);
  }
  if (spec.pbt) {
    if (auto params = SpecParams(spec, algorithms_); params.ok()) {
      plan.pauses = std::make_unique<Pbt>(spec, **params, episodes);
    }
  }
  plan.schedules = spec.schedules;
  if (spec.batched()) plan.search = spec;
  plan.file = file;
  plan.models = spec.models;
  plan.objective = spec.objective;
  plan.program = spec.program;
  plan.timeout_seconds = spec.timeout_seconds;
  plan.max_concurrent = spec.max_concurrent;
  plan.pbt = spec.pbt.has_value();
  plan.resources = spec.resources;
  jobs_.SetMaxConcurrent(sweep_id, spec.max_concurrent);
  plans_[sweep_id] = std::move(plan);
}

SweepPlan& SweepPlanner::PlanOf(int64_t sweep_id) {
  if (const auto it = plans_.find(sweep_id); it != plans_.end()) return it->second;
  // Read back from the sweep's stored file (a restart): what was valid at submit parses now.
  if (auto sweep = store_.GetSweep(sweep_id); !sweep.ok()) {
    spdlog::warn("sweep {}: cannot read its file ({}); its jobs run to the end", sweep_id,
                 sweep.status().message());
  } else if (auto spec = ParseSweepSpec(sweep->spec_text, sweep->name, algorithms_); !spec.ok()) {
    spdlog::warn("sweep {}: its file no longer parses ({}); its jobs run to the end", sweep_id,
                 spec.status().message());
  } else {
    SetPlan(sweep_id, *spec, sweep->name, sweep->episodes_per_job);
  }
  return plans_[sweep_id];
}

Status SweepPlanner::Recover() {
  // A TPE search may have ended a batch just before the crash: its next one is still to come.
  auto active = store_.ActiveSweeps();
  if (!active.ok()) return active.status();
  for (const int64_t sweep : *active) {
    if (PlanOf(sweep).search) to_propose_.insert(sweep);
    // Models stored before the restart are ranked again once it has nothing running.
    if (PlanOf(sweep).models.keep == ModelsRule::Keep::kBest) {
      models_added_.emplace(sweep, std::make_pair(0, 0));
    }
  }
  return Status::Ok();
}

void SweepPlanner::Resumed(int64_t sweep_id) {
  if (PlanOf(sweep_id).search) to_propose_.insert(sweep_id);
}

void SweepPlanner::ModelStored(int64_t sweep_id, int64_t bytes) {
  if (PlanOf(sweep_id).models.keep != ModelsRule::Keep::kBest) return;
  auto& [count, total] = models_added_[sweep_id];
  ++count;
  total += bytes;
}

void SweepPlanner::Round() {
  Schedule();
  ProposeBatches();
  PruneModels();
}

void SweepPlanner::AddParamChanges(const Job& job, wire::JobAssignment* a) {
  const SweepPlan& plan = PlanOf(job.def.sweep_id);
  if (plan.schedules.empty()) return;
  const auto algo = algorithms_.find(job.def.algorithm);
  if (algo == algorithms_.end()) return;
  auto base = ParamSetFromJson(job.def.algorithm, algo->second, job.def.params_json);
  if (!base.ok()) return;  // the worker refuses the job with its own reading of them
  for (const auto& [episode, params] : ScheduledChanges(*base, plan.schedules)) {
    wire::ParamChange* c = a->add_changes();
    c->set_episode(episode);
    c->set_params_json(params.ToJson());
  }
}

// ---- Pauses

void SweepPlanner::Schedule() {
  for (const int64_t sweep : jobs_.TakeTouchedSweeps()) {
    if (PlanOf(sweep).search) to_propose_.insert(sweep);
    // A sweep without pauses has nothing to decide (and costs no query), unless jobs were
    // paused by a policy whose file no longer parses: those run to the end.
    if (PausesOf(sweep) != nullptr) {
      to_schedule_.insert(sweep);
    } else {
      for (const int64_t id : jobs_.PausedIn(sweep)) jobs_.Promote(id);
    }
  }
  // Deciding reads every job of the sweep: in a sweep of many jobs, at most schedule_share of
  // the coordinator's time goes to it (a tenth: a decision waits ten times the last one's cost).
  const double started = clock_();
  if (started < next_schedule_) return;
  for (auto it = to_schedule_.begin(); it != to_schedule_.end();) {
    const int64_t sweep_id = *it;
    PausePolicy& policy = *PlanOf(sweep_id).pauses;
    auto stored = store_.SweepJobs(sweep_id);
    if (!stored.ok()) {
      spdlog::warn("sweep {}: reading its jobs failed ({}); deciding later", sweep_id,
                   stored.status().message());
      ++it;
      continue;
    }
    it = to_schedule_.erase(it);
    if (std::all_of(stored->begin(), stored->end(),
                    [](const SweepJob& j) { return IsFinal(j.status); })) {
      // The sweep is over: its metrics and (asynchronous PBT) held states are needed no more.
      for (const SweepJob& j : *stored) {
        metrics_.erase(metrics_.lower_bound({j.id, INT64_MIN, 0}),
                       metrics_.lower_bound({j.id + 1, INT64_MIN, 0}));
      }
      if (policy.HoldsStates()) {
        if (const Status s = store_.DropHeldPbtStates(sweep_id); !s.ok()) {
          spdlog::warn("sweep {}: dropping its held PBT states failed ({})", sweep_id, s.message());
        }
      }
      continue;
    }
    deciding_ = &policy;
    auto outcome = policy.DecidePaused(sweep_id, *stored, *this);
    deciding_ = nullptr;
    bool decided = true;
    if (!outcome.ok() && outcome.status().code() == Status::Code::kUnavailable) {
      spdlog::warn("sweep {}: {}; deciding later", sweep_id, outcome.status().message());
      decided = false;
    } else if (!outcome.ok()) {
      spdlog::error("sweep {}: {}", sweep_id, outcome.status().message());
    } else {
      decided = Apply(sweep_id, policy, *outcome);
    }
    if (!decided) {  // a decision on a value that could not be read waits
      to_schedule_.insert(sweep_id);
      break;
    }
  }
  const double now = clock_();
  const double took = now - started;
  next_schedule_ =
      took > 0.001 && options_.schedule_share > 0 ? now + took / options_.schedule_share : 0.0;
}

bool SweepPlanner::Apply(int64_t sweep_id, const PausePolicy& policy, const PauseOutcome& out) {
  if (!out.steps.empty()) {
    std::optional<Store::HeldStates> hold;
    if (out.hold_states) hold = Store::HeldStates{sweep_id, out.drop_held_before};
    if (const Status s = store_.PutPbtGeneration(out.steps, clock_(), hold); !s.ok()) {
      spdlog::warn("sweep {}: storing {}'s decision failed ({}); deciding again", sweep_id,
                   policy.Name(), s.message());
      return false;
    }
    if (out.note_is_detail) {
      spdlog::debug("sweep {}: {}", sweep_id, out.note);
    } else {
      spdlog::info("sweep {}: {}", sweep_id, out.note);
    }
    for (const LineageStep& step : out.steps) {
      if (step.exploited()) jobs_.Redefine(step.job_id, step.params_json);
    }
  }
  for (const PauseOutcome::Rerun& r : out.rerun) {
    spdlog::info("job {}: {}", r.job_id, r.why);
    jobs_.Promote(r.job_id, /*past_rung=*/false);
  }
  int promoted = 0, stopped = 0;
  for (const int64_t id : out.promote) promoted += jobs_.Promote(id);
  for (const PauseOutcome::Stop& s : out.stop) {
    if (!jobs_.Stop(s.job_id, s.rung, s.reason)) continue;
    ++stopped;
    spdlog::debug("job {} stopped: {}", s.job_id, s.reason);
  }
  if (out.note.empty() && promoted + stopped > 0) {
    spdlog::info("sweep {}: {} jobs go on, {} stopped by its {} (their reasons in jobs.reason)",
                 sweep_id, promoted, stopped, policy.Name());
  }
  return true;
}

StatusOr<std::optional<double>> SweepPlanner::Metric(int64_t job_id, int64_t episode, size_t k) {
  const auto key = std::make_tuple(job_id, episode, k);
  if (const auto it = metrics_.find(key); it != metrics_.end()) return it->second;
  const Objective& objective = deciding_->objective(k);
  auto value = store_.ObjectiveValue(job_id, episode, objective, deciding_->window());
  if (!value.ok()) {
    spdlog::warn("job {}: reading its metric failed ({})", job_id, value.status().message());
    return value.status();  // not cached: read again at the next decision
  }
  // The episodes before a pause never change once stored: the value holds for good. Higher is
  // better for the schedulers and PBT alike.
  const std::optional<double> oriented =
      *value ? std::optional<double>(objective.Oriented(**value)) : std::nullopt;
  metrics_[key] = oriented;
  return oriented;
}

StatusOr<PbtStored> SweepPlanner::ReadPbt(int64_t sweep_id, bool asynchronous) {
  PbtStored out;
  auto states = store_.CheckpointEpisodes(sweep_id);
  if (!states.ok()) return states.status();
  out.checkpoint_episodes = *std::move(states);
  auto reached = store_.LineageReached(sweep_id);
  if (!reached.ok()) return reached.status();
  out.reached = *std::move(reached);
  if (asynchronous) {
    auto held = store_.HeldPbtStates(sweep_id);
    if (!held.ok()) return held.status();
    out.held = *std::move(held);
    auto took = store_.PbtTakes(sweep_id);
    if (!took.ok()) return took.status();
    out.took = *std::move(took);
  }
  return out;
}

// ---- Searches

StatusOr<std::vector<TpeTrial>> SweepPlanner::SearchHistory(int64_t sweep_id,
                                                            const std::vector<SweepJob>& jobs,
                                                            const SweepSpec& spec,
                                                            std::vector<TpeTrial>* own) {
  auto found = SpecParams(spec, algorithms_);
  if (!found.ok()) return found.status();
  // CMA-ES replays its generations whole: every configuration, those without a score too.
  const bool all = spec.method == SweepSpec::Method::kCmaes;
  auto scored = ScoredConfigurations(store_, jobs, spec, all);
  if (!scored.ok()) return scored.status();
  for (const WarmTrial& t : *scored) {
    if (auto trial = TrialOf(spec, **found, t, nullptr, all)) own->push_back(*std::move(trial));
  }
  // What it started from comes first, as it was when the search began.
  std::vector<TpeTrial> history;
  if (spec.start_from) {
    auto warm = store_.WarmTrials(sweep_id);
    if (!warm.ok()) return warm.status();
    for (const WarmTrial& t : *warm) {
      if (auto trial = TrialOf(spec, **found, t)) history.push_back(*std::move(trial));
    }
  }
  history.insert(history.end(), own->begin(), own->end());
  return history;
}

void SweepPlanner::ProposeBatches() {
  for (auto it = to_propose_.begin(); it != to_propose_.end();) {
    const int64_t sweep_id = *it;
    const SweepPlan& plan = PlanOf(sweep_id);
    auto stored = store_.SweepJobs(sweep_id);
    auto sweep = store_.GetSweep(sweep_id);
    if (!stored.ok() || !sweep.ok()) {
      ++it;  // the store is busy: next round
      continue;
    }
    it = to_propose_.erase(it);
    if (!plan.search || sweep->status != SweepStatus::kActive) continue;
    const SweepSpec& spec = *plan.search;
    // Every batch is proposed from the scores of all before it: once every job has ended.
    const bool ended = std::all_of(stored->begin(), stored->end(),
                                   [](const SweepJob& j) { return IsFinal(j.status); });
    const int64_t seeds = static_cast<int64_t>(spec.seeds.size());
    const int64_t configs = static_cast<int64_t>(stored->size()) / seeds;
    if (!ended || configs >= spec.count) continue;
    std::vector<TpeTrial> own;
    auto history = SearchHistory(sweep_id, *stored, spec, &own);
    if (!history.ok()) {
      to_propose_.insert(sweep_id);
      break;
    }
    if (const std::string spent = BudgetSpent(spec, *stored, own, clock_() - sweep->created_at);
        !spent.empty()) {
      if (const Status s = store_.EndSearch(sweep_id, spent, clock_()); !s.ok()) {
        spdlog::warn("sweep {}: storing its end failed ({}); trying again", sweep_id, s.message());
        to_propose_.insert(sweep_id);
        break;
      }
      spdlog::info("sweep {}: its budget ended the search after {} configurations: {}", sweep_id,
                   configs, spent);
      continue;
    }
    const int64_t batch = configs / spec.tpe_batch;
    auto jobs = ExpandTpeBatch(spec, plan.file, algorithms_, *history, batch, options_.check_job);
    if (!jobs.ok()) {
      // A proposal this coordinator cannot run (past a job's memory limit): the search ends.
      spdlog::error("sweep {}: batch {} cannot be proposed ({}); the search ends here", sweep_id,
                    batch + 1, jobs.status().message());
      int64_t ignored = 0;
      jobs_.CancelSweep(sweep_id, &ignored);
      continue;
    }
    QueuedJobs created;
    if (const Status s = store_.AddJobs(sweep_id, *jobs, &created); !s.ok()) {
      spdlog::warn("sweep {}: storing batch {} failed ({}); trying again", sweep_id, batch + 1,
                   s.message());
      to_propose_.insert(sweep_id);
      break;
    }
    config_index_.erase(sweep_id);  // it has new jobs
    jobs_.AddQueued(created);
    spdlog::info("sweep {}: TPE batch {} of {} proposed from {} scored configurations", sweep_id,
                 batch + 1, TpeBatchCount(spec), history->size());
  }
}

// ---- Models

void SweepPlanner::PruneModels() {
  // Ranking reads every job of the sweep: once per this many models (or bytes of them: A2C's
  // default critic makes a model of 655 KB), and once it is idle.
  constexpr int64_t kPruneEvery = 1000;
  constexpr int64_t kPruneEveryBytes = int64_t{256} << 20;
  for (auto it = models_added_.begin(); it != models_added_.end();) {
    const int64_t sweep_id = it->first;
    const auto [added, bytes] = it->second;
    if (added < kPruneEvery && bytes < kPruneEveryBytes && jobs_.JobsIn(sweep_id) > 0) {
      ++it;
      continue;
    }
    auto kept = store_.ModelSizes(sweep_id);
    std::vector<int64_t> kept_ids;
    if (kept.ok()) {
      for (const auto& [job_id, size] : *kept) kept_ids.push_back(job_id);
    }
    auto ranked = kept.ok() ? JobsToRank(sweep_id, kept_ids) : kept.status();
    auto results = ranked.ok() ? EndedScores(sweep_id, *ranked) : ranked.status();
    if (!results.ok() || !kept.ok()) {
      ++it;  // the store is busy: next round
      continue;
    }
    last_ranked_ = static_cast<int64_t>(results->size());
    const SweepPlan& plan = PlanOf(sweep_id);
    const std::vector<int64_t> rejected = ModelsToDrop(*results, plan.models, plan.objective);
    std::vector<int64_t> drop;
    for (const auto& [job_id, size] : *kept) {
      if (std::binary_search(rejected.begin(), rejected.end(), job_id)) drop.push_back(job_id);
    }
    if (const Status s = store_.DropModels(drop); !s.ok()) {
      spdlog::warn("sweep {}: dropping {} models failed ({}); trying again", sweep_id, drop.size(),
                   s.message());
      ++it;
      continue;
    }
    if (!drop.empty()) {
      spdlog::info("sweep {}: {} models kept, {} dropped by its models rule", sweep_id,
                   kept->size() - drop.size(), drop.size());
    }
    // A sweep with jobs still running is looked at again once they have ended.
    if (jobs_.JobsIn(sweep_id) > 0) {
      (it++)->second = {0, 0};
    } else {
      ended_scores_.erase(sweep_id);
      config_index_.erase(sweep_id);
      it = models_added_.erase(it);
    }
  }
}

StatusOr<std::vector<SweepJob>> SweepPlanner::JobsToRank(int64_t sweep_id,
                                                         const std::vector<int64_t>& kept) {
  // Sweeps of up to this many jobs are ranked whole at each pruning.
  constexpr size_t kRankedWhole = 10000;
  auto index = config_index_.find(sweep_id);
  if (index == config_index_.end()) {
    auto all = store_.SweepJobs(sweep_id);
    if (!all.ok() || all->size() <= kRankedWhole || PlanOf(sweep_id).pbt) return all;
    ConfigIndex built;
    built.config_of.reserve(all->size());
    for (const SweepJob& j : *all) {
      const uint64_t config = std::hash<std::string>{}(j.params_json);
      built.config_of.emplace_back(j.id, config);
      built.jobs_of[config].push_back(j.id);
    }
    std::sort(built.config_of.begin(), built.config_of.end());
    index = config_index_.emplace(sweep_id, std::move(built)).first;
  }
  const ConfigIndex& by = index->second;
  std::set<uint64_t> configs;
  for (const int64_t id : kept) {
    const auto at =
        std::lower_bound(by.config_of.begin(), by.config_of.end(), std::make_pair(id, uint64_t{0}));
    if (at != by.config_of.end() && at->first == id) configs.insert(at->second);
  }
  std::vector<int64_t> ids;
  for (const uint64_t config : configs) {
    const std::vector<int64_t>& of = by.jobs_of.at(config);
    ids.insert(ids.end(), of.begin(), of.end());
  }
  std::sort(ids.begin(), ids.end());
  return store_.SweepJobsOf(ids);
}

StatusOr<std::vector<JobResult>> SweepPlanner::EndedScores(int64_t sweep_id,
                                                           const std::vector<SweepJob>& jobs) {
  std::map<int64_t, std::vector<double>>& known = ended_scores_[sweep_id];
  const Objective& objective = PlanOf(sweep_id).objective;
  std::vector<JobResult> out;
  out.reserve(jobs.size());
  for (const SweepJob& j : jobs) {
    JobResult r = Unscored(j);
    if (IsFinal(j.status) && j.episodes > 0) {
      auto at = known.find(j.id);
      if (at == known.end()) {
        auto scores = store_.FinalScores(j.id, {objective});
        if (!scores.ok()) return scores.status();
        at = known.emplace(j.id, *scores).first;
      }
      r.scores = at->second;
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace mcsweep
