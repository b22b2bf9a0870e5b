#include "client/query/source.h"

#include <fmt/format.h>

#include <filesystem>

#include "client/command_util.h"
#include "common/text.h"
#include "common/wire_records.h"

namespace mcsweep {

// Results' pages asked of a coordinator at most: 10,000,000 jobs (the largest sweep) in pages
// of 20,000 positions.
constexpr int64_t kMaxResultsPages = 500;

StatusOr<std::unique_ptr<Source>> Source::Open(SourceOptions options, std::ostream& err) {
  if (!options.coordinator.empty() && !options.db.empty()) {
    return Status::InvalidArgument("give one of --coordinator ENDPOINT or --db FILE, not both");
  }
  if (options.coordinator.empty() && options.db.empty()) {
    // Neither said: ./mcsweep.db where `run` writes, else the coordinator `submit` finds.
    std::error_code ec;
    if (std::filesystem::is_regular_file(kDefaultDatabase, ec)) {
      options.db = kDefaultDatabase;
    } else if (auto endpoint = ListeningPrivateCoordinator()) {
      options.coordinator = *endpoint;
      err << "reading your coordinator at " << *endpoint << " (no ./" << kDefaultDatabase
          << " here)\n";
    } else {
      return Status::InvalidArgument(std::string("no ./") + kDefaultDatabase +
                                     " here (where mcsweep run writes) and no coordinator of "
                                     "yours running on this machine: give --db FILE, or "
                                     "--coordinator ENDPOINT");
    }
  }
  std::unique_ptr<Source> source(new Source(options));
  auto security = LoadClientSecurity(options.keys);
  if (!security.ok()) return security.status();
  source->security_ = *security;
  if (!options.db.empty()) {
    auto store = ResultsReader::Open(options.db);
    if (!store.ok()) return Status::InvalidArgument(store.status().message());
    source->store_ = std::move(store).value();
  }
  return source;
}

StatusOr<Source::Progress> Source::GetProgress(int64_t sweep_id) {
  Progress out;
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
  out.invalid_claims = r.invalid_claims();
  out.missed_assignments = r.missed_assignments();
  out.stalled_jobs = r.stalled_jobs();
  for (const wire::WorkerNote& n : r.worker_notes()) {
    std::string note = n.worker() + ":";
    if (n.missed_assignments() > 0) {
      note += " " + Plural(n.missed_assignments(), "assignment") + " never listed";
    }
    if (n.busy_elsewhere() > 0) {
      note += std::string(n.missed_assignments() > 0 ? "," : "") + " " +
              Plural(n.busy_elsewhere(), "slot") + " busy with jobs not ours";
    }
    out.worker_notes.push_back(std::move(note));
  }
  for (const wire::RunningJobRow& row : r.running_jobs()) {
    const wire::JobResources& h = row.resources();
    const std::string where = HeldText({h.cpu_ids().begin(), h.cpu_ids().end()},
                                       {h.gpu_ids().begin(), h.gpu_ids().end()});
    out.running_jobs.push_back(fmt::format("job {} (sweep {}) on {}: {}", row.job_id(),
                                           row.sweep_id(), Utf8Head(row.worker(), 100), where));
  }
  out.running_jobs_left = r.running_jobs_left();
  out.episodes_per_second = r.episodes_per_second();
  return out;
}

StatusOr<std::optional<std::string>> Source::GetSweepFile(int64_t sweep_id) {
  if (remote()) return std::optional<std::string>();
  auto sweep = store_->GetSweep(sweep_id);
  if (!sweep.ok()) return sweep.status();
  return std::optional<std::string>(std::move(sweep->spec_text));
}

StatusOr<std::vector<LineageStep>> Source::GetLineage(int64_t sweep_id) {
  if (store_) return store_->Lineage(sweep_id);
  std::vector<LineageStep> out;
  int64_t from = 0;
  while (from >= 0) {
    wire::Envelope req;
    req.mutable_lineage_query()->set_sweep_id(sweep_id);
    req.mutable_lineage_query()->set_offset(from);
    auto reply = Ask(req);
    if (!reply.ok()) return reply.status();
    const wire::LineageReply& r = reply->lineage_reply();
    for (const wire::LineageRow& row : r.steps()) out.push_back(FromWire(sweep_id, row));
    // A page must move forward; anything else from a peer would loop forever.
    if (r.next_offset() >= 0 && r.next_offset() <= from) {
      return Status::Internal("the coordinator sent a page of lineage that does not advance");
    }
    from = r.next_offset();
  }
  return out;
}

StatusOr<std::optional<StoredModel>> Source::GetModel(int64_t job_id) {
  if (remote()) return std::optional<StoredModel>();
  return store_->Model(job_id);
}

StatusOr<std::vector<JobResult>> Source::GetResults(
    int64_t sweep_id, const std::vector<std::pair<std::string, std::string>>& where,
    const std::optional<Objective>& ranked_by) {
  if (store_) return store_->Results(sweep_id, where, ranked_by);
  wire::Envelope req;
  req.mutable_results_query()->set_sweep_id(sweep_id);
  if (ranked_by) ToWire(*ranked_by, req.mutable_results_query()->mutable_ranked_by());
  for (const auto& [k, v] : where) {
    wire::ParamFilter* f = req.mutable_results_query()->add_where();
    f->set_key(k);
    f->set_value(v);
  }
  // Page by page (a coordinator sends at most 20,000 positions a reply; one from before pages
  // sends all with next_index 0), each position after the last one's.
  std::vector<JobResult> out;
  StatusOr<wire::Envelope> reply = Status::Internal("no reply");
  for (int64_t page = 0; page < kMaxResultsPages; ++page) {
    reply = Ask(req);
    if (!reply.ok()) return reply.status();
    const wire::ResultsReply& r = reply->results_reply();
    for (const wire::JobRow& row : r.jobs()) {
      JobResult job = FromWire(row);
      job.params_json = ParamsAfter(out, row.params_json());
      out.push_back(std::move(job));
    }
    if (r.next_index() <= req.results_query().from_index()) break;
    req.mutable_results_query()->set_from_index(r.next_index());
  }
  std::vector<Objective> objectives;
  for (const wire::Objective& o : reply->results_reply().objectives()) {
    std::optional<Objective> known = FromWire(o);
    if (!known)
      return Status::Internal("the coordinator sent an objective this mcsweep does not know");
    objectives.push_back(std::move(*known));
  }
  if (objectives.empty()) objectives.emplace_back();  // a coordinator from before objectives
  objectives_[sweep_id] = std::move(objectives);
  return out;
}

StatusOr<std::vector<Objective>> Source::GetObjectives(int64_t sweep_id) {
  if (store_) return store_->Objectives(sweep_id);
  if (objectives_.count(sweep_id) == 0) {
    auto results = GetResults(sweep_id);
    if (!results.ok()) return results.status();
  }
  return objectives_.at(sweep_id);
}

StatusOr<std::vector<EpisodeResult>> Source::GetEpisodes(int64_t job_id) {
  if (store_) return store_->Episodes(job_id);
  std::vector<EpisodeResult> out;
  int64_t from = 0;
  while (from >= 0) {
    wire::Envelope req;
    req.mutable_episodes_query()->set_job_id(job_id);
    req.mutable_episodes_query()->set_from_episode(from);
    auto reply = Ask(req);
    if (!reply.ok()) return reply.status();
    for (const wire::Episode& e : reply->episodes_reply().episodes()) out.push_back(FromWire(e));
    const int64_t next = reply->episodes_reply().next_episode();
    // A page must move forward; anything else from a peer would loop forever.
    if (next >= 0 && next <= from)
      return Status::Internal("the coordinator sent a page that does not advance");
    from = next;
  }
  return out;
}

StatusOr<std::vector<JobSteps>> Source::GetJobSteps(int64_t sweep_id) {
  if (store_) return store_->UnfinishedJobSteps(sweep_id);
  return std::vector<JobSteps>{};
}

StatusOr<wire::Envelope> Source::Ask(wire::Envelope request) {
  auto reply =
      Request(ctx_, options_.coordinator, std::move(request), options_.timeout_ms, security_);
  if (!reply.ok()) return reply.status();
  if (reply->has_error()) return FromWireError(reply->error());
  return reply;
}

StatusOr<int64_t> SweepOrLatest(Source& source, int64_t given, std::ostream& err) {
  if (given != 0) return given;
  auto progress = source.GetProgress(0);
  if (!progress.ok()) return progress.status();
  int64_t latest = 0;
  for (const SweepCounts& c : progress->sweeps) latest = std::max(latest, c.sweep_id);
  if (latest == 0) return Status::InvalidArgument("no sweep yet: submit or run one first");
  err << "sweep " << latest << " (the latest; give a sweep id for another)\n";
  return latest;
}

}  // namespace mcsweep
