// Renders sweep status and job results as a table, CSV or JSON for `mcsweep status`, `results`
// and the summary of `mcsweep run`. Pure functions, safe from any thread.
#ifndef MCSWEEP_CLIENT_QUERY_RESULTS_FORMAT_H_
#define MCSWEEP_CLIENT_QUERY_RESULTS_FORMAT_H_

#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "client/query/score_bounds.h"
#include "common/records.h"
#include "common/score.h"
#include "common/status.h"

namespace mcsweep {

// `format` is table, csv or json. Tables show the parameters `shown` (the sweep's swept ones and
// any a query names; by default those that vary among `jobs`); CSV and JSON show every parameter
// of the job (JSON keeps them as one object). The jobs' value of `objective` (their scores[0])
// is a column of its own unless it is final_ma100, eval or a program's final_NAME.
std::string FormatResults(const std::vector<JobResult>& jobs, const std::string& format,
                          const std::vector<std::string>& shown, const Objective& objective);
std::string FormatResults(const std::vector<JobResult>& jobs, const std::string& format,
                          const Objective& objective);

// One row per configuration (the jobs that differ only in their seed), best mean first: its
// parameters (`shown` in a table, every one in CSV and JSON), the seeds that scored, the mean
// score and its 95% interval over them (Student's t; none for one seed), and its best seed
// with that seed's score. The score is the jobs' scores[0], of the objective `metric`
// (common/score.h); at most `top` rows (0: all).
// Intervals are cut to `bounds` (what the score can be); a table says so, and the rule that
// ranks the rows, above its header.
std::string FormatByConfig(const std::vector<JobResult>& jobs, const std::string& format,
                           const std::vector<std::string>& shown, const Objective& metric,
                           int64_t top, const ScoreBounds& bounds = {});

// A sweep of several objectives: one row per configuration, front by front (common/score.h's
// ParetoFronts): its parameters, its front (0: non-dominated), its score under each objective,
// its seeds and status; at most `top` rows (0: all). A table says the rule above its header.
std::string FormatPareto(const std::vector<JobResult>& jobs, const std::string& format,
                         const std::vector<std::string>& shown,
                         const std::vector<Objective>& objectives, int64_t top);

std::string FormatStatus(const std::vector<SweepCounts>& sweeps);
// A search's history (common/score.h): one row per configuration with a score in the order it was
// tried, its swept parameters, its score and the best so far; table, csv or json.
std::string FormatHistory(const std::vector<JobResult>& jobs, const std::string& format,
                          const Objective& metric);
// Each swept parameter's importance (eta^2 of its marginal), most important first.
std::string FormatImportance(const std::vector<JobResult>& jobs, const std::string& format,
                             const Objective& metric);

// Sorts `jobs` by `key` (see ResultsOptions::sort: a column as the table or the CSV names it,
// final_ma100 or final_moving_average, or a parameter); scores sort best first unless ":asc"
// is given, everything else ascending unless ":desc"; jobs without a value go last.
// InvalidArgument naming the key when it is neither a column nor a parameter.
// The objective's column (and "score") sorts by the jobs' scores, best first.
Status SortResults(const std::string& key, const Objective& objective,
                   std::vector<JobResult>* jobs);

// Every episode of a sweep with its job's parameters, for pandas or R: a CSV header and rows, or
// a JSON array of flat objects.
class EpisodeExporter {
 public:
  // `metrics`: the metric names a program's episodes carry, each a CSV column `metric.NAME`
  // (JSON rows carry all of a row's metrics as an object).
  EpisodeExporter(std::ostream& out, std::string format, const std::vector<JobResult>& jobs,
                  std::vector<std::string> metrics = {});
  void Row(int64_t job_id, const EpisodeResult& row);
  void Finish();

 private:
  std::ostream& out_;
  std::string format_;
  std::vector<std::string> keys_;
  std::map<std::string, std::string> names_;  // parameter -> its column name
  std::map<int64_t, JobResult> jobs_;
  std::vector<std::string> metrics_;
  bool first_ = true;
};

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_QUERY_RESULTS_FORMAT_H_
