// The `mcsweep` command line: parses arguments with CLI11 and hands each subcommand's options to
// its Run function (commands.h). Usage errors exit 2, like bad input.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <csignal>
#include <functional>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "client/agents/commands.h"
#include "client/query/commands.h"
#include "client/service/commands.h"
#include "client/tools/commands.h"
#include "common/algorithms/registry.h"
#include "common/params.h"
#include "common/sweep_spec.h"
#include "common/text.h"
#include "common/transport.h"

namespace {

std::atomic<bool> g_stop{false};

extern "C" void OnSignal(int) { g_stop.store(true); }

void InstallSignalHandlers() {
  struct sigaction sa = {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// Bounds every option is checked against before use (a bad one exits 2 naming it).
const CLI::Range kThreads(1, 1024);  // not given: the machine's cores
const CLI::Range kTimeoutMs(1, 3'600'000);
const CLI::Range kMaxJobs(1, 10'000'000);
const CLI::Validator kText(
    [](std::string& v) {
      return v.empty()         ? std::string("must not be empty")
             : v.size() > 1024 ? std::string("at most 1,024 characters")
                               : std::string();
    },
    "");
// [lo, hi] and a number: CLI::Range alone lets NaN through (every comparison with it is false).
CLI::Validator FiniteRange(double lo, double hi) {
  return CLI::Validator(
             [](std::string& v) {
               const std::optional<double> d = mcsweep::ParseDouble(v);
               return d && std::isfinite(*d) ? std::string() : "expected a number, got " + v;
             },
             "") &
         CLI::Range(lo, hi);
}
const CLI::Validator kName(
    [](std::string& v) {
      if (v.size() > 100) return std::string("at most 100 characters");
      for (const char c : v) {
        if (static_cast<unsigned char>(c) < 0x20) return std::string("no control characters");
      }
      return std::string();
    },
    "");

// tcp://HOST:PORT, ipc://PATH or inproc://NAME; a --bind may also take port *.
CLI::Validator EndpointValidator(bool bind) {
  return CLI::Validator(
      [bind](std::string& v) {
        const mcsweep::Status s = mcsweep::CheckEndpoint(v, bind);
        return s.ok() ? std::string() : s.message();
      },
      "");
}
const CLI::Validator kEndpoint = EndpointValidator(false);
const CLI::Validator kBindEndpoint = EndpointValidator(true);

// Listed last, in a group of their own: most runs need none.
constexpr const char* kCurveGroup = "CURVE keys (for a coordinator started with --curve-secret)";

void AddClientKeyOptions(CLI::App* cmd, mcsweep::ClientKeyOptions* keys) {
  cmd->add_option("--curve-server-key", keys->server_key, "the coordinator's .pub")
      ->group(kCurveGroup);
  cmd->add_option("--curve-key", keys->key, "our own .key, from mcsweep keygen")
      ->group(kCurveGroup);
}

// --coordinator / --db / --timeout on a query command, after the command's own options.
void AddSourceOptions(CLI::App* cmd, mcsweep::SourceOptions* source) {
  constexpr const char* kWhere =
      "Where from (neither: ./mcsweep.db, the file mcsweep run writes, if it is there)";
  cmd->add_option("--coordinator", source->coordinator,
                  "a running coordinator's endpoint, e.g. tcp://host:5555")
      ->check(kEndpoint)
      ->group(kWhere);
  cmd->add_option("--db", source->db, "a results database file")->check(kText)->group(kWhere);
  cmd->add_option("--timeout-ms", source->timeout_ms, "how long to wait for the coordinator")
      ->capture_default_str()
      ->check(kTimeoutMs)
      ->group(kWhere);
  AddClientKeyOptions(cmd, &source->keys);
}

// The parameter table printed under `mcsweep train --help`.
std::string TrainerParamsHelp() {
  std::string text = "\nAlgorithms and their parameters (--set key=value):\n";
  for (const mcsweep::AlgorithmSpec& info : mcsweep::Algorithms()) {
    text += "  " + info.name + " on " + info.environment + ": " + info.summary + "\n";
    for (const mcsweep::ParamSpec& p : info.params) {
      std::string line = "    " + p.name;
      line.resize(std::max<size_t>(line.size() + 1, 22), ' ');
      line += "default " + mcsweep::FormatParamValue(p.default_value) + "; " + p.Allowed() + "; " +
              p.help + "\n";
      text += line;
    }
  }
  return text;
}

// A subcommand: its parser and what runs when it was given. Service commands log to stderr
// and stop on SIGINT or SIGTERM.
struct Command {
  CLI::App* app;
  std::function<int()> run;
  bool service = true;
};

// Every subcommand's options, filled by the parser.
struct Options {
  mcsweep::TrainOptions train;
  mcsweep::RolloutOptions rollout;
  mcsweep::RunOptions run;
  mcsweep::ExtendOptions extend;
  mcsweep::UpdateOptions update;
  mcsweep::RetryOptions retry;
  mcsweep::AskOptions ask;
  mcsweep::TellOptions tell;
  int64_t update_max_concurrent = 0, update_count = 0;
  mcsweep::CoordinatorCommandOptions coordinator;
  mcsweep::WorkerCommandOptions worker;
  mcsweep::SubmitOptions submit;
  mcsweep::SourceOptions status, watch, cancel;
  int64_t status_sweep = 0, watch_sweep = 0, cancel_sweep = 0;
  mcsweep::ResultsOptions results;
  mcsweep::BestOptions best;
  mcsweep::ReplayOptions replay;
  mcsweep::ExportOptions export_options;
  mcsweep::ReportCommandOptions report;
  mcsweep::DashboardCommandOptions dashboard;
  std::string keygen_name;
  mcsweep::EvaluateOptions evaluate;
  mcsweep::PlayOptions play;
  mcsweep::ExportModelOptions export_model;
  mcsweep::VerifyOptions verify;
};

Command TrainCommand(CLI::App& app, mcsweep::TrainOptions& o) {
  CLI::App* cmd = app.add_subcommand("train", "one training run, no database; CSV out");
  cmd->add_option("--algo", o.algo, "algorithm: qlearning, dqn or a2c")->required();
  cmd->add_option("--set", o.sets, "override a parameter: key=value (repeatable)");
  cmd->add_option("--episodes", o.episodes, "number of training episodes")->type_name("INT");
  cmd->add_option("--max-steps", o.max_steps, "step limit per episode")->type_name("INT");
  cmd->add_option("--seed", o.seed, "random seed (non-negative integer)")
      ->type_name("INT")
      ->capture_default_str();
  cmd->add_option("--out", o.out, "write the CSV here instead of stdout");
  cmd->add_flag("--quiet", o.quiet, "no summary line on stderr");
  cmd->footer(
      "Example: mcsweep train --algo qlearning --episodes 500 --set alpha=0.25 --out run.csv\n" +
      TrainerParamsHelp());
  return {cmd, [&o] { return mcsweep::RunTrain(o, std::cout, std::cerr); }, false};
}

Command RolloutCommand(CLI::App& app, mcsweep::RolloutOptions& o) {
  CLI::App* cmd =
      app.add_subcommand("rollout", "step an environment from a state with given actions");
  cmd->add_option("--env", o.env, "MountainCar-v0 or MountainCarContinuous-v0")->required();
  cmd->add_option("--position", o.position, "start position in [-1.2, 0.6]")->required();
  cmd->add_option("--velocity", o.velocity, "start velocity in [-0.07, 0.07]")->required();
  cmd->add_option("--actions", o.actions, "comma-separated actions, e.g. 2,2,0")->required();
  cmd->footer(
      "Example: mcsweep rollout --env MountainCar-v0 --position -0.5 --velocity 0 --actions 2,2,2");
  return {cmd, [&o] { return mcsweep::RunRollout(o, std::cout, std::cerr); }, false};
}

Command RunCommand(CLI::App& app, mcsweep::RunOptions& o) {
  CLI::App* cmd = app.add_subcommand(
      "run", "embedded: coordinator and workers in this process; results in a database");
  cmd->add_option("spec", o.spec, "sweep file (YAML)")->required();
  cmd->add_option("--db", o.db, "results database")->capture_default_str()->check(kText);
  cmd->add_option("--threads", o.threads,
                  "trainer threads (default: the CPUs this process may use)")
      ->check(kThreads);
  cmd->add_flag("--new", o.force_new, "store the sweep again even if it was run before");
  cmd->add_flag("--retry-failed", o.retry_failed,
                "the sweep run before: its failed jobs run again from episode 0");
  cmd->add_flag("--all", o.all,
                "end with a row for every job (a sweep of more than 200 ends with its 10 best "
                "configurations)");
  cmd->footer(
      "Example: mcsweep run deploy/sweeps/qlearning-alpha.yaml, then mcsweep results 1\n"
      "Run it again to resume it; Ctrl-C stops it with everything stored kept.");
  cmd->add_option("--max-jobs", o.max_jobs, "largest sweep accepted")
      ->capture_default_str()
      ->check(kMaxJobs);
  cmd->add_option("--program", o.programs,
                  "NAME=COMMAND: what runs the program a sweep file names (algorithm: program, "
                  "program: NAME), under /bin/sh -c; repeatable (docs/programs.md)");
  return {cmd, [&o] {
            spdlog::set_level(spdlog::level::warn);  // the progress bar says what goes on
            return mcsweep::RunEmbedded(o, g_stop, std::cout, std::cerr);
          }};
}

Command CoordinatorCommand(CLI::App& app, mcsweep::CoordinatorCommandOptions& o) {
  CLI::App* cmd = app.add_subcommand("coordinator", "the long-running sweep coordinator");
  cmd->add_option("--db", o.db, "results database")->capture_default_str()->check(kText);
  cmd->add_option("--bind", o.bind,
                  "endpoint(s) to listen on (default: a socket in a directory only this user "
                  "may enter, which this user's workers and clients find with no options)")
      ->check(kBindEndpoint);
  cmd->add_option("--max-jobs", o.max_jobs, "largest sweep accepted")
      ->capture_default_str()
      ->check(kMaxJobs);
  cmd->add_flag("--insecure", o.insecure, "allow a non-loopback --bind without authentication");
  cmd->add_option("--curve-secret", o.curve_secret,
                  "our .key from mcsweep keygen: only the keys below get in");
  cmd->add_option("--curve-workers", o.curve_workers,
                  ".pub files of the workers (they run jobs and nothing else)");
  cmd->add_option("--curve-clients", o.curve_clients,
                  ".pub files of the clients (submit, status, results, cancel, report)");
  cmd->add_option("--curve-allow", o.curve_allow, "no longer taken: keys are given by role")
      ->group("");
  cmd->add_option("--heartbeat-ms", o.heartbeat_ms, "heartbeat interval")
      ->capture_default_str()
      ->check(CLI::Range(10, 600000));
  cmd->add_option("--liveness", o.liveness, "missed heartbeats before a worker is dead")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--max-heartbeats", o.max_heartbeats,
                  "heartbeats a second from the whole fleet: a larger fleet is asked to beat "
                  "less often than --heartbeat-ms, and is judged by that (0: no bound)")
      ->capture_default_str()
      ->check(FiniteRange(0.0, 1e7));
  cmd->add_option("--max-attempts", o.max_attempts, "attempts before a job fails")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--stall-seconds", o.stall_seconds,
                  "a running job that sends nothing for longer than this and 10x its longest gap "
                  "so far is a stall, retried as a failure (0: never)")
      ->capture_default_str()
      ->check(FiniteRange(0.0, 30.0 * 86400));
  cmd->add_option("--http", o.http,
                  "also serve the dashboard (read-only) on HOST:PORT, e.g. 127.0.0.1:8080");
  cmd->add_option("--http-token-file", o.http_token_file,
                  "the dashboard's token file (required for an --http off loopback)");
  cmd->footer(
      "Example: mcsweep coordinator --db sweeps.db, then mcsweep worker and mcsweep submit "
      "SWEEP.yaml as the same user on this machine; across machines --bind tcp://0.0.0.0:5555 with "
      "keys (mcsweep keygen) and mcsweep worker --connect tcp://HOST:5555 on each");
  return {cmd, [&o] { return mcsweep::RunCoordinatorCommand(o, g_stop, std::cout, std::cerr); }};
}

Command WorkerCommand(CLI::App& app, mcsweep::WorkerCommandOptions& o) {
  CLI::App* cmd = app.add_subcommand("worker", "run jobs for a coordinator");
  cmd->add_option("--connect", o.connect,
                  "coordinator endpoint, e.g. tcp://host:5555 (default: this user's coordinator "
                  "on this machine, started with no --bind)")
      ->check(kEndpoint);
  cmd->add_option("--threads", o.threads,
                  "trainer threads (default: the CPUs this process may use)")
      ->check(kThreads);
  cmd->add_option("--name", o.name, "name shown by the coordinator (default host:pid)")
      ->check(kName);
  cmd->add_option("--cpus", o.cpus,
                  "CPUs it offers its jobs: the first N cores it may run on, each job pinned to "
                  "as many as its sweep's resources: ask (default: --threads, none pinned)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--cpu-set", o.cpu_set, "the cores it offers, as a list: 0-3,8 (pinned)")
      ->check(kText);
  cmd->add_option("--gpus", o.gpus,
                  "GPU ids it offers, each to one job at a time (CUDA_VISIBLE_DEVICES): 0,1,2,3")
      ->check(kText);
  cmd->add_option("--memory-mib", o.memory_mib,
                  "MiB its jobs may hold in all, each as its resources.memory_mib asks (default: "
                  "no bound)")
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 34));
  cmd->add_option("--max-job-memory", o.max_job_mib,
                  "MiB one job may need here; a job needing more fails, the worker goes on "
                  "(default: the memory free when the job starts)")
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 30));
  cmd->add_option("--checkpoint-seconds", o.checkpoint_seconds,
                  "send a running job's state this often, to resume from if this worker is lost "
                  "(0: never)")
      ->capture_default_str()
      ->check(FiniteRange(0.0, 86400.0));
  cmd->add_option("--exit-when-idle", o.exit_when_idle,
                  "leave (exit 0) after this many seconds without a job, everything sent "
                  "acknowledged: a batch job ends when the sweeps do (default: never)")
      ->check(FiniteRange(0.0, 7.0 * 86400));
  cmd->add_option("--program", o.programs,
                  "NAME=COMMAND: this worker runs the sweeps' jobs of program NAME with COMMAND, "
                  "under /bin/sh -c; repeatable (docs/programs.md)");
  cmd->add_option("--work-dir", o.work_dir,
                  "where program jobs get their directories (default: a new one under $TMPDIR)")
      ->check(kText);
  cmd->add_option("--program-max-processes", o.program_max_processes,
                  "the most processes one program job may be at once, what it starts included "
                  "(where a pids cgroup can be made; 0: no bound)")
      ->capture_default_str()
      ->check(CLI::Range(int64_t{0}, int64_t{1000000}));
  cmd->add_option("--program-max-output-mib", o.program_max_output_mib,
                  "the most MiB one program job may write to its stdout in any second; more "
                  "fails the job (a flood)")
      ->capture_default_str()
      ->check(CLI::Range(int64_t{1}, int64_t{4096}));
  AddClientKeyOptions(cmd, &o.keys);
  cmd->add_option("--heartbeat-ms", o.heartbeat_ms, "heartbeat interval")
      ->capture_default_str()
      ->check(CLI::Range(10, 600000));
  cmd->footer(
      "Example: mcsweep worker --connect tcp://coordinator-host:5555 (it waits for the "
      "coordinator, and runs one job per thread until stopped)");
  return {cmd, [&o] { return mcsweep::RunWorkerCommand(o, g_stop, std::cerr); }};
}

Command SubmitCommand(CLI::App& app, mcsweep::SubmitOptions& o) {
  CLI::App* cmd = app.add_subcommand("submit", "submit a sweep file; prints its id");
  cmd->add_option("spec", o.spec, "sweep file (YAML)")->required();
  cmd->add_option("--coordinator", o.coordinator,
                  "coordinator endpoint, e.g. tcp://host:5555 (default: this user's coordinator "
                  "on this machine, started with no --bind)")
      ->check(kEndpoint);
  cmd->add_flag("--new", o.force_new, "store it again even if submitted before");
  cmd->add_option("--timeout-ms", o.timeout_ms, "how long to wait")
      ->capture_default_str()
      ->check(kTimeoutMs);
  AddClientKeyOptions(cmd, &o.keys);
  cmd->footer(
      "Example: mcsweep submit deploy/sweeps/qlearning-alpha.yaml --coordinator "
      "tcp://127.0.0.1:5555 (prints the sweep's id; the same sweep again prints the same id)");
  return {cmd, [&o] { return mcsweep::RunSubmit(o, std::cout, std::cerr); }};
}

// extend's and update's options: the sweep, and where it is changed.
void AddChangeOptions(CLI::App* cmd, mcsweep::SweepChangeOptions& o) {
  cmd->add_option("sweep", o.sweep_id, "sweep id")
      ->required()
      ->check(CLI::Range(int64_t{1}, INT64_MAX));
  cmd->add_option("--coordinator", o.coordinator,
                  "a coordinator's endpoint: its workers run the new jobs (default: in this "
                  "process, on --db, to the sweep's end)")
      ->check(kEndpoint);
  cmd->add_option("--db", o.db, "in this process: the results database (default ./mcsweep.db)")
      ->check(kText);
  cmd->add_option("--threads", o.threads, "in this process: trainer threads")->check(kThreads);
  cmd->add_option("--max-jobs", o.max_jobs, "largest sweep accepted")
      ->capture_default_str()
      ->check(kMaxJobs);
  cmd->add_option("--program", o.programs, "in this process: NAME=COMMAND, as run takes it");
  cmd->add_option("--timeout-ms", o.timeout_ms, "how long to wait for a coordinator")
      ->capture_default_str()
      ->check(kTimeoutMs);
  AddClientKeyOptions(cmd, &o.keys);
}

Command ExtendCommand(CLI::App& app, mcsweep::ExtendOptions& o) {
  CLI::App* cmd = app.add_subcommand(
      "extend", "a random or TPE search given more configurations, as if its file said so");
  AddChangeOptions(cmd, o);
  cmd->add_option("--count", o.count, "its configurations in all (more than it has)")
      ->required()
      ->check(CLI::Range(int64_t{1}, int64_t{100000000}));
  cmd->footer(
      "Example: mcsweep extend 1 --count 64 (sweep 1 of ./mcsweep.db, to 64 configurations, run "
      "here); the database is the one a sweep of count 64 from the start gives. Interrupted, the "
      "same command resumes it.");
  return {cmd, [&o] {
            spdlog::set_level(spdlog::level::warn);
            return mcsweep::RunExtend(o, g_stop, std::cout, std::cerr);
          }};
}

// ask's and tell's coordinator.
void AddAskTellOptions(CLI::App* cmd, mcsweep::AskTellWhere& o) {
  cmd->add_option("--coordinator", o.coordinator,
                  "the coordinator's endpoint (default: this user's private socket)")
      ->check(kEndpoint);
  cmd->add_option("--timeout-ms", o.timeout_ms, "how long to wait for it")
      ->capture_default_str()
      ->check(kTimeoutMs);
  AddClientKeyOptions(cmd, &o.keys);
}

std::vector<Command> AskTellCommands(CLI::App& app, Options& o) {
  CLI::App* ask = app.add_subcommand("ask", "a job of a program's sweep for a loop of your own");
  ask->add_option("sweep", o.ask.sweep_id, "sweep id")
      ->required()
      ->check(CLI::Range(int64_t{1}, INT64_MAX));
  AddAskTellOptions(ask, o.ask.where);
  ask->footer(
      "Example: mcsweep ask 1 > job.json (the line a program gets, with the ticket tell shows; "
      "exit 1 when nothing is queued now)");
  CLI::App* tell = app.add_subcommand("tell", "the episodes of a job ask gave");
  tell->add_option("job", o.tell.job_file, "the file ask's line was written to")
      ->required()
      ->check(kText);
  tell->add_option("--episodes", o.tell.episodes_file,
                   "its episodes, a line each as a program prints them")
      ->required()
      ->check(kText);
  AddAskTellOptions(tell, o.tell.where);
  tell->footer(
      "Example: mcsweep tell job.json --episodes episodes.jsonl (stored as any job's; the job is "
      "done once all its episodes are)");
  return {{ask, [&o] { return mcsweep::RunAsk(o.ask, std::cout, std::cerr); }, false},
          {tell, [&o] { return mcsweep::RunTell(o.tell, std::cout, std::cerr); }, false}};
}

Command UpdateCommand(CLI::App& app, Options& all) {
  mcsweep::UpdateOptions& o = all.update;
  CLI::App* cmd = app.add_subcommand("update", "a running sweep's limits changed");
  AddChangeOptions(cmd, o);
  CLI::Option* limit = cmd->add_option("--max-concurrent", all.update_max_concurrent,
                                       "its jobs running at once at most (0: no limit)")
                           ->check(CLI::Range(int64_t{0}, mcsweep::kMaxConcurrentLimit));
  CLI::Option* count = cmd->add_option("--count", all.update_count,
                                       "a search's configurations in all, as extend gives it")
                           ->check(CLI::Range(int64_t{1}, int64_t{100000000}));
  cmd->footer(
      "Example: mcsweep update 1 --max-concurrent 4 --coordinator tcp://HOST:5555 (from the next "
      "dispatch on, at most 4 of sweep 1's jobs run at once; it says what changed)");
  return {cmd, [&all, &o, limit, count] {
            spdlog::set_level(spdlog::level::warn);
            if (limit->count() > 0) o.max_concurrent = all.update_max_concurrent;
            if (count->count() > 0) o.count = all.update_count;
            return mcsweep::RunUpdate(o, g_stop, std::cout, std::cerr);
          }};
}

Command RetryCommand(CLI::App& app, mcsweep::RetryOptions& o) {
  CLI::App* cmd = app.add_subcommand("retry", "a sweep's failed jobs run again from episode 0");
  AddChangeOptions(cmd, o);
  cmd->add_option("--jobs", o.jobs, "only these jobs (default: all its failed ones)")
      ->delimiter(',')
      ->check(CLI::Range(int64_t{1}, INT64_MAX));
  cmd->footer(
      "Example: mcsweep retry 1 --program quadratic=\"sh $PWD/fixed.sh\" (sweep 1 of "
      "./mcsweep.db: its failed jobs queued again with their attempts renewed and run here; what "
      "their failed runs had stays in the job_retries table)");
  return {cmd, [&o] {
            spdlog::set_level(spdlog::level::warn);
            return mcsweep::RunRetry(o, g_stop, std::cout, std::cerr);
          }};
}

// status, watch and cancel: a sweep id and where to ask.
std::vector<Command> ProgressCommands(CLI::App& app, Options& o) {
  CLI::App* status = app.add_subcommand("status", "jobs per state and progress");
  status->add_option("sweep", o.status_sweep, "sweep id (default: all)");
  AddSourceOptions(status, &o.status);
  status->footer("Example: mcsweep status 1 (from ./mcsweep.db), or --coordinator tcp://HOST:5555");
  CLI::App* watch = app.add_subcommand("watch", "follow a sweep until it ends");
  watch->add_option("sweep", o.watch_sweep, "sweep id")->required();
  AddSourceOptions(watch, &o.watch);
  watch->footer(
      "Example: mcsweep watch 1 --coordinator tcp://127.0.0.1:5555 (Ctrl-C to stop "
      "watching; the sweep goes on)");
  CLI::App* cancel = app.add_subcommand("cancel", "cancel a sweep's queued and running jobs");
  cancel->add_option("sweep", o.cancel_sweep, "sweep id")->required();
  cancel
      ->add_option("--coordinator", o.cancel.coordinator,
                   "coordinator endpoint, e.g. tcp://host:5555 (default: this user's "
                   "coordinator on this machine)")
      ->check(kEndpoint);
  cancel->add_option("--timeout-ms", o.cancel.timeout_ms, "how long to wait")
      ->capture_default_str()
      ->check(kTimeoutMs);
  AddClientKeyOptions(cancel, &o.cancel.keys);
  cancel->footer(
      "Example: mcsweep cancel 1 --coordinator tcp://127.0.0.1:5555 (submit the file "
      "again to resume it)");
  return {
      {status, [&o] { return mcsweep::RunStatus(o.status, o.status_sweep, std::cout, std::cerr); }},
      {watch,
       [&o] { return mcsweep::RunWatch(o.watch, o.watch_sweep, g_stop, std::cout, std::cerr); }},
      {cancel, [&o] { return mcsweep::RunCancel(o.cancel, o.cancel_sweep, std::cout, std::cerr); }},
  };
}

Command ResultsCommand(CLI::App& app, mcsweep::ResultsOptions& o) {
  CLI::App* cmd = app.add_subcommand("results", "one row per job of a sweep");
  cmd->add_option("sweep", o.sweep_id, "sweep id (default: the latest)");
  cmd->add_option("--format", o.format, "table, csv or json")->capture_default_str();
  cmd->add_option("--where", o.where, "keep jobs whose parameter (or seed) key=value")
      ->check(kText);
  cmd->add_option("--sort", o.sort,
                  "a column (job, seed, status, episodes, final_ma100, best, eval, seconds) or a "
                  "parameter; KEY:asc or KEY:desc (scores sort best first by default)")
      ->check(kText);
  cmd->add_option("--top", o.top, "only the first N rows")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--history", o.history,
                "one row per configuration in the order tried: its score and the best so far");
  cmd->add_flag("--importance", o.importance,
                "one row per swept parameter: the share of the scores' variance it explains");
  cmd->add_flag("--by-config", o.by_config,
                "one row per configuration, best first: the mean score over its seeds, its 95% "
                "interval, the seeds counted and the best seed");
  cmd->add_flag("--lineage", o.lineage,
                "population-based training: one row per member and generation, the member whose "
                "state it took, its score and parameters (from a database)");
  cmd->add_flag("--pareto", o.pareto,
                "several objectives: one row per configuration, front by front, with its score "
                "under each");
  cmd->add_option("--metric", o.metric,
                  "what --by-config, --history and --importance rank by: auto (the sweep's "
                  "objective), reward, eval, steps or a program's metric, each optionally "
                  "with :min or :max")
      ->check(kText)
      ->capture_default_str();
  AddSourceOptions(cmd, &o.source);
  cmd->footer(
      "Examples: mcsweep results 1 --sort final_ma100 --top 5\n"
      "          mcsweep results 1 --by-config --format csv > configs.csv\n"
      "          mcsweep results 1 --where gamma=0.99 --db sweeps.db");
  return {cmd, [&o] { return mcsweep::RunResults(o, std::cout, std::cerr); }};
}

Command BestCommand(CLI::App& app, mcsweep::BestOptions& o) {
  CLI::App* cmd = app.add_subcommand(
      "best", "the best configuration as a sweep file that trains it again, bit for bit");
  cmd->add_option("sweep", o.sweep_id, "sweep id (default: the latest)");
  cmd->add_option("--format", o.format,
                  "yaml (a sweep file: every parameter fixed, its seeds) or train (the train "
                  "command of its best seed)")
      ->check(CLI::IsMember({"yaml", "train"}))
      ->capture_default_str();
  cmd->add_option("--metric", o.metric, "what ranks the configurations, as results --metric")
      ->check(kText)
      ->capture_default_str();
  cmd->add_option("--pick", o.pick,
                  "the N-th best configuration instead (1: the best); with several objectives, "
                  "the N-th of the Pareto front, which best lists without it")
      ->check(CLI::Range(int64_t{1}, int64_t{1000000}));
  cmd->add_option("--out", o.out, "write the file here instead of stdout")->check(kText);
  AddSourceOptions(cmd, &o.source);
  cmd->footer("Example: mcsweep best 1 --out best.yaml && mcsweep run best.yaml --db again.db");
  return {cmd, [&o] { return mcsweep::RunBest(o, std::cout, std::cerr); }};
}

Command ReplayCommand(CLI::App& app, mcsweep::ReplayOptions& o) {
  CLI::App* cmd = app.add_subcommand(
      "replay", "a PBT member as a sweep file of schedules that trains it again from scratch");
  cmd->add_option("job", o.job_id, "job id")->required();
  cmd->add_option("--db", o.db, "the results database (default ./mcsweep.db)")->check(kText);
  cmd->add_option("--out", o.out, "write the file here instead of stdout")->check(kText);
  cmd->footer(
      "Example: mcsweep replay 12 --out member.yaml && mcsweep run member.yaml --db "
      "again.db");
  return {cmd, [&o] { return mcsweep::RunReplay(o, std::cout, std::cerr); }, false};
}

Command ExportCommand(CLI::App& app, mcsweep::ExportOptions& o) {
  CLI::App* cmd =
      app.add_subcommand("export", "every episode with its job's parameters, for pandas or R");
  cmd->add_option("sweep", o.sweep_id, "sweep id")->required();
  // Episodes are what there is to export; the flag stays for the scripts that give it.
  cmd->add_flag("--episodes", o.episodes, "the episodes (the default: what export writes)");
  cmd->add_option("--format", o.format, "csv or json")->capture_default_str();
  AddSourceOptions(cmd, &o.source);
  cmd->add_option("--out", o.out, "write here instead of stdout");
  cmd->footer(
      "Example: mcsweep export 1 --out episodes.csv, then pandas.read_csv(\"episodes.csv\")");
  return {cmd, [&o] { return mcsweep::RunExport(o, std::cout, std::cerr); }};
}

Command ReportCommand(CLI::App& app, mcsweep::ReportCommandOptions& o) {
  CLI::App* cmd =
      app.add_subcommand("report", "a self-contained HTML report with the learning curves");
  cmd->add_option("sweep", o.sweep_id, "sweep id")->required();
  AddSourceOptions(cmd, &o.source);
  cmd->add_option("--out", o.out, "the HTML file to write")->capture_default_str();
  cmd->add_option("--window", o.window, "moving-average window")
      ->capture_default_str()
      ->check(CLI::Range(1, 1'000'000));
  cmd->add_option("--zoom-from", o.zoom_from, "also plot the moving averages from this episode on")
      ->check(CLI::Range(int64_t{0}, int64_t{1'000'000'000'000}));
  cmd->add_option("--max-curves", o.max_curves,
                  "configurations drawn per plot, the best by their score")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--facet-by", o.facet_by,
                  "a set of curves per value of this swept parameter, or none "
                  "(default: the first of two or more, when it has at most 10 values)");
  cmd->footer("Example: mcsweep report 1 --out report.html (one file: open it in a browser)");
  return {cmd, [&o] { return mcsweep::RunReport(o, std::cout, std::cerr); }};
}

Command DashboardCommand(CLI::App& app, mcsweep::DashboardCommandOptions& o) {
  CLI::App* cmd = app.add_subcommand(
      "dashboard", "a live page of a results database's sweeps, served over HTTP (read-only)");
  cmd->add_option("--db", o.db, "the results database (read while sweeps run)")->required();
  cmd->add_option("--listen", o.listen, "HOST:PORT to serve on; port 0 picks a free one")
      ->capture_default_str();
  cmd->add_option("--token-file", o.token_file,
                  "a file holding a secret of 16+ characters that every request must carry "
                  "(required off loopback)");
  cmd->footer("Example: mcsweep dashboard --db mcsweep.db, then open http://127.0.0.1:8080/");
  o.model_size = mcsweep::TrainedModelSize;  // this binary links the trainers
  return {cmd, [&o] { return mcsweep::RunDashboard(o, g_stop, std::cout, std::cerr); }};
}

Command KeygenCommand(CLI::App& app, std::string& name) {
  CLI::App* cmd =
      app.add_subcommand("keygen", "make a CURVE key pair: NAME.key (secret) and NAME.pub");
  cmd->add_option("name", name, "file name without extension")->required();
  cmd->footer(
      "Example: mcsweep keygen coordinator; mcsweep keygen worker1 (give out the .pub files)");
  return {cmd, [&name] { return mcsweep::RunKeygen(name, std::cout, std::cerr); }, false};
}

Command EvaluateCommand(CLI::App& app, mcsweep::EvaluateOptions& o) {
  CLI::App* cmd = app.add_subcommand(
      "evaluate", "a sweep's stored agents on start states of new seeds, without exploration");
  cmd->add_option("sweep", o.sweep_id, "sweep id")->required();
  cmd->add_option("--jobs", o.jobs, "these jobs: ids and ranges, e.g. 3,5-7")->check(kText);
  cmd->add_option("--top", o.top, "the jobs of the K best configurations with stored models")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seeds", o.seeds, "the seeds A-B whose start states the agents drive from")
      ->required()
      ->check(kText);
  cmd->add_option("--episodes", o.episodes, "episodes per seed")->capture_default_str();
  cmd->add_option("--max-steps", o.max_steps,
                  "step limit per episode (default Gymnasium's: 200, 999 for the continuous car)");
  cmd->add_option("--threads", o.threads, "threads (default: the machine's cores)")
      ->check(CLI::Range(1, 256));
  cmd->add_option("--above", o.above,
                  "also print the share of (job, seed) means above this reward, e.g. a "
                  "benchmark's figure")
      ->check(kText);
  cmd->add_option("--format", o.format, "table, csv or json")->capture_default_str();
  cmd->add_option("--db", o.db, "the results database (default ./mcsweep.db)")->check(kText);
  cmd->footer("Example: mcsweep evaluate 1 --top 3 --seeds 1000-1019 --episodes 10");
  return {cmd, [&o] { return mcsweep::RunEvaluate(o, std::cout, std::cerr); }, false};
}

Command PlayCommand(CLI::App& app, mcsweep::PlayOptions& o) {
  CLI::App* cmd = app.add_subcommand("play", "one episode of a stored agent, as CSV or a page");
  cmd->add_option("job", o.job_id, "job id")->required();
  cmd->add_option("--seed", o.seed, "start where this seed's first episode starts (default 0)")
      ->type_name("INT")
      ->check(kText);
  cmd->add_option("--position", o.position, "or start here: position in [-1.2, 0.6]")->check(kText);
  cmd->add_option("--velocity", o.velocity, "and velocity in [-0.07, 0.07]")->check(kText);
  cmd->add_option("--max-steps", o.max_steps,
                  "step limit (default Gymnasium's: 200, 999 for the continuous car)");
  cmd->add_option("--format", o.format,
                  "csv (one row per step), html (an animated page) or json (the page's data)")
      ->capture_default_str();
  cmd->add_option("--out", o.out, "write here instead of stdout")->check(kText);
  cmd->add_option("--db", o.db, "the results database (default ./mcsweep.db)")->check(kText);
  cmd->footer("Example: mcsweep play 5 --seed 1000 --format html --out episode.html");
  return {cmd, [&o] { return mcsweep::RunPlay(o, std::cout, std::cerr); }, false};
}

Command VerifyCommand(CLI::App& app, mcsweep::VerifyOptions& o) {
  CLI::App* cmd = app.add_subcommand(
      "verify", "run a stored job again here; say whether every stored episode comes again");
  cmd->add_option("job", o.job_id, "job id")->required();
  cmd->add_option("--db", o.db, "the results database (default ./mcsweep.db)")->check(kText);
  cmd->add_option("--program", o.programs,
                  "NAME=COMMAND: what runs the job's program (a program's sweep); repeatable");
  cmd->footer(
      "Exit 0 when the run again gave every stored episode, equal; 1 naming the first "
      "that differs.\nExample: mcsweep verify 12 --program "
      "cartpole=\"python3 $PWD/cartpole.py\"");
  return {cmd, [&o] { return mcsweep::RunVerify(o, std::cout, std::cerr); }, false};
}

Command ExportModelCommand(CLI::App& app, mcsweep::ExportModelOptions& o) {
  CLI::App* cmd = app.add_subcommand("export-model", "a stored agent as ONNX or npz");
  cmd->add_option("job", o.job_id, "job id")->required();
  cmd->add_option("--format", o.format,
                  "onnx (DQN, A2C; the default) or npz (every built-in model); a program's agent "
                  "is its own file, written back as it was, with no --format");
  cmd->add_option("--out", o.out, "the file to write")->required()->check(kText);
  cmd->add_option("--db", o.db, "the results database (default ./mcsweep.db)")->check(kText);
  cmd->footer("Example: mcsweep export-model 5 --format onnx --out agent.onnx");
  return {cmd, [&o] { return mcsweep::RunExportModel(o, std::cout, std::cerr); }, false};
}

std::vector<Command> DeclareCommands(CLI::App& app, Options& o) {
  std::vector<Command> commands = {
      TrainCommand(app, o.train),   RolloutCommand(app, o.rollout),
      RunCommand(app, o.run),       CoordinatorCommand(app, o.coordinator),
      WorkerCommand(app, o.worker), SubmitCommand(app, o.submit),
      ExtendCommand(app, o.extend), UpdateCommand(app, o),
      RetryCommand(app, o.retry),
  };
  for (Command& c : ProgressCommands(app, o)) commands.push_back(std::move(c));
  for (Command& c : AskTellCommands(app, o)) commands.push_back(std::move(c));
  commands.push_back(ResultsCommand(app, o.results));
  commands.push_back(BestCommand(app, o.best));
  commands.push_back(ReplayCommand(app, o.replay));
  commands.push_back(ExportCommand(app, o.export_options));
  commands.push_back(ReportCommand(app, o.report));
  commands.push_back(DashboardCommand(app, o.dashboard));
  commands.push_back(KeygenCommand(app, o.keygen_name));
  commands.push_back(EvaluateCommand(app, o.evaluate));
  commands.push_back(PlayCommand(app, o.play));
  commands.push_back(ExportModelCommand(app, o.export_model));
  commands.push_back(VerifyCommand(app, o.verify));
  return commands;
}

}  // namespace

int main(int argc, char** argv) {
  // Named here, so usage lines say "mcsweep", not the path the binary was started by.
  CLI::App app{"mcsweep: hyperparameter sweeps of Q-learning, DQN and A2C on Mountain Car",
               "mcsweep"};
  app.set_version_flag("--version", "mcsweep " MCSWEEP_VERSION);
  app.require_subcommand(1);
  Options options;
  const std::vector<Command> commands = DeclareCommands(app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  for (const Command& c : commands) {
    if (!c.app->parsed()) continue;
    if (c.service) {
      InstallSignalHandlers();
      // Service logs go to stderr, so stdout stays for results (and the bound endpoint).
      spdlog::set_default_logger(spdlog::stderr_color_mt("mcsweep"));
    }
    return c.run();
  }
  return 2;
}
