// `mcsweep run`: a sweep on this machine, with no server to start. The sweep file is validated
// before the database is touched; then an EmbeddedService runs it, the progress bar follows it,
// and the results table closes it.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <ostream>
#include <thread>

#include "client/command_util.h"
#include "client/progress.h"
#include "client/query/results_format.h"
#include "client/service/commands.h"
#include "client/service/embedded.h"
#include "client/service/model_check.h"
#include "common/score.h"
#include "common/sweep_expansion.h"
#include "common/text.h"
#include "common/wire_records.h"
#include "worker/trainer.h"

namespace mcsweep {
namespace {

using Clock = std::chrono::steady_clock;

// A sweep file read and checked: nothing is stored from a bad one, not even a database file.
struct CheckedSweep {
  std::string text;
  SweepSpec spec;
  size_t jobs = 0;
  Resources most{0, 0, 0};  // the most any of its (first) jobs asks, each resource on its own
};

StatusOr<CheckedSweep> CheckSweepFile(const RunOptions& options,
                                      const AlgorithmParams& algorithms) {
  CheckedSweep out;
  auto text = ReadSpec(options.spec);
  if (!text.ok()) return text.status();
  out.text = std::move(text).value();
  auto spec = ParseSweepSpec(out.text, options.spec, algorithms);
  if (!spec.ok()) return spec.status();
  out.spec = std::move(spec).value();
  auto jobs =
      ExpandSweep(out.spec, options.spec, algorithms, options.max_jobs, RegisteredJobCheck());
  if (!jobs.ok()) return jobs.status();
  out.jobs = jobs->size();
  for (const JobSpec& job : *jobs) {
    auto asks = JobResources(out.spec.resources, job.params.ToJson());
    if (!asks.ok()) return asks.status().WithContext(options.spec);
    out.most = {std::max(out.most.cpus, asks->cpus), std::max(out.most.gpus, asks->gpus),
                std::max(out.most.memory_mib, asks->memory_mib)};
  }
  return out;
}

// `run`'s one worker offers this machine's threads, no GPU and no memory bound: a sweep whose
// jobs ask more would wait for ever.
Status CheckRunnableHere(const CheckedSweep& sweep, const RunOptions& options) {
  const int threads = DefaultThreads(options.threads);
  if (sweep.most.gpus == 0 && sweep.most.cpus <= threads) return Status::Ok();
  return Status::InvalidArgument(fmt::format(
      "{}: resources: its jobs ask up to {}; mcsweep run offers {} here and no GPU (start a "
      "coordinator and workers that offer them: mcsweep worker --cpus N --gpus 0,1)",
      options.spec, ResourcesText({sweep.most.cpus, sweep.most.gpus, 0}), Plural(threads, "CPU")));
}

// A sweep of a user's program needs the command that runs it here.
Status CheckProgramDeclared(const RunOptions& options, const SweepSpec& spec,
                            const std::map<std::string, std::string>& programs) {
  if (spec.program.empty() || programs.count(spec.program) > 0) return Status::Ok();
  return Status::InvalidArgument(options.spec + ": program: '" + spec.program +
                                 "' is not declared; say what runs it with --program " +
                                 spec.program +
                                 "=COMMAND (a sweep file names a program, only "
                                 "its operator says what it runs)");
}

WorkerOptions LocalWorker(const RunOptions& options) {
  WorkerOptions w;
  w.threads = DefaultThreads(options.threads);
  w.name = "embedded";
  w.heartbeat_interval = 0.2;
  w.log_failures = false;  // the coordinator beside it says each once, with what follows
  return w;
}

StatusOr<wire::SubmitReply> Submit(EmbeddedService& service, const CheckedSweep& sweep,
                                   const RunOptions& options) {
  wire::Envelope req;
  req.mutable_submit()->set_spec_yaml(sweep.text);
  req.mutable_submit()->set_file_name(options.spec);
  req.mutable_submit()->set_force_new(options.force_new);
  auto reply = service.Request(req, 60000);
  if (!reply.ok()) return reply.status();
  return reply->submit_reply();
}

// What the start line says of the sweep's jobs: a TPE search's all, in their batches (it
// creates the later ones as it goes); otherwise the jobs.
std::string JobsText(const SweepSpec& spec, size_t jobs) {
  if (!spec.batched()) return Plural(static_cast<int64_t>(jobs), "job");
  return fmt::format("{} in batches of {}", Plural(spec.JobCount(), "job"),
                     spec.tpe_batch * static_cast<int64_t>(spec.seeds.size()));
}

// `--retry-failed`: the sweep's failed jobs queued again; what the start line says of them.
StatusOr<std::string> RetryFailed(EmbeddedService& service, int64_t sweep_id) {
  wire::Envelope req;
  req.mutable_retry()->set_sweep_id(sweep_id);
  auto reply = service.Request(req, 60000);
  if (!reply.ok()) return reply.status();
  if (reply->has_error()) return FromWireError(reply->error());
  const int64_t n = reply->retry_reply().requeued_size();
  if (n == 0) return std::string(" (no failed job to retry)");
  return fmt::format(" ({} again from episode 0)", Plural(n, "failed job"));
}

// What the start line says of a sweep found again: resumed, its failed jobs retried, or
// nothing left to run (and, when jobs failed, the flag that runs them again).
StatusOr<std::string> ResumeNote(EmbeddedService& service, const wire::SubmitReply& submitted,
                                 bool retry_failed) {
  if (submitted.requeued() > 0) {
    return fmt::format(" (resuming; {} cancelled jobs queued again)", submitted.requeued());
  }
  if (!submitted.existing()) return std::string();
  if (retry_failed) return RetryFailed(service, submitted.sweep_id());
  wire::Envelope query;
  query.mutable_status_query()->set_sweep_id(submitted.sweep_id());
  auto reply = service.Request(query, 60000);
  if (!reply.ok()) return reply.status();
  for (const wire::SweepStatus& c : reply->status_reply().sweeps()) {
    if (c.queued() + c.running() + c.paused() + c.to_propose() > 0) continue;
    if (c.failed() == 0) return std::string(" (already done: nothing to run)");
    return fmt::format(
        " (already done: nothing to run, {} failed; the same command with --retry-failed runs "
        "{} again from episode 0)",
        c.failed() == c.done() + c.failed() + c.stopped() ? fmt::format("all {} jobs", c.failed())
                                                          : Plural(c.failed(), "job"),
        c.failed() == 1 ? "it" : "them");
  }
  return std::string(" (resuming)");
}

// Draws the progress bar until the sweep has nothing queued or running, `stop` is raised
// (returns true: interrupted) or the service fails (its error).
StatusOr<bool> Follow(EmbeddedService& service, int64_t sweep_id, const std::atomic<bool>& stop) {
  std::unique_ptr<ProgressBar> bar;
  while (true) {
    wire::Envelope q;
    q.mutable_status_query()->set_sweep_id(sweep_id);
    auto status = service.Request(q, 10000);
    if (status.ok() && status->status_reply().sweeps_size() > 0) {
      const SweepCounts last = FromWire(status->status_reply().sweeps(0));
      if (!bar) bar = std::make_unique<ProgressBar>(last.episodes_total, "episodes");
      bar->SetTotal(last.episodes_total);
      bar->Update(last.episodes_stored,
                  SweepProgressFields(last, status->status_reply().episodes_per_second()));
      if (Finished(last)) return false;
    }
    if (stop.load()) return true;
    if (service.failed()) {
      const Status s = service.Stop();
      return s.ok() ? Status::Internal("the embedded service stopped by itself") : s;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}

// A sweep of more jobs than this ends with its best configurations (kRunBest of them), not a
// row a job, unless --all.
constexpr size_t kRunJobRows = 200;
constexpr int64_t kRunBest = 10;

// The results table on `out` and the closing line on `err`; the exit code.
int Summarise(Store& store, int64_t sweep_id, const RunOptions& options, double seconds,
              bool interrupted, std::ostream& out, std::ostream& err) {
  auto results = store.Results(sweep_id);
  if (!results.ok()) return Fail(err, "run", results.status().WithContext("reading the results"));
  auto objectives = store.Objectives(sweep_id);
  if (!objectives.ok()) {
    return Fail(err, "run", objectives.status().WithContext("reading the objectives"));
  }
  const Objective& objective = objectives->front();
  if (options.all || results->size() <= kRunJobRows) {
    out << FormatResults(*results, "table", objective);
  } else {
    // A row a job would bury the answer: the best configurations, and where the rest are.
    const size_t configs = ScoreConfigurations(*results, objective).size();
    out << FormatByConfig(*results, "table", SweptParameters(*results), objective, kRunBest);
    out << fmt::format(
        "(the best {} of {} configurations; every job: mcsweep results {} or run --all; every "
        "configuration: mcsweep results {} --by-config)\n",
        std::min<size_t>(kRunBest, configs), configs, sweep_id, sweep_id);
  }
  auto counts = store.Counts(sweep_id);
  if (!counts.ok()) return Fail(err, "run", counts.status().WithContext("reading the counts"));
  const SweepCounts& c = counts->front();
  err << fmt::format(
      "sweep {}: {} done, {}{} failed, {} episodes stored in {:.1f} s; "
      "database {}{}\n",
      sweep_id, Plural(c.done, "job"),
      c.stopped > 0 ? fmt::format("{} stopped early, ", c.stopped) : "", c.failed,
      c.episodes_stored, seconds, options.db,
      interrupted ? " (interrupted: run the same command again to resume)" : "");
  if (interrupted) return 1;
  return c.failed > 0 ? 1 : 0;
}

}  // namespace

namespace {

// The service of `run` and `extend` in this process, on `store`, its worker running `programs`.
struct LocalService {
  std::unique_ptr<EmbeddedService> service;
  int threads = 0;
};
StatusOr<LocalService> StartLocal(Store& store, const AlgorithmParams& algorithms,
                                  const RunOptions& options,
                                  std::map<std::string, std::string> programs) {
  CoordinatorOptions copts;
  copts.jobs_ahead = 1;  // a short job waits on its worker for a core
  copts.max_jobs = options.max_jobs;
  copts.adopt_running = false;  // our worker is new: nothing from the last run is still running
  copts.environments = RegisteredEnvironments();
  copts.check_job = RegisteredJobCheck();
  copts.check_model = RegisteredModelCheck();
  // One worker: no other would take its jobs, so it is never set aside; each job that fails
  // ends after its attempts.
  copts.flap_failures = std::numeric_limits<int>::max();
  WorkerOptions wopts = LocalWorker(options);
  wopts.programs = std::move(programs);
  LocalService local{std::make_unique<EmbeddedService>(store, algorithms, copts, wopts),
                     wopts.threads};
  MCSWEEP_RETURN_IF_ERROR(local.service->Start());
  return local;
}

}  // namespace

int RunEmbedded(const RunOptions& options, const std::atomic<bool>& stop, std::ostream& out,
                std::ostream& err) {
  const AlgorithmParams algorithms = RegisteredAlgorithms();
  auto sweep = CheckSweepFile(options, algorithms);
  if (!sweep.ok()) return Fail(err, "run", sweep.status());
  auto programs = ParsePrograms(options.programs);
  if (!programs.ok()) return Fail(err, "run", programs.status());
  if (Status s = CheckProgramDeclared(options, sweep->spec, *programs); !s.ok()) {
    return Fail(err, "run", s);
  }
  if (Status s = CheckRunnableHere(*sweep, options); !s.ok()) return Fail(err, "run", s);
  auto store = Store::Open(options.db);
  if (!store.ok()) return Fail(err, "run", store.status());
  auto local = StartLocal(**store, algorithms, options, std::move(programs).value());
  if (!local.ok()) return Fail(err, "run", local.status());
  EmbeddedService& service = *local->service;

  const auto start = Clock::now();
  auto submitted = Submit(service, *sweep, options);
  if (!submitted.ok()) return Fail(err, "run", submitted.status());
  const int64_t sweep_id = submitted->sweep_id();
  auto note = ResumeNote(service, *submitted, options.retry_failed);
  if (!note.ok()) return Fail(err, "run", note.status());
  err << "sweep " << sweep_id << " '" << sweep->spec.name
      << "': " << JobsText(sweep->spec, sweep->jobs) << " on " << Plural(local->threads, "thread")
      << ", database " << options.db << *note << WarmStartNote(*submitted) << "\n";

  const StatusOr<bool> interrupted = Follow(service, sweep_id, stop);
  const Status stopped = service.Stop();
  if (!interrupted.ok()) return Fail(err, "run", interrupted.status());
  if (!stopped.ok()) return Fail(err, "run", stopped);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return Summarise(**store, sweep_id, options, seconds, *interrupted, out, err);
}

namespace {

// What a coordinator's reply to a change says, or why it is not one.
using ChangeSaid = std::function<StatusOr<std::string>(const wire::Envelope& reply)>;

// A change to a stored sweep (`request`), sent to the coordinator `where` names, or to one in
// this process, which then runs the sweep to its end as `run` does. `said` reads its reply.
int RunChange(const SweepChangeOptions& where, const char* command, const wire::Envelope& request,
              const ChangeSaid& said, const std::atomic<bool>& stop, std::ostream& out,
              std::ostream& err) {
  const auto read = [&](const StatusOr<wire::Envelope>& reply) -> StatusOr<std::string> {
    if (!reply.ok()) return reply.status();
    if (reply->has_error()) return FromWireError(reply->error());
    return said(*reply);
  };
  if (!where.coordinator.empty()) {
    auto security = LoadClientSecurity(where.keys);
    if (!security.ok()) return Fail(err, command, security.status());
    auto coordinator = EndpointOrPrivate(where.coordinator);
    if (!coordinator.ok()) return Fail(err, command, coordinator.status());
    TransportContext ctx;
    auto text = read(Request(ctx, *coordinator, request, where.timeout_ms, *security));
    if (!text.ok()) return Fail(err, command, text.status());
    err << *text << "\n";
    return 0;
  }
  auto db = DatabaseOrDefault(where.db, "--db FILE or --coordinator ENDPOINT");
  if (!db.ok()) return Fail(err, command, db.status());
  // The sweep is in it already: a missing file is a mistake, not a database to make.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(*db, ec)) {
    return Fail(err, command, Status::InvalidArgument("--db " + *db + ": no such database file"));
  }
  auto programs = ParsePrograms(where.programs);
  if (!programs.ok()) return Fail(err, command, programs.status());
  auto store = Store::Open(*db);
  if (!store.ok()) return Fail(err, command, store.status());
  RunOptions run;
  run.db = *db;
  run.threads = where.threads;
  run.max_jobs = where.max_jobs;
  auto local = StartLocal(**store, RegisteredAlgorithms(), run, std::move(programs).value());
  if (!local.ok()) return Fail(err, command, local.status());
  EmbeddedService& service = *local->service;
  const auto start = Clock::now();
  auto text = read(service.Request(request, 60000));
  if (!text.ok()) {
    (void)service.Stop();
    return Fail(err, command, text.status());
  }
  err << *text << "; on " << Plural(local->threads, "thread") << ", database " << *db << "\n";
  const StatusOr<bool> interrupted = Follow(service, where.sweep_id, stop);
  const Status stopped = service.Stop();
  if (!interrupted.ok()) return Fail(err, command, interrupted.status());
  if (!stopped.ok()) return Fail(err, command, stopped);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return Summarise(**store, where.sweep_id, run, seconds, *interrupted, out, err);
}

std::string ExtendedText(const wire::ExtendReply& r, int64_t count) {
  if (r.added() == 0) {
    return fmt::format("sweep {}: already {} configurations ({} in all)", r.sweep_id(), count,
                       Plural(r.jobs(), "job"));
  }
  return fmt::format("sweep {}: {} added, {} configurations and {} in all", r.sweep_id(),
                     Plural(r.added(), "configuration"), count, Plural(r.jobs(), "job"));
}

}  // namespace

int RunExtend(const ExtendOptions& options, const std::atomic<bool>& stop, std::ostream& out,
              std::ostream& err) {
  wire::Envelope req;
  req.mutable_extend()->set_sweep_id(options.sweep_id);
  req.mutable_extend()->set_count(options.count);
  return RunChange(
      options, "extend", req,
      [&options](const wire::Envelope& reply) -> StatusOr<std::string> {
        if (!reply.has_extend_reply()) return Status::Internal("unexpected reply");
        return ExtendedText(reply.extend_reply(), options.count);
      },
      stop, out, err);
}

int RunUpdate(const UpdateOptions& options, const std::atomic<bool>& stop, std::ostream& out,
              std::ostream& err) {
  if (!options.max_concurrent && !options.count) {
    return Fail(err, "update",
                Status::InvalidArgument("nothing to change: give --max-concurrent N or --count N"));
  }
  wire::Envelope req;
  req.mutable_update()->set_sweep_id(options.sweep_id);
  if (options.max_concurrent) req.mutable_update()->set_max_concurrent(*options.max_concurrent);
  if (options.count) req.mutable_update()->set_count(*options.count);
  return RunChange(
      options, "update", req,
      [](const wire::Envelope& reply) -> StatusOr<std::string> {
        if (!reply.has_update_reply()) return Status::Internal("unexpected reply");
        const wire::UpdateReply& r = reply.update_reply();
        std::string changes;
        for (const std::string& c : r.changes()) changes += (changes.empty() ? "" : ", ") + c;
        return fmt::format("sweep {}: {} ({} in all)", r.sweep_id(),
                           changes.empty() ? std::string("nothing changed") : changes,
                           Plural(r.jobs(), "job"));
      },
      stop, out, err);
}

int RunRetry(const RetryOptions& options, const std::atomic<bool>& stop, std::ostream& out,
             std::ostream& err) {
  wire::Envelope req;
  req.mutable_retry()->set_sweep_id(options.sweep_id);
  for (const int64_t id : options.jobs) req.mutable_retry()->add_job_ids(id);
  return RunChange(
      options, "retry", req,
      [](const wire::Envelope& reply) -> StatusOr<std::string> {
        if (!reply.has_retry_reply()) return Status::Internal("unexpected reply");
        const wire::RetryReply& r = reply.retry_reply();
        if (r.requeued_size() == 0) {
          return fmt::format("sweep {}: no failed job to retry", r.sweep_id());
        }
        std::string ids;
        for (const int64_t id : r.requeued()) {
          if (ids.size() > 60) {
            ids += ", ...";
            break;
          }
          ids += (ids.empty() ? "" : ", ") + std::to_string(id);
        }
        return fmt::format("sweep {}: {} queued again from episode 0 (jobs {}){}", r.sweep_id(),
                           Plural(r.requeued_size(), "failed job"), ids,
                           r.failed_left() > 0
                               ? fmt::format("; {} still failed", Plural(r.failed_left(), "job"))
                               : std::string());
      },
      stop, out, err);
}

}  // namespace mcsweep
