// `export`: every episode of a sweep with its job's parameters, as CSV or JSON.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <set>

#include "client/output_cells.h"
#include "client/query/results_format.h"
#include "common/params.h"
#include "common/text.h"

namespace mcsweep {

EpisodeExporter::EpisodeExporter(std::ostream& out, std::string format,
                                 const std::vector<JobResult>& jobs,
                                 std::vector<std::string> metrics)
    : out_(out), format_(std::move(format)), metrics_(std::move(metrics)) {
  keys_ = ParameterNames(jobs);
  for (const JobResult& j : jobs) jobs_[j.job_id] = j;
  // A parameter named like an episode column (epsilon: the initial rate, beside the episode's
  // own) is exported as param_<name>, so no column name appears twice.
  std::set<std::string> taken = {"job_id", "seed"};
  for (const std::string_view c : kEpisodeColumns) taken.insert(std::string(c));
  for (const std::string& k : keys_) names_[k] = taken.count(k) != 0 ? "param_" + k : k;
  if (format_ == "csv") {
    out_ << "job_id";
    for (const std::string& k : keys_) out_ << "," << names_[k];
    out_ << fmt::format(",seed,{}", fmt::join(kEpisodeColumns, ","));
    for (const std::string& m : metrics_) out_ << ",metric." << m;
    out_ << "\n";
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
    out_ << fmt::format(",{},{}", job.seed, fmt::join(EpisodeFields(r), ","));
    for (const std::string& m : metrics_) {
      out_ << ",";
      for (const auto& [name, value] : r.metrics) {
        if (name == m) out_ << FormatDouble(value);
      }
    }
    out_ << "\n";
    return;
  }
  OrderedJson row;
  row["job_id"] = job_id;
  const OrderedJson params = ParamsJson(job.params_json);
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
  if (!r.metrics.empty()) {
    OrderedJson metrics = OrderedJson::object();
    for (const auto& [name, value] : r.metrics) metrics[name] = value;
    row["metrics"] = std::move(metrics);
  }
  out_ << (first_ ? "\n" : ",\n") << row.dump();
  first_ = false;
}

void EpisodeExporter::Finish() {
  if (format_ != "csv") out_ << (first_ ? "]\n" : "\n]\n");
}

}  // namespace mcsweep
