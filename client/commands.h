// The `mcsweep` subcommands, each as an options struct filled by the command-line parser
// (main.cc) and a Run function that returns the process exit code: 0 success, 2 bad input (the
// message, naming the option or parameter, has gone to `err`), 1 any other failure.
//
// Kept apart from the parser so tests and other front ends can call the commands directly.
#ifndef MCSWEEP_CLIENT_COMMANDS_H_
#define MCSWEEP_CLIENT_COMMANDS_H_

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "client/agents/model_size.h"
#include "common/transport.h"

namespace mcsweep {

class DashboardServer;

struct TrainOptions {
  std::string algo;
  std::vector<std::string> sets;  // "key=value"
  std::optional<std::string> episodes;
  std::optional<std::string> max_steps;
  std::string seed = "0";
  std::string out;     // empty: CSV to stdout
  bool quiet = false;  // no summary line
};

int RunTrain(const TrainOptions& options, std::ostream& out, std::ostream& err);

// `verify JOB`: the stored job run again here; 0 when every stored episode comes again equal.
struct VerifyOptions {
  std::string db;  // default ./mcsweep.db
  int64_t job_id = 0;
  std::vector<std::string> programs;  // "NAME=COMMAND", for a program's job
};
int RunVerify(const VerifyOptions& options, std::ostream& out, std::ostream& err);

struct RolloutOptions {
  std::string env;
  std::string position;
  std::string velocity;
  std::string actions;  // "a,b,..."
};

int RunRollout(const RolloutOptions& options, std::ostream& out, std::ostream& err);

// CURVE key files on the command line of a worker or client.
struct ClientKeyOptions {
  std::string server_key;  // the coordinator's .pub
  std::string key;         // our .key
};
// The ClientSecurity those files give (disabled when none is named); InvalidArgument naming the
// option when one is missing or unreadable.
StatusOr<ClientSecurity> LoadClientSecurity(const ClientKeyOptions& options);

// The database `mcsweep run` and `mcsweep coordinator` write when not told otherwise, and the
// query commands read when given neither --coordinator nor --db.
inline constexpr const char* kDefaultDatabase = "mcsweep.db";

// Where status and results come from: a running coordinator or a database file.
struct SourceOptions {
  std::string coordinator;  // endpoint
  std::string db;           // path
  int timeout_ms = 5000;
  ClientKeyOptions keys;
};

struct CoordinatorCommandOptions {
  std::string db = kDefaultDatabase;
  std::vector<std::string> bind;  // empty: PrivateEndpoint(), a socket only this user reaches
  int64_t max_jobs = 100000;
  int heartbeat_ms = 1000;
  int liveness = 3;
  int max_attempts = 3;
  double stall_seconds = 600;  // CoordinatorOptions::stall_seconds
  bool insecure = false;                   // allow binding off loopback without authentication
  std::string curve_secret;                // our .key: turns CURVE on
  std::vector<std::string> curve_workers;  // .pub files of the workers let in (they run jobs)
  std::vector<std::string> curve_clients;  // .pub files of the clients (submit and query)
  std::vector<std::string> curve_allow;    // no longer taken: the keys are given by role
  std::string http;                        // HOST:PORT: also serve the dashboard there
  std::string http_token_file;             // its token (required off loopback)
};
int RunCoordinatorCommand(const CoordinatorCommandOptions& options, const std::atomic<bool>& stop,
                          std::ostream& out, std::ostream& err);

struct WorkerCommandOptions {
  std::string connect;
  int threads = 0;  // 0: the machine's cores
  std::string name;
  int64_t max_job_mib = 0;         // 0: the memory free when a job starts
  double checkpoint_seconds = 30;  // 0: never
  double exit_when_idle = 0;       // > 0: leave after this many seconds without a job
  int heartbeat_ms = 1000;
  ClientKeyOptions keys;
  std::vector<std::string> programs;  // "NAME=COMMAND": the user's programs it runs
  std::string work_dir;               // where program jobs' directories go; "": under $TMPDIR
  int64_t program_max_processes = 512;
  int64_t program_max_output_mib = 64;  // per second
};
int RunWorkerCommand(const WorkerCommandOptions& options, const std::atomic<bool>& stop,
                     std::ostream& err);

struct SubmitOptions {
  std::string spec;
  std::string coordinator;
  bool force_new = false;
  int timeout_ms = 10000;
  ClientKeyOptions keys;
};

// `mcsweep keygen NAME`: writes NAME.key and NAME.pub.
int RunKeygen(const std::string& name, std::ostream& out, std::ostream& err);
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
  std::string out;              // default stdout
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

struct RunOptions {
  std::string spec;
  std::string db = kDefaultDatabase;
  int threads = 0;  // 0: the machine's cores
  bool force_new = false;
  int64_t max_jobs = 100000;
  std::vector<std::string> programs;  // "NAME=COMMAND": the user's programs its worker runs
};
int RunEmbedded(const RunOptions& options, const std::atomic<bool>& stop, std::ostream& out,
                std::ostream& err);

// The agent commands read a database file (the models are there), ./mcsweep.db by default.
struct EvaluateOptions {
  std::string db;
  int64_t sweep_id = 0;
  std::string jobs;              // "3,5-7"; empty: every job with a stored model (or --top)
  int64_t top = 0;               // the best K configurations with stored models; 0: all
  std::string seeds;             // "A-B": the seeds whose start states are driven from
  int64_t episodes = 10;         // per seed
  int64_t max_steps = 0;         // 0: Gymnasium's limit (200; 999 for the continuous car)
  int threads = 0;               // 0: the machine's cores
  std::string format = "table";  // table | csv | json
};
int RunEvaluate(const EvaluateOptions& options, std::ostream& out, std::ostream& err);

struct PlayOptions {
  std::string db;
  int64_t job_id = 0;
  std::string seed;                // the start state of this seed's first episode; "": seed 0's
  std::string position, velocity;  // or this start state
  int64_t max_steps = 0;           // 0: Gymnasium's limit
  std::string format = "csv";      // csv | html
  std::string out;                 // default stdout
};
int RunPlay(const PlayOptions& options, std::ostream& out, std::ostream& err);

struct ExportModelOptions {
  std::string db;
  int64_t job_id = 0;
  std::string format = "onnx";  // onnx | npz
  std::string out;
};
int RunExportModel(const ExportModelOptions& options, std::ostream& out, std::ostream& err);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_COMMANDS_H_
