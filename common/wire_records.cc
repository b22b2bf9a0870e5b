#include "common/wire_records.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "common/program_params.h"
#include "common/text.h"

namespace mcsweep {

void ToWire(const EpisodeResult& e, wire::Episode* out) {
  out->set_episode(e.episode);
  out->set_total_reward(e.total_reward);
  out->set_steps(e.steps);
  out->set_reached_goal(e.reached_goal);
  out->set_epsilon(e.epsilon);
  out->set_seconds(e.seconds);
  out->set_eval_reward(e.eval_reward);
  for (const auto& [name, value] : e.metrics) {
    wire::Metric* m = out->add_metrics();
    m->set_name(name);
    m->set_value(value);
  }
}

EpisodeResult FromWire(const wire::Episode& e) {
  EpisodeResult r;
  r.episode = e.episode();
  r.total_reward = e.total_reward();
  r.steps = e.steps();
  r.reached_goal = e.reached_goal();
  r.epsilon = e.epsilon();
  r.seconds = e.seconds();
  r.eval_reward = e.eval_reward();
  r.metrics.reserve(static_cast<size_t>(e.metrics_size()));
  for (const wire::Metric& m : e.metrics()) r.metrics.emplace_back(m.name(), m.value());
  return r;
}

void ToWire(const JobResult& j, wire::JobRow* out) {
  out->set_job_id(j.job_id);
  out->set_params_json(j.params_json.str());
  out->set_seed(j.seed);
  out->set_status(std::string(JobStatusName(j.status)));
  out->set_episodes(j.episodes);
  out->set_final_moving_average(j.final_moving_average);
  out->set_best_reward(j.best_reward);
  out->set_seconds(j.seconds);
  out->set_attempts(j.attempts);
  out->set_worker(j.worker);
  out->set_devices(j.devices);
  out->set_error(j.error);
  if (std::isfinite(j.last_eval)) out->set_last_eval(j.last_eval);
  for (const auto& [name, value] : j.final_metrics) {
    wire::Metric* m = out->add_final_metrics();
    m->set_name(name);
    m->set_value(value);
  }
  for (const double v : j.scores) out->add_scores(v);
}

JobResult FromWire(const wire::JobRow& j) {
  JobResult r;
  r.job_id = j.job_id();
  r.params_json = j.params_json();
  r.seed = j.seed();
  // A status this version does not know reads as not started.
  r.status = ParseJobStatus(j.status()).value_or(JobStatus::kQueued);
  r.episodes = j.episodes();
  r.final_moving_average = j.final_moving_average();
  r.best_reward = j.best_reward();
  r.seconds = j.seconds();
  r.attempts = j.attempts();
  r.worker = j.worker();
  r.devices = Utf8Head(j.devices(), 200);
  r.error = j.error();
  r.last_eval = j.has_last_eval() ? j.last_eval() : NAN;
  for (const wire::Metric& m : j.final_metrics()) r.final_metrics.emplace_back(m.name(), m.value());
  r.scores.assign(j.scores().begin(), j.scores().end());
  return r;
}

void ToWire(const Objective& o, wire::Objective* out) {
  out->set_kind(std::string(KindName(o.kind)));
  out->set_metric(o.metric);
  out->set_minimize(o.minimize);
  out->set_window(o.window);
  out->set_over_seeds(o.OverSeedsName());
}

std::optional<Objective> FromWire(const wire::Objective& o) {
  const std::optional<Objective::Kind> kind = KindFromName(o.kind());
  // A metric's name is one a program may report (at most 64 characters of a few kinds).
  if (!kind || o.window() < 1 || (*kind == Objective::Kind::kMetric) == o.metric().empty() ||
      (!o.metric().empty() && !IsMetricName(o.metric()))) {
    return std::nullopt;
  }
  Objective out;
  out.kind = *kind;
  out.metric = o.metric();
  out.minimize = o.minimize();
  out.window = o.window();
  return WithOverSeeds(out, o.over_seeds());
}

void ToWire(const SweepCounts& c, wire::SweepStatus* out) {
  out->set_sweep_id(c.sweep_id);
  out->set_name(c.name);
  out->set_algorithm(c.algorithm);
  out->set_queued(c.queued);
  out->set_running(c.running);
  out->set_done(c.done);
  out->set_failed(c.failed);
  out->set_cancelled(c.cancelled);
  out->set_paused(c.paused);
  out->set_stopped(c.stopped);
  out->set_to_propose(c.to_propose);
  out->set_episodes_stored(c.episodes_stored);
  out->set_episodes_total(c.episodes_total);
  out->set_created_at(c.created_at);
  out->set_program(c.program);
  out->set_waiting_for_program(c.waiting_for_program);
  out->set_replayed(c.replayed);
  out->set_interrupted(c.interrupted);
  out->set_eta_seconds(c.eta_seconds);
  out->set_search_end(c.search_end);
  out->set_failed_unrun(c.failed_unrun);
  out->set_waiting_for(c.waiting_for);
}

SweepCounts FromWire(const wire::SweepStatus& s) {
  SweepCounts c;
  c.sweep_id = s.sweep_id();
  c.name = s.name();
  c.algorithm = s.algorithm();
  c.created_at = s.created_at();
  c.queued = s.queued();
  c.running = s.running();
  c.done = s.done();
  c.failed = s.failed();
  c.cancelled = s.cancelled();
  c.paused = s.paused();
  c.stopped = s.stopped();
  c.to_propose = s.to_propose();
  c.episodes_stored = s.episodes_stored();
  c.episodes_total = s.episodes_total();
  c.program = s.program();
  c.waiting_for_program = s.waiting_for_program();
  c.replayed = s.replayed();
  c.interrupted = s.interrupted();
  c.eta_seconds = s.eta_seconds();
  c.search_end = s.search_end();
  c.failed_unrun = s.failed_unrun();
  c.waiting_for = s.waiting_for();
  return c;
}

void ToWire(const LineageStep& s, wire::LineageRow* out) {
  out->set_job_id(s.job_id);
  out->set_generation(s.generation);
  out->set_episode(s.episode);
  out->set_member(s.member);
  out->set_parent_job_id(s.parent_job_id);
  out->set_parent_member(s.parent_member);
  out->set_params_json(s.params_json);
  out->set_score(s.score);
}

LineageStep FromWire(int64_t sweep_id, const wire::LineageRow& r) {
  LineageStep s;
  s.sweep_id = sweep_id;
  s.job_id = r.job_id();
  s.generation = r.generation();
  s.episode = r.episode();
  s.member = r.member();
  s.parent_job_id = r.parent_job_id();
  s.parent_member = r.parent_member();
  s.params_json = r.params_json();
  s.score = r.score();
  return s;
}

}  // namespace mcsweep
