#include "client/query/results_format.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "client/output_cells.h"
#include "common/params.h"
#include "common/text.h"

namespace mcsweep {
namespace {

// The metrics a program's jobs report, by name, for a column each ("final_NAME").
std::vector<std::string> MetricNames(const std::vector<JobResult>& jobs) {
  std::vector<std::string> names;
  for (const JobResult& j : jobs) {
    for (const auto& [name, value] : j.final_metrics) {
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

double FinalMetric(const JobResult& j, const std::string& name) {
  for (const auto& [n, v] : j.final_metrics) {
    if (n == name) return v;
  }
  return NAN;
}

// Whether the objective's value is a column of its own: not final_ma100, eval or final_NAME,
// which every table shows anyway.
bool ScoreColumn(const Objective& o) {
  return !(o.kind == Objective::Kind::kEval ||
           (o.window == 100 &&
            (o.kind == Objective::Kind::kReward || o.kind == Objective::Kind::kMetric)));
}

double ScoreOf(const JobResult& j) { return j.scores.empty() ? NAN : j.scores[0]; }

// A column of scores, printed by their size (common/text.h).
std::vector<std::string> ScoreCells(const std::vector<JobResult>& jobs,
                                    double (*value)(const JobResult&)) {
  std::vector<double> values;
  for (const JobResult& j : jobs) values.push_back(value(j));
  return FormatScores(values);
}

std::string ResultsJson(const std::vector<JobResult>& jobs, const Objective& objective) {
  std::string out = "[";
  for (size_t i = 0; i < jobs.size(); ++i) {
    const JobResult& j = jobs[i];
    OrderedJson row;
    row["job_id"] = j.job_id;
    row["params"] = ParamsJson(j.params_json);
    row["seed"] = j.seed;
    row["status"] = std::string(JobStatusName(j.status));
    row["episodes_stored"] = j.episodes;
    row["final_moving_average"] = j.final_moving_average;  // NaN writes as null
    row["best_reward"] = j.best_reward;
    row["last_eval"] = j.last_eval;  // null without an evaluation
    row["seconds"] = j.seconds;
    row["attempts"] = j.attempts;
    row["error"] = j.error;
    if (!j.devices.empty()) {  // where its worker pinned it or gave it GPUs
      row["worker"] = j.worker;
      row["devices"] = j.devices;
    }
    if (!j.final_metrics.empty()) {
      OrderedJson metrics = OrderedJson::object();
      for (const auto& [name, value] : j.final_metrics) metrics[name] = value;
      row["final_metrics"] = std::move(metrics);
    }
    if (ScoreColumn(objective)) row[objective.Column()] = ScoreOf(j);
    out += (i ? ",\n " : "\n ") + row.dump();
  }
  return out + (jobs.empty() ? "]\n" : "\n]\n");
}

// Whether some job of `jobs` ran pinned or on GPUs: then its worker and devices get columns.
bool AnyDevices(const std::vector<JobResult>& jobs) {
  return std::any_of(jobs.begin(), jobs.end(),
                     [](const JobResult& j) { return !j.devices.empty(); });
}

std::string ResultsCsv(const std::vector<JobResult>& jobs, const Objective& objective) {
  std::vector<std::string> keys = ParameterNames(jobs);
  const bool devices = AnyDevices(jobs);
  std::string out = fmt::format(
      "job_id{}{},seed,status,episodes_stored,final_moving_average,best_reward,last_eval,seconds,"
      "attempts,error",
      keys.empty() ? "" : ",", fmt::join(keys, ","));
  const std::vector<std::string> metrics = MetricNames(jobs);
  for (const std::string& m : metrics) out += ",final_" + m;
  if (ScoreColumn(objective)) out += "," + objective.Column();
  if (devices) out += ",worker,devices";
  out += "\n";
  for (const JobResult& j : jobs) {
    std::map<std::string, std::string> fields = ParamMap(j.params_json);
    out += std::to_string(j.job_id);
    for (const std::string& k : keys) out += "," + CsvField(fields[k]);
    out +=
        fmt::format(",{},{},{},{},{},{},{},{},{}", j.seed, JobStatusName(j.status), j.episodes,
                    Optional(j.final_moving_average), Optional(j.best_reward),
                    Optional(j.last_eval), FormatDouble(j.seconds), j.attempts, CsvField(j.error));
    for (const std::string& m : metrics) out += "," + Optional(FinalMetric(j, m));
    if (ScoreColumn(objective)) out += "," + Optional(ScoreOf(j));
    if (devices) out += "," + CsvField(j.worker) + "," + CsvField(j.devices);
    out += "\n";
  }
  return out;
}

std::string ResultsTable(const std::vector<JobResult>& jobs, const std::vector<std::string>& swept,
                         const Objective& objective) {
  // The last evaluation's column only for a sweep that evaluates.
  const bool evaluated = std::any_of(jobs.begin(), jobs.end(),
                                     [](const JobResult& j) { return std::isfinite(j.last_eval); });
  std::vector<std::string> header = {"job"};
  header.insert(header.end(), swept.begin(), swept.end());
  for (const char* h : {"seed", "status", "episodes", "final_ma100", "best"}) header.push_back(h);
  if (evaluated) header.push_back("eval");
  const std::vector<std::string> metrics = MetricNames(jobs);
  for (const std::string& m : metrics) header.push_back("final_" + m);
  if (ScoreColumn(objective)) header.push_back(objective.Column());
  header.push_back("seconds");
  const bool devices = AnyDevices(jobs);
  if (devices) {
    header.push_back("worker");
    header.push_back("devices");
  }
  const std::vector<std::string> finals =
      ScoreCells(jobs, [](const JobResult& j) { return j.final_moving_average; });
  const std::vector<std::string> evals =
      ScoreCells(jobs, [](const JobResult& j) { return j.last_eval; });
  const std::vector<std::string> scores = ScoreCells(jobs, ScoreOf);
  std::vector<std::vector<std::string>> metric_cells;
  for (const std::string& m : metrics) {
    std::vector<double> values;
    for (const JobResult& j : jobs) values.push_back(FinalMetric(j, m));
    metric_cells.push_back(FormatScores(values));
  }
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < jobs.size(); ++i) {
    const JobResult& j = jobs[i];
    std::map<std::string, std::string> fields = ParamMap(j.params_json);
    std::vector<std::string> row = {std::to_string(j.job_id)};
    for (const std::string& k : swept) row.push_back(ParamCell(fields, k));
    row.push_back(std::to_string(j.seed));
    row.push_back(std::string(JobStatusName(j.status)));
    row.push_back(std::to_string(j.episodes));
    row.push_back(finals[i]);
    row.push_back(Num(j.best_reward, 1));  // an episode's reward: whole steps in Mountain Car
    if (evaluated) row.push_back(evals[i]);
    for (const std::vector<std::string>& cells : metric_cells) row.push_back(cells[i]);
    if (ScoreColumn(objective)) row.push_back(scores[i]);
    row.push_back(Num(j.seconds, 2));
    if (devices) {
      row.push_back(j.worker.empty() ? "-" : j.worker);
      row.push_back(j.devices.empty() ? "-" : j.devices);
    }
    rows.push_back(std::move(row));
  }
  return Table(header, rows);
}

}  // namespace

std::string FormatResults(const std::vector<JobResult>& jobs, const std::string& format,
                          const std::vector<std::string>& shown, const Objective& objective) {
  if (format == "json") return ResultsJson(jobs, objective);
  if (format == "csv") return ResultsCsv(jobs, objective);
  return ResultsTable(jobs, shown, objective);
}

std::string FormatResults(const std::vector<JobResult>& jobs, const std::string& format,
                          const Objective& objective) {
  return FormatResults(jobs, format, SweptParameters(jobs), objective);
}

std::string FormatStatus(const std::vector<SweepCounts>& sweeps) {
  // The share of the planned episodes stored, a failed job's counted whole: a sweep whose jobs
  // failed is not shown as done.
  const auto pct_of = [](const SweepCounts& s) {
    const int64_t planned = s.episodes_total + s.failed_unrun;
    return planned > 0
               ? 100.0 * static_cast<double>(s.episodes_stored) / static_cast<double>(planned)
               : 0.0;
  };
  std::vector<std::vector<std::string>> rows;
  for (const SweepCounts& s : sweeps) {
    const double pct = pct_of(s);
    std::vector<std::string> row = {std::to_string(s.sweep_id), s.name, s.algorithm};
    for (const JobStatus status : kJobStatusesShown) row.push_back(std::to_string(s.Of(status)));
    row.push_back(std::to_string(s.episodes_stored) + "/" +
                  std::to_string(s.episodes_total + s.failed_unrun));
    row.push_back(Num(pct, 1) + "%");
    rows.push_back(std::move(row));
  }
  std::vector<std::string> header = {"sweep", "name", "algorithm"};
  for (const JobStatus status : kJobStatusesShown) header.emplace_back(JobStatusName(status));
  header.insert(header.end(), {"episodes", "progress"});
  // A program's sweep: what its jobs wait for, and those that had to start again from 0.
  std::string notes;
  for (const SweepCounts& s : sweeps) {
    if (s.waiting_for_program) {
      notes += "sweep " + std::to_string(s.sweep_id) + ": " + Plural(s.queued, "queued job") +
               (s.queued == 1 ? " waits" : " wait") + " for a worker with program '" + s.program +
               "' (mcsweep worker --program " + s.program + "=COMMAND)\n";
    }
    if (s.interrupted > 0) {
      notes += "sweep " + std::to_string(s.sweep_id) + ": " + Plural(s.interrupted, "queued job") +
               (s.interrupted == 1 ? " was" : " were") +
               " interrupted part-way (a worker left or a run was stopped); " +
               (s.interrupted == 1 ? "it resumes" : "they resume") +
               " from the checkpoint kept where it stopped\n";
    }
    if (s.cancelled > 0) {
      notes += "sweep " + std::to_string(s.sweep_id) + ": " + Plural(s.cancelled, "job") +
               " cancelled, with " + Num(pct_of(s), 1) +
               "% of the planned episodes run; submitting the sweep again resumes " +
               (s.cancelled == 1 ? "it" : "them") + " from where " +
               (s.cancelled == 1 ? "it" : "they") + " stopped\n";
    }
    if (!s.waiting_for.empty()) {
      notes += "sweep " + std::to_string(s.sweep_id) + ": " + s.waiting_for +
               " (they wait for a worker that offers it: mcsweep worker --cpus, --gpus, "
               "--memory-mib)\n";
    }
    if (s.failed > 0) {
      notes += "sweep " + std::to_string(s.sweep_id) + ": " + Plural(s.failed, "job") +
               " failed after " + (s.failed == 1 ? "its" : "their") +
               " attempts (results shows each error); mcsweep retry " + std::to_string(s.sweep_id) +
               " runs " + (s.failed == 1 ? "it" : "them") + " again from episode 0\n";
    }
    if (!s.search_end.empty()) {
      notes += "sweep " + std::to_string(s.sweep_id) +
               ": its budget ended the search: " + s.search_end + "\n";
    }
    if (s.replayed > 0) {
      notes += "sweep " + std::to_string(s.sweep_id) + ": " + Plural(s.replayed, "job") +
               " started again from episode 0 (no checkpoint to resume from); each stored "
               "episode must come again, equal\n";
    }
  }
  return Table(header, rows) + notes;
}

}  // namespace mcsweep
