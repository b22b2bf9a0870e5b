// The client commands that talk to a coordinator or read a database: `mcsweep submit`, `status`,
// `watch`, `results`, `export` and `cancel`.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <set>
#include <thread>
#include <utility>

#include "client/command_util.h"
#include "client/progress.h"
#include "client/query/commands.h"
#include "client/query/lineage.h"
#include "client/query/ranking.h"
#include "client/query/results_format.h"
#include "client/query/source.h"
#include "common/eta.h"
#include "common/params.h"
#include "common/records.h"
#include "common/text.h"

namespace mcsweep {
namespace {

using Clock = std::chrono::steady_clock;

// The coordinator's own figures under the status table.
std::string LiveLine(const Source::Progress& p) {
  std::string line = fmt::format(
      "workers: {} ({} free slots), {:.0f} episodes/s stored, {} messages dropped, {} failed "
      "commits\n",
      p.workers, p.free_slots, p.episodes_per_second, p.dropped, p.store_failures);
  if (p.invalid_claims > 0) {
    line += fmt::format("{} false claims from workers rejected (their attempts failed)\n",
                        p.invalid_claims);
  }
  if (p.missed_assignments > 0) {
    line += Plural(p.missed_assignments, "assignment") +
            " taken back from workers that never listed them (queued again, no attempt spent)\n";
  }
  if (p.stalled_jobs > 0) {
    line += Plural(p.stalled_jobs, "job") +
            " taken back as stalls (nothing sent for far longer than their own pace)\n";
  }
  for (const std::string& note : p.worker_notes) line += "  worker " + note + "\n";
  for (const std::string& job : p.running_jobs) line += "  running: " + job + "\n";
  if (p.running_jobs_left > 0) {
    line += "  running: " + Plural(p.running_jobs_left, "more job") + " holding cores or GPUs\n";
  }
  if (p.pending_transitions > 0) {
    line += Plural(p.pending_transitions, "job state change") +
            " waiting for the database (busy or unavailable; retried every round)\n";
  }
  return line;
}

}  // namespace

int RunSubmit(const SubmitOptions& options, std::ostream& out, std::ostream& err) {
  auto text = ReadSpec(options.spec);
  if (!text.ok()) return Fail(err, "submit", text.status());
  auto security = LoadClientSecurity(options.keys);
  if (!security.ok()) return Fail(err, "submit", security.status());
  auto coordinator = EndpointOrPrivate(options.coordinator);
  if (!coordinator.ok()) return Fail(err, "submit", coordinator.status());
  TransportContext ctx;
  wire::Envelope req;
  req.mutable_submit()->set_spec_yaml(*text);
  req.mutable_submit()->set_file_name(options.spec);
  req.mutable_submit()->set_force_new(options.force_new);
  auto reply = Request(ctx, *coordinator, req, options.timeout_ms, *security);
  if (!reply.ok()) return Fail(err, "submit", reply.status());
  if (reply->has_error()) return Fail(err, "submit", FromWireError(reply->error()));
  if (!reply->has_submit_reply()) return Fail(err, "submit", Status::Internal("unexpected reply"));
  const wire::SubmitReply& r = reply->submit_reply();
  out << r.sweep_id() << "\n";
  err << "sweep " << r.sweep_id() << ": " << Plural(r.jobs(), "job");
  if (r.requeued() > 0) {
    err << "; it had been cancelled: " << Plural(r.requeued(), "cancelled job")
        << " queued again\n";
  } else {
    err << (r.existing() ? " (already submitted; --new for another)" : " queued")
        << WarmStartNote(r) << "\n";
  }
  return 0;
}

int RunStatus(const SourceOptions& source_options, int64_t sweep_id, std::ostream& out,
              std::ostream& err) {
  auto source = Source::Open(source_options, err);
  if (!source.ok()) return Fail(err, "status", source.status());
  auto progress = (*source)->GetProgress(sweep_id);
  if (!progress.ok()) return Fail(err, "status", progress.status());
  out << FormatStatus(progress->sweeps);
  if (progress->live) out << LiveLine(*progress);
  return 0;
}

namespace {

// From a database file, the ETA as a coordinator estimates it (common/eta.h), with the steps
// per second read off the episodes stored between polls at the running jobs' recent steps per
// episode; -1 while it cannot be estimated.
double EtaFromFile(Source& source, const SweepCounts& c, double episodes_per_second) {
  auto jobs = source.GetJobSteps(c.sweep_id);
  if (!jobs.ok() || jobs->empty() || episodes_per_second <= 0) return -1;
  double sum = 0;
  int n = 0;
  for (const JobSteps& j : *jobs) {
    if (j.seen >= kEtaMinSeen && std::isfinite(j.recent)) sum += j.recent, ++n;
  }
  if (n == 0) return -1;
  const int64_t planned = jobs->front().planned;
  for (int64_t i = 0; i < c.to_propose; ++i) jobs->push_back({planned, 0, 0, 0, NAN});
  const std::optional<double> left = RemainingSteps(*jobs, {});
  return left ? *left / (episodes_per_second * sum / n) : -1;
}

}  // namespace

int RunWatch(const SourceOptions& source_options, int64_t sweep_id, const std::atomic<bool>& stop,
             std::ostream& out, std::ostream& err) {
  auto source = Source::Open(source_options, err);
  if (!source.ok()) return Fail(err, "watch", source.status());
  std::unique_ptr<ProgressBar> bar;
  int64_t last_episodes = -1;
  auto last_time = Clock::now();
  double rate = 0;
  while (true) {
    auto progress = (*source)->GetProgress(sweep_id);
    if (!progress.ok()) return Fail(err, "watch", progress.status());
    if (progress->sweeps.empty()) return Fail(err, "watch", Status::NotFound("no such sweep"));
    SweepCounts c = progress->sweeps.front();
    // A coordinator knows its rate; from a database file it is measured between polls.
    const auto now = Clock::now();
    if (progress->live) {
      rate = progress->episodes_per_second;
    } else if (last_episodes >= 0) {
      const double dt = std::chrono::duration<double>(now - last_time).count();
      if (dt > 0) rate = static_cast<double>(c.episodes_stored - last_episodes) / dt;
    }
    last_episodes = c.episodes_stored;
    last_time = now;
    if (!progress->live) c.eta_seconds = EtaFromFile(**source, c, rate);
    if (!bar) bar = std::make_unique<ProgressBar>(c.episodes_total, "episodes");
    bar->SetTotal(c.episodes_total);
    const std::string line = ProgressLine(c, rate);
    if (bar->enabled()) {
      bar->Update(c.episodes_stored, SweepProgressFields(c, rate));
    } else {
      out << line << std::endl;
    }
    if (Finished(c) || stop.load()) {
      bar->Finish();
      out << "sweep " << c.sweep_id << ": " << line << "\n";
      return 0;
    }
    for (int i = 0; i < 10 && !stop.load(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
}

namespace {

// The options of `results` that need no sweep to check, and --where's pairs.
StatusOr<std::vector<std::pair<std::string, std::string>>> CheckResultsOptions(
    const ResultsOptions& options) {
  if (options.format != "table" && options.format != "csv" && options.format != "json") {
    return Status::InvalidArgument("--format: expected table, csv or json, got '" + options.format +
                                   "'");
  }
  std::vector<std::pair<std::string, std::string>> where;
  for (const std::string& w : options.where) {
    auto kv = SplitAssignment(w);
    if (!kv.ok()) return kv.status().WithContext("--where");
    where.push_back(*kv);
  }
  if (options.top < 0) return Status::InvalidArgument("--top: expected a count >= 0");
  if (options.history + options.importance + options.by_config + options.lineage + options.pareto >
      1) {
    return Status::InvalidArgument(
        "--history, --importance, --by-config, --pareto and --lineage: give one");
  }
  if (options.lineage && (!options.sort.empty() || !options.where.empty() || options.top > 0)) {
    return Status::InvalidArgument(
        "--lineage shows every member at every generation; --sort, --where and --top are for "
        "job rows");
  }
  if ((options.history || options.importance || options.by_config || options.pareto) &&
      !options.sort.empty()) {
    return Status::InvalidArgument(
        "--sort orders job rows; --by-config rows come best mean first, --history's in the "
        "order tried, --importance's most important first");
  }
  return where;
}

// What a score of sweep `sweep_id`'s jobs can be (client/query/score_bounds.h); unbounded when
// the sweep's algorithm cannot be read.
ScoreBounds BoundsOfSweep(Source& source, int64_t sweep_id, const std::vector<JobResult>& jobs,
                          const Objective& metric) {
  auto progress = source.GetProgress(sweep_id);
  if (!progress.ok() || progress->sweeps.empty()) return {};
  return ScoreBoundsOf(progress->sweeps.front().algorithm, jobs, metric);
}

// `--where seed=N`: the seed is a column, not a parameter (unless the sweep has a parameter so
// named): taken out of `where` and returned, checked.
StatusOr<std::optional<uint64_t>> TakeSeedFilter(
    std::vector<std::pair<std::string, std::string>>* where,
    const std::vector<std::string>& known) {
  std::optional<uint64_t> seed;
  if (std::find(known.begin(), known.end(), "seed") != known.end()) return seed;
  for (auto it = where->begin(); it != where->end();) {
    if (it->first != "seed") {
      ++it;
      continue;
    }
    auto parsed = ParseSeedOption(it->second);
    if (!parsed.ok()) return parsed.status().WithContext("--where seed=" + it->second);
    seed = *parsed;
    it = where->erase(it);
  }
  return seed;
}

// What `--where` (and its seed) could have matched among the sweep's `jobs`, for when it matches
// none: "no job of sweep 1 has gamma=0.95 (gamma is one of 0.9, 0.99)"; "" without a filter.
std::string NoMatchNote(const std::vector<JobResult>& jobs,
                        const std::vector<std::pair<std::string, std::string>>& where,
                        std::optional<uint64_t> seed, int64_t sweep_id) {
  if (jobs.empty() || (where.empty() && !seed)) return "";
  std::map<std::string, std::set<std::string>> values;
  std::set<uint64_t> seeds;
  for (const JobResult& j : jobs) {
    for (const auto& [k, v] : ParamFields(j.params_json)) values[k].insert(v);
    seeds.insert(j.seed);
  }
  std::vector<std::string> asked, known;
  for (const auto& [k, v] : where) {
    asked.push_back(k + "=" + v);
    known.push_back(fmt::format("{} is one of {}", k, fmt::join(values[k], ", ")));
  }
  if (seed) {
    asked.push_back("seed=" + std::to_string(*seed));
    known.push_back(fmt::format("seed is one of {}", fmt::join(seeds, ", ")));
  }
  return fmt::format("mcsweep results: no job of sweep {} has {} ({})\n", sweep_id,
                     fmt::join(asked, " and "), fmt::join(known, "; "));
}

// `results --lineage` of the sweep, from a database or a coordinator.
StatusOr<std::string> LineageText(Source& source, int64_t sweep_id, const std::string& format) {
  auto steps = source.GetLineage(sweep_id);
  if (!steps.ok()) return steps.status();
  if (steps->empty()) {
    return Status::NotFound(fmt::format(
        "sweep {} has no lineage: it is not population-based training (method: pbt), or no "
        "generation was decided yet",
        sweep_id));
  }
  return FormatLineage(*steps, format);
}

// --pareto, --history, --importance or --by-config of `ranked`, the rows `shown` their columns.
StatusOr<std::string> RankedView(Source& source, const ResultsOptions& options,
                                 const Ranked& ranked, const std::vector<std::string>& shown) {
  const Objective& metric = ranked.objective;
  const std::vector<JobResult>& results = ranked.jobs;
  if (options.pareto) {
    if (ranked.objectives.size() < 2) {
      return Status::InvalidArgument(
          fmt::format("--pareto: sweep {} has one objective ({}); --by-config ranks it",
                      options.sweep_id, metric.Column()));
    }
    return FormatPareto(results, options.format, shown, ranked.objectives, options.top);
  }
  if (options.history) return FormatHistory(results, options.format, metric);
  if (options.importance) return FormatImportance(results, options.format, metric);
  return FormatByConfig(results, options.format, shown, metric, options.top,
                        BoundsOfSweep(source, options.sweep_id, results, metric));
}

}  // namespace

int RunResults(const ResultsOptions& given, std::ostream& out, std::ostream& err) {
  ResultsOptions options = given;
  auto checked = CheckResultsOptions(options);
  if (!checked.ok()) return Fail(err, "results", checked.status());
  std::vector<std::pair<std::string, std::string>> where = *checked;
  auto source = Source::Open(options.source, err);
  if (!source.ok()) return Fail(err, "results", source.status());
  auto sweep = SweepOrLatest(**source, options.sweep_id, err);
  if (!sweep.ok()) return Fail(err, "results", sweep.status());
  options.sweep_id = *sweep;
  if (options.lineage) {
    auto text = LineageText(**source, options.sweep_id, options.format);
    if (!text.ok()) return Fail(err, "results", text.status());
    out << *text;
    return 0;
  }
  // Every job of the sweep, for the parameters it has and sweeps (the rows printed may all
  // share a value: they still show it); then the rows --where keeps.
  auto all = (*source)->GetResults(options.sweep_id);
  if (!all.ok()) return Fail(err, "results", all.status());
  std::vector<std::string> known;
  for (size_t i = 0; i < all->size(); ++i) {
    if (i > 0 && (*all)[i].params_json == (*all)[i - 1].params_json) continue;  // its seeds
    for (const auto& [k, v] : ParamFields((*all)[i].params_json)) {
      if (std::find(known.begin(), known.end(), k) == known.end()) known.push_back(k);
    }
  }
  std::vector<std::string> shown = SweptParameters(*all);
  const auto show = [&shown](const std::string& k) {
    if (std::find(shown.begin(), shown.end(), k) == shown.end()) shown.push_back(k);
  };
  auto seed = TakeSeedFilter(&where, known);
  if (!seed.ok()) return Fail(err, "results", seed.status());
  for (const auto& [k, v] : where) {
    if (std::find(known.begin(), known.end(), k) != known.end() || all->empty()) {
      show(k);
      continue;
    }
    const std::optional<std::string> near = Nearest(k, known);
    return Fail(err, "results",
                Status::InvalidArgument(fmt::format(
                    "--where {}={}: sweep {} has no parameter '{}'{}; its parameters are {}", k, v,
                    options.sweep_id, k, near ? " (did you mean " + *near + "?)" : "",
                    fmt::join(known, ", "))));
  }
  const std::string sort_key = options.sort.substr(0, options.sort.rfind(':'));
  if (std::find(known.begin(), known.end(), sort_key) != known.end()) show(sort_key);
  // What the filters could have matched, said when they match nothing.
  const std::string none_matched = NoMatchNote(*all, where, *seed, options.sweep_id);
  auto ranked = RankedResults(
      **source, options.sweep_id, options.metric, where,
      where.empty() ? std::optional<std::vector<JobResult>>(*std::move(all)) : std::nullopt);
  if (!ranked.ok()) return Fail(err, "results", ranked.status());
  std::vector<JobResult>* results = &ranked->jobs;
  if (*seed) {
    std::erase_if(*results, [&](const JobResult& j) { return j.seed != **seed; });
  }
  if (results->empty() && !none_matched.empty()) err << none_matched;
  const Objective& metric = ranked->objective;
  if (options.pareto || options.history || options.importance || options.by_config) {
    auto text = RankedView(**source, options, *ranked, shown);
    if (!text.ok()) return Fail(err, "results", text.status());
    out << *text;
    return 0;
  }
  if (!options.sort.empty()) {
    const Status s = SortResults(options.sort, metric, &*results);
    if (!s.ok()) return Fail(err, "results", s);
  }
  if (options.top > 0 && static_cast<int64_t>(results->size()) > options.top) {
    results->resize(static_cast<size_t>(options.top));
  }
  out << FormatResults(*results, options.format, shown, metric);
  return 0;
}

int RunExport(const ExportOptions& options, std::ostream& out, std::ostream& err) {
  if (options.format != "csv" && options.format != "json") {
    return Fail(
        err, "export",
        Status::InvalidArgument("--format: expected csv or json, got '" + options.format + "'"));
  }
  auto source = Source::Open(options.source, err);
  if (!source.ok()) return Fail(err, "export", source.status());
  auto jobs = (*source)->GetResults(options.sweep_id);
  if (!jobs.ok()) return Fail(err, "export", jobs.status());
  std::ofstream file;
  std::ostream* sink = &out;
  if (!options.out.empty()) {
    const Status target = CheckOutPath(options.out, "--out");
    if (!target.ok()) return Fail(err, "export", target);
    file.open(options.out, std::ios::trunc);
    if (!file) return Fail(err, "export", Status::IoError("cannot write " + options.out));
    sink = &file;
  }
  // A program's metrics as columns: the names the first job with episodes reports.
  std::vector<std::string> metrics;
  std::optional<std::vector<EpisodeResult>> first_rows;
  for (const JobResult& job : *jobs) {
    if (job.episodes == 0) continue;
    auto rows = (*source)->GetEpisodes(job.job_id);
    if (!rows.ok()) return Fail(err, "export", rows.status());
    std::set<std::string> names;
    for (const EpisodeResult& row : *rows) {
      for (const auto& [name, value] : row.metrics) names.insert(name);
    }
    metrics.assign(names.begin(), names.end());
    first_rows = std::move(rows).value();
    break;
  }
  EpisodeExporter exporter(*sink, options.format, *jobs, metrics);
  for (const JobResult& job : *jobs) {
    auto rows = first_rows && job.episodes > 0
                    ? StatusOr<std::vector<EpisodeResult>>(*std::exchange(first_rows, std::nullopt))
                    : (*source)->GetEpisodes(job.job_id);
    if (!rows.ok()) return Fail(err, "export", rows.status());
    for (const EpisodeResult& row : *rows) exporter.Row(job.job_id, row);
  }
  exporter.Finish();
  sink->flush();
  if (!*sink) return Fail(err, "export", Status::IoError("writing the export failed"));
  return 0;
}

int RunCancel(const SourceOptions& options, int64_t sweep_id, std::ostream& out,
              std::ostream& err) {
  SourceOptions source_options = options;
  auto coordinator = EndpointOrPrivate(options.coordinator);
  if (!coordinator.ok()) return Fail(err, "cancel", coordinator.status());
  source_options.coordinator = *coordinator;
  auto source = Source::Open(source_options, err);
  if (!source.ok()) return Fail(err, "cancel", source.status());
  wire::Envelope req;
  req.mutable_cancel()->set_sweep_id(sweep_id);
  auto reply = (*source)->Ask(req);
  if (!reply.ok()) return Fail(err, "cancel", reply.status());
  out << "sweep " << sweep_id << ": " << Plural(reply->cancel_reply().cancelled(), "queued job")
      << " cancelled, " << Plural(reply->cancel_reply().stopping(), "running job")
      << " told to stop (submit its file again to resume it)\n";
  return 0;
}

}  // namespace mcsweep
