// The configurations' outputs of `results`: --by-config, --history and --importance, scored as
// common/score.h scores them.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <map>
#include <unordered_map>

#include "client/output_cells.h"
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
std::string StatusText(const ConfigScore& config,
                       const std::unordered_map<int64_t, JobStatus>& status_of) {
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

// The metric's name in CSV and JSON, as the job rows name its column.
std::string MetricColumn(const Objective& metric) {
  const std::string column = metric.Column();
  return column == "final_ma100" ? "final_moving_average" : column;
}

std::string ByConfigJson(const std::vector<ConfigRow>& rows, const Objective& metric) {
  std::string out = "[";
  for (size_t i = 0; i < rows.size(); ++i) {
    const ConfigRow& r = rows[i];
    OrderedJson row;
    row["params"] = ParamsJson(r.config->params_json);
    row["metric"] = MetricColumn(metric);
    if (metric.minimize) row["mode"] = "min";
    row["status"] = r.status;
    row["episodes"] = r.config->episodes;
    row["complete"] = r.config->complete;
    row["seeds"] = r.mean.n;
    row["mean"] = r.scored() ? r.config->score : NAN;  // NaN writes as null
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
                        const Objective& metric) {
  std::string out = fmt::format(
      "{}{}metric,status,episodes,complete,seeds,mean,ci95_low,ci95_high,best_seed,best_score\n",
      fmt::join(keys, ","), keys.empty() ? "" : ",");
  for (const ConfigRow& r : rows) {
    std::map<std::string, std::string> fields = ParamMap(r.config->params_json);
    for (const std::string& k : keys) out += CsvField(fields[k]) + ",";
    out += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", MetricColumn(metric), CsvField(r.status),
                       r.config->episodes, r.config->complete ? "true" : "false", r.mean.n,
                       Optional(r.scored() ? r.config->score : NAN), Optional(r.low()),
                       Optional(r.high()), r.scored() ? std::to_string(r.config->best_seed) : "",
                       Optional(r.config->best_job_score));
  }
  return out;
}

// The parameters `shown` a column each.
std::string ByConfigTable(const std::vector<ConfigRow>& rows, const std::vector<std::string>& shown,
                          const Objective& metric, const ScoreBounds& bounds) {
  std::vector<std::string> header = shown;
  for (const std::string& h :
       {std::string("status"), std::string("episodes"), std::string("seeds"),
        metric.OverSeedsName() + " " + metric.Column(), std::string("95% interval"),
        std::string("best seed"), std::string("its score")}) {
    header.push_back(h);
  }
  // Printed by their size: means, interval ends and best scores each a column apart.
  std::vector<double> means, bests;
  for (const ConfigRow& r : rows) {
    means.push_back(r.scored() ? r.config->score : NAN);
    bests.push_back(r.scored() ? r.config->best_job_score : NAN);
  }
  const std::vector<std::string> mean_cells = FormatScores(means), best_cells = FormatScores(bests);
  // An interval's ends to its mean's decimals.
  const auto end = [&](size_t i, double v) {
    const size_t point = mean_cells[i].find('.');
    const size_t decimals = point == std::string::npos ? 1 : mean_cells[i].size() - point - 1;
    return fmt::format("{:.{}f}", v, decimals);
  };
  std::vector<std::vector<std::string>> cells;
  for (size_t i = 0; i < rows.size(); ++i) {
    const ConfigRow& r = rows[i];
    std::map<std::string, std::string> fields = ParamMap(r.config->params_json);
    std::vector<std::string> row;
    for (const std::string& k : shown) row.push_back(ParamCell(fields, k));
    row.push_back(r.status);
    row.push_back(std::to_string(r.config->episodes));
    row.push_back(std::to_string(r.mean.n));
    row.push_back(mean_cells[i]);
    row.push_back(r.mean.n > 1 ? "[" + end(i, r.low()) + ", " + end(i, r.high()) + "]" : "");
    row.push_back(r.scored() ? std::to_string(r.config->best_seed) : "");
    row.push_back(best_cells[i]);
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
                           const std::vector<std::string>& shown, const Objective& metric,
                           int64_t top, const ScoreBounds& bounds) {
  // Best first; configurations with nothing scored yet last, in the sweep's order.
  const std::vector<ConfigScore> scored = ScoreConfigurations(jobs, metric);
  std::unordered_map<int64_t, JobStatus> status_of(jobs.size());
  for (const JobResult& j : jobs) status_of[j.job_id] = j.status;
  std::vector<ConfigRow> rows;
  for (const size_t i : BestFirst(scored)) {
    rows.push_back(
        {&scored[i], Mean95(scored[i].job_scores), StatusText(scored[i], status_of), bounds});
  }
  if (top > 0 && static_cast<int64_t>(rows.size()) > top) rows.resize(static_cast<size_t>(top));
  if (format == "json") return ByConfigJson(rows, metric);
  if (format == "csv") {
    std::vector<std::string> keys = ParameterNames(jobs);
    return ByConfigCsv(rows, keys, metric);
  }
  return ByConfigTable(rows, shown, metric, bounds);
}

std::string FormatPareto(const std::vector<JobResult>& jobs, const std::string& format,
                         const std::vector<std::string>& shown,
                         const std::vector<Objective>& objectives, int64_t top) {
  std::vector<ParetoConfig> fronts = ParetoFronts(jobs, objectives);
  if (top > 0 && static_cast<int64_t>(fronts.size()) > top) fronts.resize(static_cast<size_t>(top));
  std::unordered_map<int64_t, JobStatus> status_of(jobs.size());
  for (const JobResult& j : jobs) status_of[j.job_id] = j.status;
  const bool table = format != "csv" && format != "json";
  std::vector<std::string> keys = shown;
  if (!table) {
    keys = ParameterNames(jobs);
  }
  std::vector<std::string> header = keys;
  header.push_back("front");
  std::vector<std::vector<std::string>> score_cells;
  for (size_t k = 0; k < objectives.size(); ++k) {
    header.push_back(objectives[k].OverSeedsName() + " " + objectives[k].Column() + " (" +
                     std::string(objectives[k].Mode()) + ")");
    std::vector<double> values;
    for (const ParetoConfig& p : fronts) values.push_back(p.scores[k]);
    score_cells.push_back(FormatScores(values));
  }
  header.insert(header.end(), {"seeds", "status"});
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < fronts.size(); ++i) {
    const ParetoConfig& p = fronts[i];
    std::map<std::string, std::string> fields = ParamMap(p.config.params_json);
    std::vector<std::string> row;
    for (const std::string& k : keys) row.push_back(fields[k]);
    row.push_back(std::to_string(p.front));
    for (size_t k = 0; k < objectives.size(); ++k) {
      row.push_back(table ? score_cells[k][i] : Optional(p.scores[k]));
    }
    row.push_back(std::to_string(p.config.seeds));
    row.push_back(StatusText(p.config, status_of));
    rows.push_back(std::move(row));
  }
  if (!table) return Rows(header, rows, format);
  std::string note =
      "configurations by Pareto front (0: no other is better in one objective and "
      "at least as good in all); stopped or unfinished configurations after "
      "finished ones; in a front, the better " +
      objectives[0].Column() + " first";
  return note + "\n" + Table(header, rows);
}

std::string FormatHistory(const std::vector<JobResult>& jobs, const std::string& format,
                          const Objective& metric) {
  const std::vector<ConfigScore> configs = OnlyScored(ScoreConfigurations(jobs, metric));
  const std::vector<double> best = BestSoFar(configs);
  const std::vector<std::string> swept = SweptParameters(jobs);
  std::vector<std::string> header = {"trial", "first_job"};
  header.insert(header.end(), swept.begin(), swept.end());
  header.insert(header.end(), {"seeds", "score", "best_so_far"});
  std::vector<double> scores;
  for (const ConfigScore& c : configs) scores.push_back(c.score);
  const std::vector<std::string> score_cells = FormatScores(scores),
                                 best_cells = FormatScores(best);
  const bool table = format != "csv" && format != "json";
  header.emplace_back(JobStatusName(JobStatus::kStopped));  // a scheduler stopped one of its jobs
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < configs.size(); ++i) {
    const ConfigScore& c = configs[i];
    std::vector<std::string> row = {std::to_string(i + 1), std::to_string(c.first_job)};
    for (const std::string& k : swept) row.push_back(ParamCell(ParamMap(c.params_json), k));
    row.insert(row.end(), {std::to_string(c.seeds), table ? score_cells[i] : Optional(c.score),
                           table ? best_cells[i] : Optional(best[i]), c.stopped ? "yes" : "no"});
    rows.push_back(std::move(row));
  }
  return Rows(header, rows, format);
}

std::string FormatImportance(const std::vector<JobResult>& jobs, const std::string& format,
                             const Objective& metric) {
  const std::vector<ConfigScore> configs = OnlyScored(ScoreConfigurations(jobs, metric));
  std::vector<std::vector<std::string>> rows;
  for (const Importance& i : ParameterImportance(configs, SweptParameters(jobs))) {
    rows.push_back({i.parameter, Num(i.eta_squared, 3), std::to_string(i.groups),
                    std::to_string(configs.size())});
  }
  return Rows({"parameter", "eta_squared", "groups", "configurations"}, rows, format);
}

}  // namespace mcsweep
