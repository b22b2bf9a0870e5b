// What a report reads of each run: its summary, and the episodes of the runs it draws.
#include <algorithm>
#include <cmath>

#include "client/report/layout.h"
#include "client/report/report.h"

namespace mcsweep {

using report_page::Config;
using report_page::Layout;

RunSummary SummariseRun(const std::vector<EpisodeResult>& run, int window) {
  RunSummary r;
  r.episodes = static_cast<int64_t>(run.size());
  for (const EpisodeResult& e : run) {
    if (e.reached_goal && std::isnan(r.first_goal)) r.first_goal = static_cast<double>(e.episode);
    if (!std::isnan(e.eval_reward)) r.last_eval = e.eval_reward;
    r.seconds += e.seconds;
  }
  const size_t from = run.size() > static_cast<size_t>(window) ? run.size() - window : 0;
  for (size_t i = from; i < run.size(); ++i) r.tail_goals += run[i].reached_goal ? 1 : 0;
  r.tail = static_cast<int64_t>(run.size() - from);
  return r;
}

std::vector<int64_t> JobsToDraw(const ReportData& data, const ReportOptions& options) {
  const Layout layout(data, options);
  std::vector<int64_t> ids;
  for (const Layout::Facet& f : layout.facets) {
    for (const Config* c : f.drawn) {
      for (const JobResult* j : c->jobs) ids.push_back(j->job_id);
    }
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

Status LoadRuns(const EpisodeReader& read, const ReportOptions& options, size_t keep_rows,
                ReportData* data) {
  size_t kept = 0;
  for (const JobResult& job : data->jobs) {
    auto rows = read(job.job_id);
    if (!rows.ok()) return rows.status();
    data->summaries[job.job_id] = SummariseRun(*rows, options.window);
    if (kept + rows->size() <= keep_rows) {
      kept += rows->size();
      data->episodes[job.job_id] = std::move(rows).value();
    }
  }
  const std::vector<int64_t> drawn = JobsToDraw(*data, options);
  for (auto it = data->episodes.begin(); it != data->episodes.end();) {
    it = std::binary_search(drawn.begin(), drawn.end(), it->first) ? std::next(it)
                                                                   : data->episodes.erase(it);
  }
  for (const int64_t job : drawn) {
    if (data->episodes.count(job) > 0) continue;
    auto rows = read(job);
    if (!rows.ok()) return rows.status();
    data->episodes[job] = std::move(rows).value();
  }
  return Status::Ok();
}

}  // namespace mcsweep
