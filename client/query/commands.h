// The `mcsweep` subcommands that query and control sweeps (submit, status, watch, results, best,
// replay, export, report, cancel, dashboard), each as an options struct filled by the command-line
// parser (client/main.cc) and a Run function that returns the process exit code: 0 success, 2 bad
// input (the message, naming the option or parameter, has gone to `err`), 1 any other failure. Kept
// apart from the parser so tests and other front ends can call the commands directly.
#ifndef MCSWEEP_CLIENT_QUERY_COMMANDS_H_
#define MCSWEEP_CLIENT_QUERY_COMMANDS_H_

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "client/agent_view/model_size.h"
#include "client/source_options.h"

namespace mcsweep {

class DashboardServer;

struct SubmitOptions {
  std::string spec;
  std::string coordinator;
  bool force_new = false;
  int timeout_ms = 10000;
  ClientKeyOptions keys;
};

int RunSubmit(const SubmitOptions& options, std::ostream& out, std::ostream& err);

int RunStatus(const SourceOptions& source, int64_t sweep_id, std::ostream& out, std::ostream& err);
int RunWatch(const SourceOptions& source, int64_t sweep_id, const std::atomic<bool>& stop,
             std::ostream& out, std::ostream& err);

struct ResultsOptions {
  SourceOptions source;
  int64_t sweep_id = 0;
  std::string format = "table";    // table | csv | json
  std::vector<std::string> where;  // "key=value": parameter filters, all must hold
  std::string sort;                // a column the output shows (job, seed, status, episodes,
                                   // final_ma100, best, eval, seconds) or a parameter; ":asc" /
                                   // ":desc" to choose
  int64_t top = 0;                 // 0: all rows
  bool history = false;            // one row per configuration: score and best so far
  bool importance = false;         // one row per swept parameter: its importance
  bool by_config = false;          // one row per configuration: mean and interval over seeds
  bool lineage = false;            // PBT: one row per member and generation
  bool pareto = false;             // several objectives: one row per configuration, by front
  // What ranks them: auto (the sweep's objective), reward, eval, steps or a program's metric,
  // each optionally with :min or :max (client/query/ranking.h).
  std::string metric = "auto";
};
int RunResults(const ResultsOptions& options, std::ostream& out, std::ostream& err);

// `best [SWEEP]`: the best configuration (common/score.h) as a sweep file that trains it again
// (yaml), or the train command of its best seed (train).
struct BestOptions {
  SourceOptions source;
  int64_t sweep_id = 0;         // 0: the latest
  std::string format = "yaml";  // yaml | train
  std::string metric = "auto";  // as results --metric
  // The N-th best configuration (1-based; 0: the best); under several objectives, the N-th of
  // the Pareto front, which `best` lists without it.
  int64_t pick = 0;
  std::string out;  // default stdout
};
int RunBest(const BestOptions& options, std::ostream& out, std::ostream& err);

// `replay JOB`: a PBT member's line (the parameters it trained with, generation by generation,
// from the states it descends from) as a sweep file of schedules that trains it from scratch.
struct ReplayOptions {
  std::string db;  // default ./mcsweep.db
  int64_t job_id = 0;
  std::string out;  // default stdout
};
int RunReplay(const ReplayOptions& options, std::ostream& out, std::ostream& err);

struct ExportOptions {
  SourceOptions source;
  int64_t sweep_id = 0;
  bool episodes = true;        // the episodes: all there is to export (--episodes accepted)
  std::string format = "csv";  // csv | json
  std::string out;             // default stdout
};
int RunExport(const ExportOptions& options, std::ostream& out, std::ostream& err);

struct ReportCommandOptions {
  SourceOptions source;
  int64_t sweep_id = 0;
  std::string out = "report.html";
  int window = 100;
  int64_t zoom_from = -1;
  int max_curves = 10;
  std::string facet_by;
  // Episodes kept from the first pass over the runs (see RunReport); beyond, only drawn runs'.
  size_t keep_rows = 2'000'000;
};
int RunReport(const ReportCommandOptions& options, std::ostream& out, std::ostream& err);

int RunCancel(const SourceOptions& source, int64_t sweep_id, std::ostream& out, std::ostream& err);

struct DashboardCommandOptions {
  std::string db;                         // required
  std::string listen = "127.0.0.1:8080";  // HOST:PORT
  std::string token_file;                 // required off loopback
  ModelSizeFn model_size;                 // see DashboardOptions::model_size
};
// Serves until `stop`; prints the page's address on `out` once bound.
int RunDashboard(const DashboardCommandOptions& options, const std::atomic<bool>& stop,
                 std::ostream& out, std::ostream& err);
// The dashboard on `db`, bound to `listen` (with the token in `token_file`, if given), its
// address printed on `out`; for `dashboard` and (`coordinator`: its option names in messages)
// `coordinator --http`.
StatusOr<std::unique_ptr<DashboardServer>> OpenDashboard(const std::string& db,
                                                         const std::string& listen,
                                                         const std::string& token_file,
                                                         std::ostream& out, bool coordinator,
                                                         const ModelSizeFn& model_size = nullptr);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_QUERY_COMMANDS_H_
