// The HTML report of a sweep: one self-contained file (inline SVG and CSS, no network) with the
// paper-style learning curves (each run faint, the mean over seeds of the moving average bold,
// its 95% confidence band shaded), an optional zoom, steps per episode where the trainer has
// them, a summary table best first (common/score.h), a sensitivity plot per swept parameter and,
// for a search, its history and the parameters' importance. Pure: a function of its data.
#ifndef MCSWEEP_CLIENT_REPORT_REPORT_H_
#define MCSWEEP_CLIENT_REPORT_REPORT_H_

#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/records.h"
#include "common/status.h"

namespace mcsweep {

struct ReportOptions {
  int window = 100;        // moving-average window, and the goals' tail
  int64_t zoom_from = -1;  // >= 0: a second plot of the moving averages from this episode on
  int max_curves = 10;     // configurations drawn per plot, the best (common/score.h)
  // The parameter whose values get a set of curves each; "none": one set; "" (the default): the
  // first of two or more swept parameters when it takes at most 10 values and the sweep is a
  // full grid of them (a search's configurations go in one plot).
  std::string facet_by;
};

// What the summary table and the sensitivity plots need of one run, so that a big sweep's report
// holds the episodes of the runs it draws only.
struct RunSummary {
  int64_t episodes = 0;
  int64_t tail = 0;         // its last `window` episodes: how many that is
  int64_t tail_goals = 0;   // how many of them reached the goal
  double first_goal = NAN;  // the first episode that reached the goal
  double last_eval = NAN;   // the last greedy evaluation
  double seconds = 0;       // wall time of all episodes
};
RunSummary SummariseRun(const std::vector<EpisodeResult>& run, int window);

// What a report is made of, read from a database or a coordinator.
struct ReportData {
  SweepCounts sweep;
  std::vector<Objective> objectives = {Objective()};  // the sweep's, in order: what ranks it
  std::vector<JobResult> jobs;                        // each with its scores, one per objective
  // By job id. A job's summary is computed from its episodes where it is missing here; episodes
  // are needed only for the jobs JobsToDraw names (more do no harm).
  std::map<int64_t, RunSummary> summaries;
  std::map<int64_t, std::vector<EpisodeResult>> episodes;  // in episode order
  // Also plot steps per episode (the trainer declares it: TrainerInfo::plots_steps).
  bool steps_curves = false;
  // The swept parameters drawn on a log axis (LogScaleParameters of the sweep's file); without
  // the file (a report from a coordinator), those whose values span decades (ValuesSpanDecades).
  std::optional<std::vector<std::string>> log_params;
  // Whether the sweep is a search (random or TPE: its configurations have an order tried, drawn
  // as its history); without the file, whether its configurations are not a full grid.
  std::optional<bool> search;
  // The total rewards an episode can have (its environment's rules and step limit): confidence
  // bands and intervals are cut to them.
  double reward_min = -INFINITY, reward_max = INFINITY;
  // A population-based training sweep's lineage (from a database): its own section. Empty:
  // none.
  std::vector<LineageStep> lineage;
  // The best configuration's agent, where its model is stored: the agent view's script
  // (client/agent_view/agent_view.js) and its data (one episode, the policy and value maps), and
  // which job it is. Empty: no such section.
  std::string agent_view_js, agent_view_data, agent_caption;
};

// A job's stored episodes, in order, from wherever the report reads them.
using EpisodeReader = std::function<StatusOr<std::vector<EpisodeResult>>(int64_t job_id)>;

// Fills `data`'s summaries for every job in `data->jobs` and its episodes for the jobs the
// curves draw (JobsToDraw), reading each job once through `read` and keeping the episodes read
// in that pass while they total at most `keep_rows`; the drawn jobs not kept are read again.
// So a sweep that small is read once, and a bigger one holds no more than `keep_rows` episodes
// and the drawn runs'. Returns the first error of `read`.
Status LoadRuns(const EpisodeReader& read, const ReportOptions& options, size_t keep_rows,
                ReportData* data);

// The jobs whose episodes the learning curves draw: those of the best `max_curves`
// configurations of each plot, by the final scores of `data`'s summaries (or episodes).
std::vector<int64_t> JobsToDraw(const ReportData& data, const ReportOptions& options);

// The report's HTML.
std::string BuildReport(const ReportData& data, const ReportOptions& options);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_REPORT_REPORT_H_
