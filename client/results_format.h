// Renders sweep status and job results as a table, CSV or JSON for `mcsweep status`, `results`
// and the summary of `mcsweep run`. Pure functions, safe from any thread.
#ifndef MCSWEEP_CLIENT_RESULTS_FORMAT_H_
#define MCSWEEP_CLIENT_RESULTS_FORMAT_H_

#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "client/report/search.h"
#include "common/records.h"
#include "common/status.h"

namespace mcsweep {

// `format` is table, csv or json. Tables show the swept parameters only; CSV and JSON show every
// parameter of the job (JSON keeps them as one object).
std::string FormatResults(const std::vector<JobResult>& jobs, const std::string& format);

std::string FormatStatus(const std::vector<SweepCounts>& sweeps);
// A search's history (client/report/search.h): one row per configuration in the order it was
// tried, its swept parameters, its score and the best so far; table, csv or json.
std::string FormatHistory(const std::vector<JobResult>& jobs, const std::string& format,
                          ScoreMetric metric);
// Each swept parameter's importance (eta^2 of its marginal), most important first.
std::string FormatImportance(const std::vector<JobResult>& jobs, const std::string& format,
                             ScoreMetric metric);

// Sorts `jobs` by `key` (see ResultsOptions::sort); scores sort best first unless ":asc" is
// given, everything else ascending unless ":desc"; jobs without a value go last. InvalidArgument
// naming the key when it is neither a column nor a parameter.
Status SortResults(const std::string& key, std::vector<JobResult>* jobs);

// Every episode of a sweep with its job's parameters, for pandas or R: a CSV header and rows, or
// a JSON array of flat objects.
class EpisodeExporter {
 public:
  EpisodeExporter(std::ostream& out, std::string format, const std::vector<JobResult>& jobs);
  void Row(int64_t job_id, const EpisodeResult& row);
  void Finish();

 private:
  std::ostream& out_;
  std::string format_;
  std::vector<std::string> keys_;
  std::map<std::string, std::string> names_;  // parameter -> its column name
  std::map<int64_t, JobResult> jobs_;
  bool first_ = true;
};

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_RESULTS_FORMAT_H_
