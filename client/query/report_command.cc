// `mcsweep report`: reads a sweep from a coordinator or a database and writes its HTML report.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <optional>
#include <ostream>

#include "client/agent_view/agent_view.h"
#include "client/command_util.h"
#include "client/query/commands.h"
#include "client/query/score_bounds.h"
#include "client/query/source.h"
#include "client/report/report.h"
#include "common/algorithms/registry.h"
#include "common/params.h"
#include "common/score.h"
#include "common/sweep_spec.h"
#include "common/text.h"

namespace mcsweep {
namespace {

Status CheckOptions(const ReportCommandOptions& options) {
  MCSWEEP_RETURN_IF_ERROR(CheckOutPath(options.out, "--out"));
  if (options.window < 1) return Status::InvalidArgument("--window: expected an integer >= 1");
  if (options.max_curves < 1) {
    return Status::InvalidArgument("--max-curves: expected an integer >= 1");
  }
  return Status::Ok();
}

// --facet-by names a swept parameter, or none; checked before any episode is read.
Status CheckFacet(const std::string& facet_by, const std::vector<JobResult>& jobs) {
  if (facet_by.empty() || facet_by == "none") return Status::Ok();
  const std::vector<std::string> swept = SweptParameters(jobs);
  if (std::find(swept.begin(), swept.end(), facet_by) != swept.end()) return Status::Ok();
  std::string names;
  for (const std::string& k : swept) names += (names.empty() ? "" : ", ") + k;
  return Status::InvalidArgument("--facet-by " + facet_by +
                                 ": expected none or a swept parameter (" +
                                 (names.empty() ? "this sweep sweeps none" : names) + ")");
}

// Written beside the target and renamed over it, so a failed write leaves no half report.
Status WriteAtomically(const std::string& path, const std::string& text) {
  const std::string partial = path + ".partial";
  {
    std::ofstream file(partial, std::ios::trunc);
    file << text;
    file.flush();
    if (!file) {
      std::remove(partial.c_str());
      return Status::IoError("cannot write " + path);
    }
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    return Status::IoError("cannot write " + path);
  }
  return Status::Ok();
}

// The best configuration's best stored agent (common/score.h's ranking), driving from seed 0's
// start, for the report's last section; nothing when the source keeps no model of it.
Status AddBestAgent(Source& source, ReportData* data) {
  const Objective& metric = data->objectives.front();
  const std::vector<ConfigScore> configs = ScoreConfigurations(data->jobs, metric);
  const std::vector<size_t> order = BestFirst(configs);
  if (order.empty()) return Status::Ok();
  const ConfigScore& best = configs[order.front()];
  const JobResult* chosen = nullptr;
  std::optional<StoredModel> stored;
  for (const JobResult& j : data->jobs) {
    if (std::find(best.jobs.begin(), best.jobs.end(), j.job_id) == best.jobs.end()) continue;
    if (chosen != nullptr && !metric.Better(JobScore(j), JobScore(*chosen))) continue;
    auto model = source.GetModel(j.job_id);
    if (!model.ok()) return model.status();
    if (!model->has_value()) continue;
    chosen = &j;
    stored = std::move(*model);
  }
  if (chosen == nullptr) return Status::Ok();
  auto model = LoadModel(stored->data);
  // Another version's, or not the sweep's trainer's: the report goes without it.
  if (!model.ok() || (*model)->algorithm() != data->sweep.algorithm) return Status::Ok();
  AgentModel& agent = **model;
  const std::vector<AgentStep> steps =
      PlayEpisode(agent, StartOf(agent, 0, 0), GymTimeLimit(agent));
  data->agent_caption = "Job " + std::to_string(chosen->job_id) + " (seed " +
                        std::to_string(chosen->seed) +
                        "), the best of the best configuration's seeds, driving from seed 0's "
                        "start state; beside it, the action it takes and the value it sees over "
                        "positions and velocities (mcsweep play " +
                        std::to_string(chosen->job_id) + " --format html gives the same page).";
  data->agent_view_js = std::string(AgentViewJs());
  data->agent_view_data = AgentViewData(agent, "job " + std::to_string(chosen->job_id), steps);
  return Status::Ok();
}

StatusOr<ReportData> ReadSweep(Source& source, const ReportCommandOptions& options,
                               const ReportOptions& ro) {
  ReportData data;
  auto progress = source.GetProgress(options.sweep_id);
  if (!progress.ok()) return progress.status();
  if (progress->sweeps.empty()) return Status::NotFound("no such sweep");
  data.sweep = progress->sweeps.front();
  auto jobs = source.GetResults(options.sweep_id);
  if (!jobs.ok()) return jobs.status();
  data.jobs = std::move(jobs).value();
  auto objectives = source.GetObjectives(options.sweep_id);
  if (!objectives.ok()) return objectives.status();
  data.objectives = std::move(objectives).value();
  if (auto spec = FindAlgorithm(data.sweep.algorithm); spec.ok()) {
    data.steps_curves = (*spec)->plots_steps;
  }
  const ScoreBounds rewards = ScoreBoundsOf(data.sweep.algorithm, data.jobs, Objective());
  data.reward_min = rewards.low;
  data.reward_max = rewards.high;
  // The log axes from the sweep's file where there is one that still parses.
  auto file = source.GetSweepFile(options.sweep_id);
  if (!file.ok()) return file.status();
  if (*file) {
    if (auto spec = ParseSweepSpec(**file, data.sweep.name, RegisteredAlgorithms()); spec.ok()) {
      data.log_params = LogScaleParameters(*spec);
      // A PBT member's configuration is where it ended, not one tried: no history of them.
      data.search = spec->sampled() && !spec->pbt;
    }
  }
  auto lineage = source.GetLineage(options.sweep_id);
  if (!lineage.ok()) return lineage.status();
  data.lineage = std::move(lineage).value();
  MCSWEEP_RETURN_IF_ERROR(CheckFacet(options.facet_by, data.jobs));
  MCSWEEP_RETURN_IF_ERROR(
      LoadRuns([&](int64_t job) { return source.GetEpisodes(job); }, ro, options.keep_rows, &data));
  MCSWEEP_RETURN_IF_ERROR(AddBestAgent(source, &data));
  return data;
}

}  // namespace

int RunReport(const ReportCommandOptions& options, std::ostream& out, std::ostream& err) {
  const Status checked = CheckOptions(options);
  if (!checked.ok()) return Fail(err, "report", checked);
  auto source = Source::Open(options.source, err);
  if (!source.ok()) return Fail(err, "report", source.status());
  ReportOptions ro;
  ro.window = options.window;
  ro.zoom_from = options.zoom_from;
  ro.max_curves = options.max_curves;
  ro.facet_by = options.facet_by;
  auto data = ReadSweep(**source, options, ro);
  if (!data.ok()) return Fail(err, "report", data.status());
  const Status written = WriteAtomically(options.out, BuildReport(*data, ro));
  if (!written.ok()) return Fail(err, "report", written);
  out << options.out << "\n";
  return 0;
}

}  // namespace mcsweep
