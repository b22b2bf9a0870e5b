// The configurations' outputs of `results`: --by-config, --history and --importance, scored as
// common/score.h scores them.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <map>

#include "client/query/output_cells.h"
#include "client/query/results_format.h"
#include "client/report/importance.h"
#include "client/report/stats.h"
#include "common/params.h"
#include "common/score.h"
#include "common/text.h"

namespace mcsweep {
namespace {

// One row of `results --by-config`: a configuration's score and its interval over its seeds.
struct ConfigRow {
  const ConfigScore* config;
  MeanInterval mean;
  std::string status;  // its jobs' statuses: "done", "stopped", "done 2, failed 1"
  ScoreBounds bounds;  // what a score can be: the interval is cut to it
  bool scored() const { return mean.n > 0; }
  double low() const { return mean.n > 1 ? bounds.Clip(mean.mean - mean.half_width) : NAN; }
  double high() const { return mean.n > 1 ? bounds.Clip(mean.mean + mean.half_width) : NAN; }
};

// A configuration's jobs' statuses: the one they share, or each with its count.
std::string StatusText(const ConfigScore& config, const std::map<int64_t, JobStatus>& status_of) {
  std::map<JobStatus, int> count;
  for (const int64_t id : config.jobs) ++count[status_of.at(id)];
  if (count.size() == 1) return std::string(JobStatusName(count.begin()->first));
  std::string text;
  for (const JobStatus s : kJobStatusesShown) {
    if (count.count(s) == 0) continue;
    text += (text.empty() ? "" : ", ") + fmt::format("{} {}", JobStatusName(s), count[s]);
  }
  return text;
}

const char* MetricColumn(ScoreMetric metric) {
  return metric == ScoreMetric::kEval ? "eval" : "final_moving_average";
}

std::string ByConfigJson(const std::vector<ConfigRow>& rows, ScoreMetric metric) {
  std::string out = "[";
  for (size_t i = 0; i < rows.size(); ++i) {
    const ConfigRow& r = rows[i];
    OrderedJson row;
    row["params"] = ParamsJson(r.config->params_json);
    row["metric"] = MetricColumn(metric);
    row["status"] = r.status;
    row["episodes"] = r.config->episodes;
    row["complete"] = r.config->complete;
    row["seeds"] = r.mean.n;
    row["mean"] = r.scored() ? r.mean.mean : NAN;  // NaN writes as null
    row["ci95_low"] = r.low();
    row["ci95_high"] = r.high();
    row["best_seed"] = r.scored() ? OrderedJson(r.config->best_seed) : OrderedJson(nullptr);
    row["best_score"] = r.config->best_job_score;
    out += (i ? ",\n " : "\n ") + row.dump();
  }
  return out + (rows.empty() ? "]\n" : "\n]\n");
}

// Every parameter of the sweep (`keys`) a column.
std::string ByConfigCsv(const std::vector<ConfigRow>& rows, const std::vector<std::string>& keys,
                        ScoreMetric metric) {
  std::string out = fmt::format(
      "{}{}metric,status,episodes,complete,seeds,mean,ci95_low,ci95_high,best_seed,best_score\n",
      fmt::join(keys, ","), keys.empty() ? "" : ",");
  for (const ConfigRow& r : rows) {
    std::map<std::string, std::string> fields = ParamMap(r.config->params_json);
    for (const std::string& k : keys) out += CsvField(fields[k]) + ",";
    out += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", MetricColumn(metric), CsvField(r.status),
                       r.config->episodes, r.config->complete ? "true" : "false", r.mean.n,
                       Optional(r.scored() ? r.mean.mean : NAN), Optional(r.low()),
                       Optional(r.high()), r.scored() ? std::to_string(r.config->best_seed) : "",
                       Optional(r.config->best_job_score));
  }
  return out;
}

// The parameters `shown` a column each.
std::string ByConfigTable(const std::vector<ConfigRow>& rows, const std::vector<std::string>& shown,
                          ScoreMetric metric, const ScoreBounds& bounds) {
  std::vector<std::string> header = shown;
  const std::string score = metric == ScoreMetric::kEval ? "eval" : "final_ma100";
  for (const std::string& h :
       {std::string("status"), std::string("episodes"), std::string("seeds"), "mean " + score,
        std::string("95% interval"), std::string("best seed"), std::string("its score")}) {
    header.push_back(h);
  }
  std::vector<std::vector<std::string>> cells;
  for (const ConfigRow& r : rows) {
    std::map<std::string, std::string> fields = ParamMap(r.config->params_json);
    std::vector<std::string> row;
    for (const std::string& k : shown) row.push_back(fields[k]);
    row.push_back(r.status);
    row.push_back(std::to_string(r.config->episodes));
    row.push_back(std::to_string(r.mean.n));
    row.push_back(r.scored() ? Num(r.mean.mean, 1) : "");
    row.push_back(r.mean.n > 1 ? fmt::format("[{:.1f}, {:.1f}]", r.low(), r.high()) : "");
    row.push_back(r.scored() ? std::to_string(r.config->best_seed) : "");
    row.push_back(r.scored() ? Num(r.config->best_job_score, 1) : "");
    cells.push_back(std::move(row));
  }
  std::string note = RankingRule(metric);
  if (bounds.Bounded()) {
    note += fmt::format("\n95% intervals cut to what a score can be, {} to {}",
                        std::isfinite(bounds.low) ? FormatDouble(bounds.low) : "-inf",
                        std::isfinite(bounds.high) ? FormatDouble(bounds.high) : "inf");
  }
  return note + "\n" + Table(header, cells);
}

}  // namespace

std::string FormatByConfig(const std::vector<JobResult>& jobs, const std::string& format,
                           const std::vector<std::string>& shown, ScoreMetric metric, int64_t top,
                           const ScoreBounds& bounds) {
  // Best first; configurations with nothing scored yet last, in the sweep's order.
  const std::vector<ConfigScore> scored = ScoreConfigurations(jobs, metric);
  std::map<int64_t, JobStatus> status_of;
  for (const JobResult& j : jobs) status_of[j.job_id] = j.status;
  std::vector<ConfigRow> rows;
  for (const size_t i : BestFirst(scored)) {
    rows.push_back(
        {&scored[i], Mean95(scored[i].job_scores), StatusText(scored[i], status_of), bounds});
  }
  if (top > 0 && static_cast<int64_t>(rows.size()) > top) rows.resize(static_cast<size_t>(top));
  if (format == "json") return ByConfigJson(rows, metric);
  if (format == "csv") {
    std::vector<std::string> keys;
    if (!jobs.empty()) {
      for (const auto& [k, v] : ParamFields(jobs[0].params_json)) keys.push_back(k);
    }
    return ByConfigCsv(rows, keys, metric);
  }
  return ByConfigTable(rows, shown, metric, bounds);
}

std::string FormatHistory(const std::vector<JobResult>& jobs, const std::string& format,
                          ScoreMetric metric) {
  const std::vector<ConfigScore> configs = OnlyScored(ScoreConfigurations(jobs, metric));
  const std::vector<double> best = BestSoFar(configs);
  const std::vector<std::string> swept = SweptParameters(jobs);
  std::vector<std::string> header = {"trial", "first_job"};
  header.insert(header.end(), swept.begin(), swept.end());
  header.insert(header.end(), {"seeds", "score", "best_so_far"});
  header.emplace_back(JobStatusName(JobStatus::kStopped));  // a scheduler stopped one of its jobs
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < configs.size(); ++i) {
    const ConfigScore& c = configs[i];
    std::vector<std::string> row = {std::to_string(i + 1), std::to_string(c.first_job)};
    for (const std::string& k : swept) row.push_back(ParamText(c.params_json, k));
    row.insert(row.end(), {std::to_string(c.seeds), Num(c.score, 1), Num(best[i], 1),
                           c.stopped ? "yes" : "no"});
    rows.push_back(std::move(row));
  }
  return Rows(header, rows, format);
}

std::string FormatImportance(const std::vector<JobResult>& jobs, const std::string& format,
                             ScoreMetric metric) {
  const std::vector<ConfigScore> configs = OnlyScored(ScoreConfigurations(jobs, metric));
  std::vector<std::vector<std::string>> rows;
  for (const Importance& i : ParameterImportance(configs, SweptParameters(jobs))) {
    rows.push_back({i.parameter, Num(i.eta_squared, 3), std::to_string(i.groups),
                    std::to_string(configs.size())});
  }
  return Rows({"parameter", "eta_squared", "groups", "configurations"}, rows, format);
}

}  // namespace mcsweep
