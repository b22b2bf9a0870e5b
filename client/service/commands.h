// The `mcsweep` subcommands that start the service (coordinator, worker, keygen, run), each as an
// options struct filled by the command-line parser (client/main.cc) and a Run function that returns
// the process exit code: 0 success, 2 bad input (the message, naming the option or parameter, has
// gone to `err`), 1 any other failure. Kept apart from the parser so tests and other front ends can
// call the commands directly.
#ifndef MCSWEEP_CLIENT_SERVICE_COMMANDS_H_
#define MCSWEEP_CLIENT_SERVICE_COMMANDS_H_

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "client/source_options.h"

namespace mcsweep {

struct CoordinatorCommandOptions {
  std::string db = kDefaultDatabase;
  std::vector<std::string> bind;  // empty: PrivateEndpoint(), a socket only this user reaches
  int64_t max_jobs = 100000;
  int heartbeat_ms = 1000;
  int liveness = 3;
  double max_heartbeats = 1000;  // a second, from the whole fleet (0: no bound)
  int max_attempts = 3;
  double stall_seconds = 600;              // CoordinatorOptions::stall_seconds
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
  // What it offers its jobs (client/service/worker_offer.h): pinned cores by count or list, GPU
  // ids, a memory bound; 0 and "" when not given.
  int cpus = 0;
  std::string cpu_set;
  std::string gpus;
  int64_t memory_mib = 0;
};
int RunWorkerCommand(const WorkerCommandOptions& options, const std::atomic<bool>& stop,
                     std::ostream& err);

// `mcsweep keygen NAME`: writes NAME.key and NAME.pub.
int RunKeygen(const std::string& name, std::ostream& out, std::ostream& err);
struct RunOptions {
  std::string spec;
  std::string db = kDefaultDatabase;
  int threads = 0;  // 0: the machine's cores
  bool force_new = false;
  bool retry_failed = false;  // the sweep found again: its failed jobs run again from episode 0
  bool all = false;  // end with a row a job however many there are (else past 200, the best 10)
  int64_t max_jobs = 100000;
  std::vector<std::string> programs;  // "NAME=COMMAND": the user's programs its worker runs
};
int RunEmbedded(const RunOptions& options, const std::atomic<bool>& stop, std::ostream& out,
                std::ostream& err);

// Where ask and tell reach their coordinator.
struct AskTellWhere {
  std::string coordinator;  // an endpoint; empty: this user's private socket
  int timeout_ms = 10000;
  ClientKeyOptions keys;
};
// `ask SWEEP`: a job of a program's sweep taken for a loop of one's own, printed as the line a
// program gets (with its attempt, its ticket and the coordinator's timeout). Exit 1 when
// nothing is queued now (the reason on stderr).
struct AskOptions {
  int64_t sweep_id = 0;
  AskTellWhere where;
};
int RunAsk(const AskOptions& options, std::ostream& out, std::ostream& err);
// `tell JOB_FILE --episodes FILE`: the episodes (the contract's lines) of the job ask printed to
// JOB_FILE, stored as any job's; the job is done once all of them are.
struct TellOptions {
  std::string job_file;
  std::string episodes_file;
  AskTellWhere where;
};
int RunTell(const TellOptions& options, std::ostream& out, std::ostream& err);

// Where a stored sweep is changed: through a coordinator (its workers run what the change adds),
// or in this process on a database as `run` does, to the sweep's end (interrupted, the same
// command resumes it).
struct SweepChangeOptions {
  int64_t sweep_id = 0;
  std::string coordinator;  // an endpoint; empty: in this process, on `db`
  std::string db;           // default ./mcsweep.db
  int threads = 0;          // in this process: 0, the machine's cores
  int64_t max_jobs = 100000;
  std::vector<std::string> programs;  // in this process: "NAME=COMMAND"
  int timeout_ms = 10000;
  ClientKeyOptions keys;
};

// `extend SWEEP --count N`: a search given N configurations in all, as if its file had said so
// from the start.
struct ExtendOptions : SweepChangeOptions {
  int64_t count = 0;
};
int RunExtend(const ExtendOptions& options, const std::atomic<bool>& stop, std::ostream& out,
              std::ostream& err);

// `update SWEEP [--max-concurrent N] [--count N]`: a sweep's limits changed while it runs; says
// what changed.
struct UpdateOptions : SweepChangeOptions {
  std::optional<int64_t> max_concurrent;
  std::optional<int64_t> count;
};
int RunUpdate(const UpdateOptions& options, const std::atomic<bool>& stop, std::ostream& out,
              std::ostream& err);

// `retry SWEEP [--jobs ID,...]`: its failed jobs (or those named) queued again with their
// attempts renewed, from episode 0; what their failed runs had stays in job_retries.
struct RetryOptions : SweepChangeOptions {
  std::vector<int64_t> jobs;  // empty: all its failed jobs
};
int RunRetry(const RetryOptions& options, const std::atomic<bool>& stop, std::ostream& out,
             std::ostream& err);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_SERVICE_COMMANDS_H_
