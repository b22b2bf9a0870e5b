// The sweep-service commands: coordinator, worker, submit, status, watch, results, cancel, and
// the embedded `run` that puts a coordinator and a worker in one process over inproc.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <ostream>
#include <sstream>
#include <thread>

#include "client/commands.h"
#include "client/progress.h"
#include "client/report.h"
#include "client/results_format.h"
#include "common/params.h"
#include "common/transport.h"
#include "coordinator/coordinator.h"
#include "coordinator/store.h"
#include "worker/trainer.h"
#include "worker/worker_loop.h"

namespace mcsweep {
namespace {

AlgorithmParams RegisteredAlgorithms() {
  AlgorithmParams out;
  for (const TrainerInfo& t : Trainers()) out[t.name] = t.params;
  return out;
}

int DefaultThreads(int requested) {
  if (requested > 0) return requested;
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

StatusOr<std::string> ReadSpec(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::InvalidArgument(path + ": cannot read the sweep file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int Fail(std::ostream& err, const std::string& command, const Status& s) {
  err << "mcsweep " << command << ": " << s.message() << "\n";
  return s.ExitCode();
}

// A coordinator's Error reply as a Status: bad requests are bad input.
Status FromWireError(const wire::Error& e) {
  switch (e.code()) {
    case wire::Error::BAD_REQUEST:
      return Status::InvalidArgument(e.message());
    case wire::Error::NOT_FOUND:
      return Status::NotFound(e.message());
    default:
      return Status::Internal(e.message());
  }
}

// Status and results from a coordinator or straight from a database file.
class Source {
 public:
  static StatusOr<std::unique_ptr<Source>> Open(const SourceOptions& o) {
    if (o.coordinator.empty() == o.db.empty()) {
      return Status::InvalidArgument("give exactly one of --coordinator ENDPOINT or --db FILE");
    }
    std::unique_ptr<Source> s(new Source(o));
    auto security = LoadClientSecurity(o.keys);
    if (!security.ok()) return security.status();
    s->security_ = *security;
    if (!o.db.empty()) {
      auto store = Store::Open(o.db, /*read_only=*/true);
      if (!store.ok()) return Status::InvalidArgument(store.status().message());
      s->store_ = std::move(store).value();
    }
    return s;
  }

  struct Status_ {
    std::vector<SweepCounts> sweeps;
    bool live = false;  // the fields below are known (from a coordinator)
    int64_t workers = 0, free_slots = 0, dropped = 0, store_failures = 0;
    int64_t pending_transitions = 0;
    double episodes_per_second = 0;
  };

  StatusOr<Status_> GetStatus(int64_t sweep_id) {
    Status_ out;
    if (store_) {
      auto counts = store_->Counts(sweep_id);
      if (!counts.ok()) return counts.status();
      out.sweeps = std::move(counts).value();
      return out;
    }
    wire::Envelope req;
    req.mutable_status_query()->set_sweep_id(sweep_id);
    auto reply = Ask(req);
    if (!reply.ok()) return reply.status();
    const wire::StatusReply& r = reply->status_reply();
    for (const wire::SweepStatus& s : r.sweeps()) out.sweeps.push_back(FromWire(s));
    out.live = true;
    out.workers = r.workers();
    out.free_slots = r.free_slots();
    out.dropped = r.dropped_messages();
    out.store_failures = r.store_failures();
    out.pending_transitions = r.pending_transitions();
    out.episodes_per_second = r.episodes_per_second();
    return out;
  }

  StatusOr<std::vector<JobResult>> GetResults(
      int64_t sweep_id, const std::vector<std::pair<std::string, std::string>>& where = {}) {
    if (store_) return store_->Results(sweep_id, where);
    wire::Envelope req;
    req.mutable_results_query()->set_sweep_id(sweep_id);
    for (const auto& [k, v] : where) {
      wire::ParamFilter* f = req.mutable_results_query()->add_where();
      f->set_key(k);
      f->set_value(v);
    }
    auto reply = Ask(req);
    if (!reply.ok()) return reply.status();
    std::vector<JobResult> out;
    for (const wire::JobRow& row : reply->results_reply().jobs()) out.push_back(FromWire(row));
    return out;
  }

  // Every stored episode of `job_id`, in order (page by page from a coordinator).
  StatusOr<std::vector<EpisodeResult>> GetEpisodes(int64_t job_id) {
    if (store_) return store_->Episodes(job_id);
    std::vector<EpisodeResult> out;
    int64_t from = 0;
    while (from >= 0) {
      wire::Envelope req;
      req.mutable_episodes_query()->set_job_id(job_id);
      req.mutable_episodes_query()->set_from_episode(from);
      auto reply = Ask(req);
      if (!reply.ok()) return reply.status();
      for (const wire::Episode& e : reply->episodes_reply().episodes()) {
        out.push_back(FromWire(e));
      }
      from = reply->episodes_reply().next_episode();
    }
    return out;
  }

  StatusOr<wire::Envelope> Ask(wire::Envelope req) {
    auto reply =
        Request(ctx_, options_.coordinator, std::move(req), options_.timeout_ms, security_);
    if (!reply.ok()) return reply.status();
    if (reply->has_error()) return FromWireError(reply->error());
    return reply;
  }

  bool remote() const { return !store_; }

 private:
  explicit Source(const SourceOptions& o) : options_(o) {}
  SourceOptions options_;
  ClientSecurity security_;
  TransportContext ctx_;
  std::unique_ptr<Store> store_;
};

std::string Eta(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  char buf[32];
  if (seconds < 90) {
    std::snprintf(buf, sizeof(buf), "%.0f s", seconds);
  } else if (seconds < 5400) {
    std::snprintf(buf, sizeof(buf), "%.0f min", seconds / 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%.1f h", seconds / 3600);
  }
  return buf;
}

// "12/15 jobs done, 2 running, 0 failed, 51234/75000 episodes, 2345 episodes/s, ETA 10 s"
std::string ProgressLine(const SweepCounts& c, double rate) {
  const int64_t jobs = c.queued + c.running + c.done + c.failed + c.cancelled;
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "%lld/%lld jobs done, %lld running, %lld failed, %lld/%lld episodes, %.0f "
                "episodes/s, ETA %s",
                static_cast<long long>(c.done), static_cast<long long>(jobs),
                static_cast<long long>(c.running), static_cast<long long>(c.failed),
                static_cast<long long>(c.episodes_stored), static_cast<long long>(c.episodes_total),
                rate, Eta(rate > 0 ? (c.episodes_total - c.episodes_stored) / rate : NAN).c_str());
  return buf;
}

bool Finished(const SweepCounts& c) { return c.queued == 0 && c.running == 0; }

using Clock = std::chrono::steady_clock;

}  // namespace

StatusOr<ClientSecurity> LoadClientSecurity(const ClientKeyOptions& options) {
  ClientSecurity security;
  if (options.server_key.empty() && options.key.empty()) return security;
  if (options.server_key.empty() || options.key.empty()) {
    return Status::InvalidArgument(
        "--curve-server-key and --curve-key go together (the coordinator's .pub, our .key)");
  }
  auto server = ReadKeyFile(options.server_key);
  if (!server.ok()) return server.status().WithContext("--curve-server-key");
  auto ours = ReadKeyFile(options.key);
  if (!ours.ok()) return ours.status().WithContext("--curve-key");
  if (ours->secret_key.empty()) {
    return Status::InvalidArgument("--curve-key " + options.key +
                                   ": no secret key (give the .key file, not the .pub)");
  }
  security.server_key = server->public_key;
  security.keys = *ours;
  return security;
}

int RunKeygen(const std::string& name, std::ostream& out, std::ostream& err) {
  auto keys = GenerateCurveKeyPair();
  if (!keys.ok()) return Fail(err, "keygen", keys.status());
  const Status s = WriteKeyFiles(name, *keys);
  if (!s.ok()) return Fail(err, "keygen", s);
  out << name << ".key (secret, keep it private) and " << name
      << ".pub (give it out): " << keys->public_key << "\n";
  return 0;
}

int RunCoordinatorCommand(const CoordinatorCommandOptions& options, const std::atomic<bool>& stop,
                          std::ostream& out, std::ostream& err) {
  ServerSecurity security;
  if (!options.curve_secret.empty()) {
    auto keys = ReadKeyFile(options.curve_secret);
    if (!keys.ok()) return Fail(err, "coordinator", keys.status().WithContext("--curve-secret"));
    if (keys->secret_key.empty()) {
      return Fail(err, "coordinator",
                  Status::InvalidArgument("--curve-secret " + options.curve_secret +
                                          ": no secret key (give the .key file)"));
    }
    security.keys = *keys;
    for (const std::string& path : options.curve_allow) {
      auto allowed = ReadKeyFile(path);
      if (!allowed.ok())
        return Fail(err, "coordinator", allowed.status().WithContext("--curve-allow"));
      security.allowed.insert(allowed->public_key);
    }
  } else if (!options.curve_allow.empty()) {
    return Fail(err, "coordinator",
                Status::InvalidArgument("--curve-allow needs --curve-secret (our .key)"));
  }
  for (const std::string& endpoint : options.bind) {
    if (!IsLoopbackEndpoint(endpoint) && !security.enabled() && !options.insecure) {
      return Fail(err, "coordinator",
                  Status::InvalidArgument(
                      "--bind " + endpoint +
                      ": refusing to listen off loopback without authentication. Give keys "
                      "(--curve-secret coordinator.key --curve-allow worker.pub ..., made by "
                      "mcsweep keygen), or pass --insecure on a network you trust."));
    }
  }
  auto store = Store::Open(options.db);
  if (!store.ok()) return Fail(err, "coordinator", store.status());
  TransportContext ctx;
  CoordinatorOptions copts;
  copts.max_jobs = options.max_jobs;
  copts.heartbeat_interval = options.heartbeat_ms / 1000.0;
  copts.liveness = options.liveness;
  copts.max_attempts = options.max_attempts;
  copts.security = security;
  Coordinator coordinator(ctx, **store, RegisteredAlgorithms(), copts);
  for (const std::string& endpoint : options.bind) {
    auto bound = coordinator.Bind(endpoint);
    if (!bound.ok()) return Fail(err, "coordinator", bound.status());
    // The bound endpoint on stdout, so scripts binding port * learn the port.
    out << "listening on " << *bound << std::endl;
  }
  const Status recovered = coordinator.Recover();
  if (!recovered.ok()) return Fail(err, "coordinator", recovered);
  const Status s = coordinator.Run(stop);
  if (!s.ok()) return Fail(err, "coordinator", s);
  return 0;
}

int RunWorkerCommand(const WorkerCommandOptions& options, const std::atomic<bool>& stop,
                     std::ostream& err) {
  auto security = LoadClientSecurity(options.keys);
  if (!security.ok()) return Fail(err, "worker", security.status());
  TransportContext ctx;
  WorkerOptions wopts;
  wopts.endpoint = options.connect;
  wopts.threads = DefaultThreads(options.threads);
  wopts.name = options.name;
  wopts.heartbeat_interval = options.heartbeat_ms / 1000.0;
  wopts.security = *security;
  Worker worker(ctx, wopts);
  const Status s = worker.Run(stop);
  if (!s.ok()) return Fail(err, "worker", s);
  return 0;
}

int RunSubmit(const SubmitOptions& options, std::ostream& out, std::ostream& err) {
  auto text = ReadSpec(options.spec);
  if (!text.ok()) return Fail(err, "submit", text.status());
  auto security = LoadClientSecurity(options.keys);
  if (!security.ok()) return Fail(err, "submit", security.status());
  TransportContext ctx;
  wire::Envelope req;
  req.mutable_submit()->set_spec_yaml(*text);
  req.mutable_submit()->set_file_name(options.spec);
  req.mutable_submit()->set_force_new(options.force_new);
  auto reply = Request(ctx, options.coordinator, req, options.timeout_ms, *security);
  if (!reply.ok()) return Fail(err, "submit", reply.status());
  if (reply->has_error()) return Fail(err, "submit", FromWireError(reply->error()));
  if (!reply->has_submit_reply()) return Fail(err, "submit", Status::Internal("unexpected reply"));
  out << reply->submit_reply().sweep_id() << "\n";
  err << "sweep " << reply->submit_reply().sweep_id() << ": " << reply->submit_reply().jobs()
      << " jobs"
      << (reply->submit_reply().existing() ? " (already submitted; --new for another)" : " queued")
      << "\n";
  return 0;
}

int RunStatus(const SourceOptions& source_options, int64_t sweep_id, std::ostream& out,
              std::ostream& err) {
  auto source = Source::Open(source_options);
  if (!source.ok()) return Fail(err, "status", source.status());
  auto status = (*source)->GetStatus(sweep_id);
  if (!status.ok()) return Fail(err, "status", status.status());
  out << FormatStatus(status->sweeps);
  if (status->live) {
    char line[200];
    std::snprintf(line, sizeof(line),
                  "workers: %lld (%lld free slots), %.0f episodes/s stored, %lld messages "
                  "dropped, %lld failed commits\n",
                  static_cast<long long>(status->workers),
                  static_cast<long long>(status->free_slots), status->episodes_per_second,
                  static_cast<long long>(status->dropped),
                  static_cast<long long>(status->store_failures));
    out << line;
    if (status->pending_transitions > 0) {
      out << status->pending_transitions << " job state change"
          << (status->pending_transitions == 1 ? "" : "s")
          << " waiting for the database (busy or unavailable; retried every round)\n";
    }
  }
  return 0;
}

int RunWatch(const SourceOptions& source_options, int64_t sweep_id, const std::atomic<bool>& stop,
             std::ostream& out, std::ostream& err) {
  auto source = Source::Open(source_options);
  if (!source.ok()) return Fail(err, "watch", source.status());
  std::unique_ptr<ProgressBar> bar;
  int64_t last_episodes = -1;
  auto last_time = Clock::now();
  double rate = 0;
  while (true) {
    auto status = (*source)->GetStatus(sweep_id);
    if (!status.ok()) return Fail(err, "watch", status.status());
    if (status->sweeps.empty()) return Fail(err, "watch", Status::NotFound("no such sweep"));
    const SweepCounts& c = status->sweeps.front();
    const auto now = Clock::now();
    if (status->live) {
      rate = status->episodes_per_second;
    } else if (last_episodes >= 0) {
      const double dt = std::chrono::duration<double>(now - last_time).count();
      if (dt > 0) rate = (c.episodes_stored - last_episodes) / dt;
    }
    last_episodes = c.episodes_stored;
    last_time = now;
    if (!bar) bar = std::make_unique<ProgressBar>(c.episodes_total, "episodes");
    const std::string line = ProgressLine(c, rate);
    if (bar->enabled()) {
      bar->Update(c.episodes_stored, "| " + line);
    } else {
      out << line << std::endl;
    }
    if (Finished(c) || stop.load()) {
      bar->Finish();
      out << "sweep " << c.sweep_id << ": " << ProgressLine(c, rate) << "\n";
      return 0;
    }
    for (int i = 0; i < 10 && !stop.load(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
}

int RunResults(const ResultsOptions& options, std::ostream& out, std::ostream& err) {
  if (options.format != "table" && options.format != "csv" && options.format != "json") {
    return Fail(err, "results",
                Status::InvalidArgument("--format: expected table, csv or json, got '" +
                                        options.format + "'"));
  }
  std::vector<std::pair<std::string, std::string>> where;
  for (const std::string& w : options.where) {
    auto kv = SplitAssignment(w);
    if (!kv.ok()) return Fail(err, "results", kv.status().WithContext("--where"));
    where.push_back(*kv);
  }
  if (options.top < 0) {
    return Fail(err, "results", Status::InvalidArgument("--top: expected a count >= 0"));
  }
  auto source = Source::Open(options.source);
  if (!source.ok()) return Fail(err, "results", source.status());
  auto results = (*source)->GetResults(options.sweep_id, where);
  if (!results.ok()) return Fail(err, "results", results.status());
  if (!options.sort.empty()) {
    const Status s = SortResults(options.sort, &*results);
    if (!s.ok()) return Fail(err, "results", s);
  }
  if (options.top > 0 && static_cast<int64_t>(results->size()) > options.top) {
    results->resize(static_cast<size_t>(options.top));
  }
  out << FormatResults(*results, options.format);
  return 0;
}

int RunExport(const ExportOptions& options, std::ostream& out, std::ostream& err) {
  if (!options.episodes) {
    return Fail(err, "export", Status::InvalidArgument("say what to export: --episodes"));
  }
  if (options.format != "csv" && options.format != "json") {
    return Fail(
        err, "export",
        Status::InvalidArgument("--format: expected csv or json, got '" + options.format + "'"));
  }
  auto source = Source::Open(options.source);
  if (!source.ok()) return Fail(err, "export", source.status());
  auto jobs = (*source)->GetResults(options.sweep_id);
  if (!jobs.ok()) return Fail(err, "export", jobs.status());
  std::ofstream file;
  std::ostream* sink = &out;
  if (!options.out.empty()) {
    file.open(options.out, std::ios::trunc);
    if (!file) return Fail(err, "export", Status::IoError("cannot write " + options.out));
    sink = &file;
  }
  EpisodeExporter exporter(*sink, options.format, *jobs);
  for (const JobResult& job : *jobs) {
    auto rows = (*source)->GetEpisodes(job.job_id);
    if (!rows.ok()) return Fail(err, "export", rows.status());
    for (const EpisodeResult& row : *rows) exporter.Row(job.job_id, row);
  }
  exporter.Finish();
  sink->flush();
  if (!*sink) return Fail(err, "export", Status::IoError("writing the export failed"));
  return 0;
}

int RunReport(const ReportCommandOptions& options, std::ostream& out, std::ostream& err) {
  if (options.window < 1) {
    return Fail(err, "report", Status::InvalidArgument("--window: expected an integer >= 1"));
  }
  if (options.max_curves < 1) {
    return Fail(err, "report", Status::InvalidArgument("--max-curves: expected an integer >= 1"));
  }
  auto source = Source::Open(options.source);
  if (!source.ok()) return Fail(err, "report", source.status());
  ReportData data;
  auto status = (*source)->GetStatus(options.sweep_id);
  if (!status.ok()) return Fail(err, "report", status.status());
  if (status->sweeps.empty()) return Fail(err, "report", Status::NotFound("no such sweep"));
  data.sweep = status->sweeps.front();
  auto jobs = (*source)->GetResults(options.sweep_id);
  if (!jobs.ok()) return Fail(err, "report", jobs.status());
  data.jobs = std::move(jobs).value();
  if (!options.facet_by.empty() && options.facet_by != "none") {
    const std::vector<std::string> swept = SweptParameters(data.jobs);
    if (std::find(swept.begin(), swept.end(), options.facet_by) == swept.end()) {
      std::string names;
      for (const std::string& k : swept) names += (names.empty() ? "" : ", ") + k;
      return Fail(err, "report",
                  Status::InvalidArgument(
                      "--facet-by " + options.facet_by + ": expected none or a swept parameter (" +
                      (names.empty() ? "this sweep sweeps none" : names) + ")"));
    }
  }
  ReportOptions ro;
  ro.window = options.window;
  ro.zoom_from = options.zoom_from;
  ro.max_curves = options.max_curves;
  ro.facet_by = options.facet_by;
  // Every run's summary first, then the episodes of the best configurations of each plot. Runs
  // read in the first pass are kept up to keep_rows episodes (2 M, about 220 MB), so a sweep that
  // small is read once, and a bigger one holds no more than that and the runs the curves draw.
  size_t kept = 0;
  for (const JobResult& job : data.jobs) {
    auto rows = (*source)->GetEpisodes(job.job_id);
    if (!rows.ok()) return Fail(err, "report", rows.status());
    data.summaries[job.job_id] = SummariseRun(*rows, ro.window);
    if (kept + rows->size() <= options.keep_rows) {
      kept += rows->size();
      data.episodes[job.job_id] = std::move(rows).value();
    }
  }
  const std::vector<int64_t> drawn = JobsToDraw(data, ro);
  for (auto it = data.episodes.begin(); it != data.episodes.end();) {
    it = std::binary_search(drawn.begin(), drawn.end(), it->first) ? std::next(it)
                                                                   : data.episodes.erase(it);
  }
  for (const int64_t job : drawn) {
    if (data.episodes.count(job) > 0) continue;
    auto rows = (*source)->GetEpisodes(job);
    if (!rows.ok()) return Fail(err, "report", rows.status());
    data.episodes[job] = std::move(rows).value();
  }
  // Written beside the target and renamed over it, so a failed write leaves no half report.
  const std::string partial = options.out + ".partial";
  {
    std::ofstream file(partial, std::ios::trunc);
    file << BuildReport(data, ro);
    file.flush();
    if (!file) {
      std::remove(partial.c_str());
      return Fail(err, "report", Status::IoError("cannot write " + options.out));
    }
  }
  if (std::rename(partial.c_str(), options.out.c_str()) != 0) {
    std::remove(partial.c_str());
    return Fail(err, "report", Status::IoError("cannot write " + options.out));
  }
  out << options.out << "\n";
  return 0;
}

int RunCancel(const SourceOptions& source_options, int64_t sweep_id, std::ostream& out,
              std::ostream& err) {
  if (source_options.coordinator.empty()) {
    return Fail(err, "cancel", Status::InvalidArgument("--coordinator ENDPOINT is required"));
  }
  auto source = Source::Open(source_options);
  if (!source.ok()) return Fail(err, "cancel", source.status());
  wire::Envelope req;
  req.mutable_cancel()->set_sweep_id(sweep_id);
  auto reply = (*source)->Ask(req);
  if (!reply.ok()) return Fail(err, "cancel", reply.status());
  out << "sweep " << sweep_id << ": " << reply->cancel_reply().cancelled()
      << " queued jobs cancelled, " << reply->cancel_reply().stopping()
      << " running jobs told to stop\n";
  return 0;
}

int RunEmbedded(const RunOptions& options, const std::atomic<bool>& stop, std::ostream& out,
                std::ostream& err) {
  auto text = ReadSpec(options.spec);
  if (!text.ok()) return Fail(err, "run", text.status());
  // Validate before touching the database, so bad input stores nothing and creates no file.
  const AlgorithmParams algorithms = RegisteredAlgorithms();
  auto spec = ParseSweepSpec(*text, options.spec, algorithms);
  if (!spec.ok()) return Fail(err, "run", spec.status());
  auto expanded = ExpandSweep(*spec, options.spec, algorithms, options.max_jobs);
  if (!expanded.ok()) return Fail(err, "run", expanded.status());

  auto store = Store::Open(options.db);
  if (!store.ok()) return Fail(err, "run", store.status());
  TransportContext ctx;
  const std::string endpoint = "inproc://mcsweep-run";
  CoordinatorOptions copts;
  copts.max_jobs = options.max_jobs;
  copts.adopt_running = false;  // our worker is new: nothing from the last run is still running
  Coordinator coordinator(ctx, **store, algorithms, copts);
  auto bound = coordinator.Bind(endpoint);
  if (!bound.ok()) return Fail(err, "run", bound.status());
  const Status recovered = coordinator.Recover();
  if (!recovered.ok()) return Fail(err, "run", recovered);

  std::atomic<bool> coordinator_stop{false}, worker_stop{false};
  Status coordinator_status;
  std::thread coordinator_thread([&] { coordinator_status = coordinator.Run(coordinator_stop); });
  WorkerOptions wopts;
  wopts.endpoint = endpoint;
  wopts.threads = DefaultThreads(options.threads);
  wopts.name = "embedded";
  wopts.heartbeat_interval = 0.2;
  Worker worker(ctx, wopts);
  std::thread worker_thread([&] { (void)worker.Run(worker_stop); });
  auto shutdown = [&] {
    worker_stop = true;
    worker_thread.join();
    coordinator_stop = true;
    coordinator_thread.join();
  };

  const auto start = Clock::now();
  wire::Envelope req;
  req.mutable_submit()->set_spec_yaml(*text);
  req.mutable_submit()->set_file_name(options.spec);
  req.mutable_submit()->set_force_new(options.force_new);
  auto reply = Request(ctx, endpoint, req, 60000);
  if (!reply.ok() || reply->has_error()) {
    shutdown();
    return Fail(err, "run", reply.ok() ? FromWireError(reply->error()) : reply.status());
  }
  const int64_t sweep_id = reply->submit_reply().sweep_id();
  err << "sweep " << sweep_id << " '" << spec->name << "': " << expanded->size() << " jobs on "
      << wopts.threads << " threads, database " << options.db
      << (reply->submit_reply().existing() ? " (resuming)" : "") << "\n";

  std::unique_ptr<ProgressBar> bar;
  SweepCounts last;
  bool interrupted = false;
  while (true) {
    wire::Envelope q;
    q.mutable_status_query()->set_sweep_id(sweep_id);
    auto status = Request(ctx, endpoint, q, 10000);
    if (status.ok() && status->has_status_reply() && status->status_reply().sweeps_size() > 0) {
      last = FromWire(status->status_reply().sweeps(0));
      if (!bar) bar = std::make_unique<ProgressBar>(last.episodes_total, "episodes");
      bar->Update(last.episodes_stored,
                  "| " + ProgressLine(last, status->status_reply().episodes_per_second()));
      if (Finished(last)) break;
    }
    if (stop.load()) {
      interrupted = true;
      break;
    }
    if (!coordinator_status.ok()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  if (bar) bar->Finish();
  shutdown();
  if (!coordinator_status.ok()) return Fail(err, "run", coordinator_status);

  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  auto results = (*store)->Results(sweep_id);
  if (results.ok()) out << FormatResults(*results, "table");
  auto counts = (*store)->Counts(sweep_id);
  if (counts.ok() && !counts->empty()) last = counts->front();
  char line[256];
  std::snprintf(line, sizeof(line),
                "sweep %lld: %lld jobs done, %lld failed, %lld episodes stored in %.1f s; "
                "database %s%s\n",
                static_cast<long long>(sweep_id), static_cast<long long>(last.done),
                static_cast<long long>(last.failed), static_cast<long long>(last.episodes_stored),
                seconds, options.db.c_str(),
                interrupted ? " (interrupted: run the same command again to resume)" : "");
  err << line;
  if (interrupted) return 1;
  return last.failed > 0 ? 1 : 0;
}

}  // namespace mcsweep
