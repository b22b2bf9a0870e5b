#include "client/query/results_format.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "client/report/importance.h"
#include "client/report/stats.h"
#include "common/params.h"
#include "common/text.h"

namespace mcsweep {
namespace {

using Json = nlohmann::ordered_json;  // members in the order written

std::string Num(double v, int decimals) {
  return std::isnan(v) ? std::string() : fmt::format("{:.{}f}", v, decimals);
}

std::string Optional(double v) { return std::isnan(v) ? std::string() : FormatDouble(v); }

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// A job's parameters: the object itself (null when the text is not JSON).
Json ParamsJson(const std::string& params_json) {
  return Json::parse(params_json, nullptr, /*allow_exceptions=*/false);
}

// A job's parameter values as text, by name.
std::map<std::string, std::string> ParamMap(const std::string& params_json) {
  std::map<std::string, std::string> out;
  for (auto& [k, v] : ParamFields(params_json)) out[k] = std::move(v);
  return out;
}

std::string Table(const std::vector<std::string>& header,
                  const std::vector<std::vector<std::string>>& rows) {
  std::vector<size_t> width(header.size());
  for (size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
  for (const auto& row : rows)
    for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  std::string out;
  auto line = [&](const std::vector<std::string>& cells) {
    for (size_t c = 0; c < cells.size(); ++c) {
      out += cells[c];
      if (c + 1 < cells.size()) out += std::string(width[c] - cells[c].size() + 2, ' ');
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();  // empty cells at the end
    out += '\n';
  };
  line(header);
  for (const auto& row : rows) line(row);
  return out;
}

std::string ResultsJson(const std::vector<JobResult>& jobs) {
  std::string out = "[";
  for (size_t i = 0; i < jobs.size(); ++i) {
    const JobResult& j = jobs[i];
    Json row;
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
    out += (i ? ",\n " : "\n ") + row.dump();
  }
  return out + (jobs.empty() ? "]\n" : "\n]\n");
}

std::string ResultsCsv(const std::vector<JobResult>& jobs) {
  std::vector<std::string> keys;
  if (!jobs.empty()) {
    for (const auto& [k, v] : ParamFields(jobs[0].params_json)) keys.push_back(k);
  }
  std::string out = fmt::format(
      "job_id{}{},seed,status,episodes_stored,final_moving_average,best_reward,last_eval,seconds,"
      "attempts,error\n",
      keys.empty() ? "" : ",", fmt::join(keys, ","));
  for (const JobResult& j : jobs) {
    std::map<std::string, std::string> fields = ParamMap(j.params_json);
    out += std::to_string(j.job_id);
    for (const std::string& k : keys) out += "," + CsvField(fields[k]);
    out += fmt::format(",{},{},{},{},{},{},{},{},{}\n", j.seed, JobStatusName(j.status), j.episodes,
                       Optional(j.final_moving_average), Optional(j.best_reward),
                       Optional(j.last_eval), FormatDouble(j.seconds), j.attempts,
                       CsvField(j.error));
  }
  return out;
}

std::string ResultsTable(const std::vector<JobResult>& jobs,
                         const std::vector<std::string>& swept) {
  // The last evaluation's column only for a sweep that evaluates.
  const bool evaluated = std::any_of(jobs.begin(), jobs.end(),
                                     [](const JobResult& j) { return std::isfinite(j.last_eval); });
  std::vector<std::string> header = {"job"};
  header.insert(header.end(), swept.begin(), swept.end());
  for (const char* h : {"seed", "status", "episodes", "final_ma100", "best"}) header.push_back(h);
  if (evaluated) header.push_back("eval");
  header.push_back("seconds");
  std::vector<std::vector<std::string>> rows;
  for (const JobResult& j : jobs) {
    std::map<std::string, std::string> fields = ParamMap(j.params_json);
    std::vector<std::string> row = {std::to_string(j.job_id)};
    for (const std::string& k : swept) row.push_back(fields[k]);
    row.push_back(std::to_string(j.seed));
    row.push_back(std::string(JobStatusName(j.status)));
    row.push_back(std::to_string(j.episodes));
    row.push_back(Num(j.final_moving_average, 1));
    row.push_back(Num(j.best_reward, 1));
    if (evaluated) row.push_back(Num(j.last_eval, 1));
    row.push_back(Num(j.seconds, 2));
    rows.push_back(std::move(row));
  }
  return Table(header, rows);
}

// One row of `results --by-config`: a configuration's score and its interval over its seeds.
struct ConfigRow {
  const ConfigScore* config;
  MeanInterval mean;
  bool scored() const { return mean.n > 0; }
  double low() const { return mean.n > 1 ? mean.mean - mean.half_width : NAN; }
  double high() const { return mean.n > 1 ? mean.mean + mean.half_width : NAN; }
};

const char* MetricColumn(ScoreMetric metric) {
  return metric == ScoreMetric::kEval ? "eval" : "final_moving_average";
}

std::string ByConfigJson(const std::vector<ConfigRow>& rows, ScoreMetric metric) {
  std::string out = "[";
  for (size_t i = 0; i < rows.size(); ++i) {
    const ConfigRow& r = rows[i];
    Json row;
    row["params"] = ParamsJson(r.config->params_json);
    row["metric"] = MetricColumn(metric);
    row["seeds"] = r.mean.n;
    row["mean"] = r.scored() ? r.mean.mean : NAN;  // NaN writes as null
    row["ci95_low"] = r.low();
    row["ci95_high"] = r.high();
    row["best_seed"] = r.scored() ? Json(r.config->best_seed) : Json(nullptr);
    row["best_score"] = r.config->best_job_score;
    out += (i ? ",\n " : "\n ") + row.dump();
  }
  return out + (rows.empty() ? "]\n" : "\n]\n");
}

// Every parameter of the sweep (`keys`) a column.
std::string ByConfigCsv(const std::vector<ConfigRow>& rows, const std::vector<std::string>& keys,
                        ScoreMetric metric) {
  std::string out = fmt::format("{}{}metric,seeds,mean,ci95_low,ci95_high,best_seed,best_score\n",
                                fmt::join(keys, ","), keys.empty() ? "" : ",");
  for (const ConfigRow& r : rows) {
    std::map<std::string, std::string> fields = ParamMap(r.config->params_json);
    for (const std::string& k : keys) out += CsvField(fields[k]) + ",";
    out += fmt::format("{},{},{},{},{},{},{}\n", MetricColumn(metric), r.mean.n,
                       Optional(r.scored() ? r.mean.mean : NAN), Optional(r.low()),
                       Optional(r.high()), r.scored() ? std::to_string(r.config->best_seed) : "",
                       Optional(r.config->best_job_score));
  }
  return out;
}

// The parameters `shown` a column each.
std::string ByConfigTable(const std::vector<ConfigRow>& rows, const std::vector<std::string>& shown,
                          ScoreMetric metric) {
  std::vector<std::string> header = shown;
  const std::string score = metric == ScoreMetric::kEval ? "eval" : "final_ma100";
  for (const std::string& h : {std::string("seeds"), "mean " + score, std::string("95% interval"),
                               std::string("best seed"), std::string("its score")}) {
    header.push_back(h);
  }
  std::vector<std::vector<std::string>> cells;
  for (const ConfigRow& r : rows) {
    std::map<std::string, std::string> fields = ParamMap(r.config->params_json);
    std::vector<std::string> row;
    for (const std::string& k : shown) row.push_back(fields[k]);
    row.push_back(std::to_string(r.mean.n));
    row.push_back(r.scored() ? Num(r.mean.mean, 1) : "");
    row.push_back(r.mean.n > 1 ? fmt::format("[{:.1f}, {:.1f}]", r.low(), r.high()) : "");
    row.push_back(r.scored() ? std::to_string(r.config->best_seed) : "");
    row.push_back(r.scored() ? Num(r.config->best_job_score, 1) : "");
    cells.push_back(std::move(row));
  }
  return Table(header, cells);
}

// A job's sort key, computed once: a number where there is one, else text.
struct SortKey {
  double number = NAN;
  std::string text;
};

}  // namespace

std::string FormatResults(const std::vector<JobResult>& jobs, const std::string& format,
                          const std::vector<std::string>& shown) {
  if (format == "json") return ResultsJson(jobs);
  if (format == "csv") return ResultsCsv(jobs);
  return ResultsTable(jobs, shown);
}

std::string FormatResults(const std::vector<JobResult>& jobs, const std::string& format) {
  return FormatResults(jobs, format, SweptParameters(jobs));
}

std::string FormatByConfig(const std::vector<JobResult>& jobs, const std::string& format,
                           const std::vector<std::string>& shown, ScoreMetric metric,
                           int64_t top) {
  // Best first; configurations with nothing scored yet last, in the sweep's order.
  const std::vector<ConfigScore> scored = ScoreConfigurations(jobs, metric);
  std::vector<ConfigRow> rows;
  for (const size_t i : BestFirst(scored)) rows.push_back({&scored[i], Mean95(scored[i].job_scores)});
  if (top > 0 && static_cast<int64_t>(rows.size()) > top) rows.resize(static_cast<size_t>(top));
  if (format == "json") return ByConfigJson(rows, metric);
  if (format == "csv") {
    std::vector<std::string> keys;
    if (!jobs.empty()) {
      for (const auto& [k, v] : ParamFields(jobs[0].params_json)) keys.push_back(k);
    }
    return ByConfigCsv(rows, keys, metric);
  }
  return ByConfigTable(rows, shown, metric);
}

Status SortResults(const std::string& spec, std::vector<JobResult>* jobs) {
  std::string key = spec;
  int direction = 0;  // 0: the key's natural order
  if (const size_t colon = spec.rfind(':'); colon != std::string::npos) {
    const std::string dir = spec.substr(colon + 1);
    if (dir != "asc" && dir != "desc") {
      return Status::InvalidArgument("--sort " + spec + ": expected KEY, KEY:asc or KEY:desc");
    }
    key = spec.substr(0, colon);
    direction = dir == "asc" ? 1 : -1;
  }
  using Column = std::optional<double> (*)(const JobResult&);
  static const std::map<std::string, Column> kColumns = {
      {"final_moving_average",
       [](const JobResult& j) { return std::optional(j.final_moving_average); }},
      {"final", [](const JobResult& j) { return std::optional(j.final_moving_average); }},
      {"final_ma100", [](const JobResult& j) { return std::optional(j.final_moving_average); }},
      {"best_reward", [](const JobResult& j) { return std::optional(j.best_reward); }},
      {"last_eval", [](const JobResult& j) { return std::optional(j.last_eval); }},
      {"job_id", [](const JobResult& j) { return std::optional(static_cast<double>(j.job_id)); }},
      {"episodes_stored",
       [](const JobResult& j) { return std::optional(static_cast<double>(j.episodes)); }},
      {"best", [](const JobResult& j) { return std::optional(j.best_reward); }},
      {"eval", [](const JobResult& j) { return std::optional(j.last_eval); }},
      {"job", [](const JobResult& j) { return std::optional(static_cast<double>(j.job_id)); }},
      {"seed", [](const JobResult& j) { return std::optional(static_cast<double>(j.seed)); }},
      {"episodes",
       [](const JobResult& j) { return std::optional(static_cast<double>(j.episodes)); }},
      {"seconds", [](const JobResult& j) { return std::optional(j.seconds); }},
      {"status", [](const JobResult&) { return std::optional<double>(); }},
  };
  const bool score = key == "final_moving_average" || key == "final" || key == "final_ma100" ||
                     key == "best" || key == "best_reward" || key == "eval" || key == "last_eval";
  std::vector<SortKey> keys(jobs->size());
  const auto column = kColumns.find(key);
  if (column != kColumns.end()) {
    for (size_t i = 0; i < jobs->size(); ++i) {
      const std::optional<double> v = column->second((*jobs)[i]);
      if (v) keys[i].number = *v;
      keys[i].text = JobStatusName((*jobs)[i].status);
    }
  } else {
    bool known = false, numeric = true;
    for (size_t i = 0; i < jobs->size(); ++i) {
      keys[i].text = ParamText((*jobs)[i].params_json, key);
      known = known || !keys[i].text.empty();
      const auto v = ParseDouble(keys[i].text);
      numeric = numeric && v.has_value();
      if (v) keys[i].number = *v;
    }
    if (!known && !jobs->empty()) {
      return Status::InvalidArgument("--sort " + spec +
                                     ": not a column (job, seed, status, episodes, final_ma100, "
                                     "best, eval, seconds) nor a parameter of these jobs");
    }
    if (!numeric) {
      for (SortKey& k : keys) k.number = NAN;
    }
  }
  const bool by_number =
      key != "status" && (column != kColumns.end() ||
                          std::any_of(keys.begin(), keys.end(),
                                      [](const SortKey& k) { return !std::isnan(k.number); }));
  const bool descending = direction == 0 ? score : direction < 0;
  std::vector<size_t> order(jobs->size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (by_number) {
      const double x = keys[a].number, y = keys[b].number;
      if (std::isnan(x) || std::isnan(y)) return !std::isnan(x) && std::isnan(y);
      return descending ? x > y : x < y;
    }
    return descending ? keys[a].text > keys[b].text : keys[a].text < keys[b].text;
  });
  std::vector<JobResult> sorted;
  sorted.reserve(jobs->size());
  for (const size_t i : order) sorted.push_back(std::move((*jobs)[i]));
  *jobs = std::move(sorted);
  return Status::Ok();
}

EpisodeExporter::EpisodeExporter(std::ostream& out, std::string format,
                                 const std::vector<JobResult>& jobs)
    : out_(out), format_(std::move(format)) {
  if (!jobs.empty()) {
    for (const auto& [k, v] : ParamFields(jobs[0].params_json)) keys_.push_back(k);
  }
  for (const JobResult& j : jobs) jobs_[j.job_id] = j;
  // A parameter named like an episode column (epsilon: the initial rate, beside the episode's
  // own) is exported as param_<name>, so no column name appears twice.
  std::set<std::string> taken = {"job_id", "seed"};
  for (const std::string_view c : kEpisodeColumns) taken.insert(std::string(c));
  for (const std::string& k : keys_) names_[k] = taken.count(k) != 0 ? "param_" + k : k;
  if (format_ == "csv") {
    out_ << "job_id";
    for (const std::string& k : keys_) out_ << "," << names_[k];
    out_ << fmt::format(",seed,{}\n", fmt::join(kEpisodeColumns, ","));
  } else {
    out_ << "[";
  }
}

void EpisodeExporter::Row(int64_t job_id, const EpisodeResult& r) {
  const auto it = jobs_.find(job_id);
  if (it == jobs_.end()) return;
  const JobResult& job = it->second;
  if (format_ == "csv") {
    std::map<std::string, std::string> fields = ParamMap(job.params_json);
    out_ << job_id;
    for (const std::string& k : keys_) out_ << "," << CsvField(fields[k]);
    out_ << fmt::format(",{},{}\n", job.seed, fmt::join(EpisodeFields(r), ","));
    return;
  }
  Json row;
  row["job_id"] = job_id;
  const Json params = ParamsJson(job.params_json);
  if (params.is_object()) {
    for (const auto& [k, v] : params.items()) row[names_.count(k) ? names_[k] : k] = v;
  }
  row["seed"] = job.seed;
  // The episode's columns with their JSON types (NaN writes as null).
  row[kEpisodeColumns[0]] = r.episode;
  row[kEpisodeColumns[1]] = r.total_reward;
  row[kEpisodeColumns[2]] = r.steps;
  row[kEpisodeColumns[3]] = r.reached_goal;
  row[kEpisodeColumns[4]] = r.epsilon;
  row[kEpisodeColumns[5]] = r.seconds;
  row[kEpisodeColumns[6]] = r.eval_reward;
  out_ << (first_ ? "\n" : ",\n") << row.dump();
  first_ = false;
}

void EpisodeExporter::Finish() {
  if (format_ != "csv") out_ << (first_ ? "]\n" : "\n]\n");
}

std::string FormatStatus(const std::vector<SweepCounts>& sweeps) {
  std::vector<std::vector<std::string>> rows;
  for (const SweepCounts& s : sweeps) {
    const double pct = s.episodes_total > 0
                           ? 100.0 * static_cast<double>(s.episodes_stored) / s.episodes_total
                           : 0.0;
    std::vector<std::string> row = {std::to_string(s.sweep_id), s.name, s.algorithm};
    for (const JobStatus status : kJobStatusesShown) row.push_back(std::to_string(s.Of(status)));
    row.push_back(std::to_string(s.episodes_stored) + "/" + std::to_string(s.episodes_total));
    row.push_back(Num(pct, 1) + "%");
    rows.push_back(std::move(row));
  }
  std::vector<std::string> header = {"sweep", "name", "algorithm"};
  for (const JobStatus status : kJobStatusesShown) header.emplace_back(JobStatusName(status));
  header.insert(header.end(), {"episodes", "progress"});
  return Table(header, rows);
}

namespace {

// Rows as a table, CSV or a JSON array of objects (numbers where a cell reads as one).
std::string Rows(const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows, const std::string& format) {
  if (format == "table") return Table(header, rows);
  if (format == "csv") {
    std::string out;
    for (size_t c = 0; c < header.size(); ++c) out += (c ? "," : "") + CsvField(header[c]);
    out += "\n";
    for (const auto& row : rows) {
      for (size_t c = 0; c < row.size(); ++c) out += (c ? "," : "") + CsvField(row[c]);
      out += "\n";
    }
    return out;
  }
  Json array = Json::array();
  for (const auto& row : rows) {
    Json o = Json::object();
    for (size_t c = 0; c < header.size(); ++c) {
      const auto number = ParseDouble(row[c]);
      o[header[c]] = number ? Json(*number) : Json(row[c]);
    }
    array.push_back(std::move(o));
  }
  return array.dump(1) + "\n";
}

}  // namespace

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
