// The `mcsweep` command line: parses arguments with CLI11 and hands each subcommand's options to
// its Run function (commands.h). Usage errors exit 2, like bad input.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <iostream>

#include "client/commands.h"
#include "common/params.h"
#include "worker/trainer.h"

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

void AddClientKeyOptions(CLI::App* cmd, mcsweep::ClientKeyOptions* keys) {
  cmd->add_option("--curve-server-key", keys->server_key, "the coordinator's .pub (CURVE)");
  cmd->add_option("--curve-key", keys->key, "our own .key (CURVE), from mcsweep keygen");
}

// --coordinator / --db / --timeout on a query command.
void AddSourceOptions(CLI::App* cmd, mcsweep::SourceOptions* source) {
  AddClientKeyOptions(cmd, &source->keys);
  cmd->add_option("--coordinator", source->coordinator,
                  "coordinator endpoint, e.g. tcp://host:5555");
  cmd->add_option("--db", source->db, "read a results database file instead");
  cmd->add_option("--timeout-ms", source->timeout_ms, "how long to wait for the coordinator")
      ->capture_default_str();
}

// The parameter table printed under `mcsweep train --help`.
std::string TrainerParamsHelp() {
  std::string text = "\nAlgorithms and their parameters (--set key=value):\n";
  for (const mcsweep::TrainerInfo& info : mcsweep::Trainers()) {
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mcsweep: hyperparameter sweeps of Q-learning, DQN and A2C on Mountain Car"};
  app.require_subcommand(1);

  mcsweep::TrainOptions train;
  CLI::App* train_cmd = app.add_subcommand("train", "one training run, no database; CSV out");
  train_cmd->add_option("--algo", train.algo, "algorithm: qlearning, dqn or a2c")->required();
  train_cmd->add_option("--set", train.sets, "override a parameter: key=value (repeatable)");
  train_cmd->add_option("--episodes", train.episodes, "number of training episodes");
  train_cmd->add_option("--max-steps", train.max_steps, "step limit per episode");
  train_cmd->add_option("--seed", train.seed, "random seed (non-negative integer)")
      ->capture_default_str();
  train_cmd->add_option("--out", train.out, "write the CSV here instead of stdout");
  train_cmd->add_flag("--quiet", train.quiet, "no summary line on stderr");
  train_cmd->footer(TrainerParamsHelp());

  mcsweep::RolloutOptions rollout;
  CLI::App* rollout_cmd =
      app.add_subcommand("rollout", "step an environment from a state with given actions");
  rollout_cmd->add_option("--env", rollout.env, "MountainCar-v0 or MountainCarContinuous-v0")
      ->required();
  rollout_cmd->add_option("--position", rollout.position, "start position in [-1.2, 0.6]")
      ->required();
  rollout_cmd->add_option("--velocity", rollout.velocity, "start velocity in [-0.07, 0.07]")
      ->required();
  rollout_cmd->add_option("--actions", rollout.actions, "comma-separated actions, e.g. 2,2,0")
      ->required();

  mcsweep::RunOptions run;
  CLI::App* run_cmd = app.add_subcommand(
      "run", "embedded: coordinator and workers in this process; results in a database");
  run_cmd->add_option("spec", run.spec, "sweep file (YAML)")->required();
  run_cmd->add_option("--db", run.db, "results database")->capture_default_str();
  run_cmd->add_option("--threads", run.threads, "trainer threads (default: the machine's cores)");
  run_cmd->add_flag("--new", run.force_new, "store the sweep again even if it was run before");
  run_cmd->add_option("--max-jobs", run.max_jobs, "largest sweep accepted")->capture_default_str();

  mcsweep::CoordinatorCommandOptions coord;
  CLI::App* coord_cmd = app.add_subcommand("coordinator", "the long-running sweep coordinator");
  coord_cmd->add_option("--db", coord.db, "results database")->capture_default_str();
  coord_cmd->add_option("--bind", coord.bind, "endpoint(s) to listen on")->capture_default_str();
  coord_cmd->add_option("--max-jobs", coord.max_jobs, "largest sweep accepted")
      ->capture_default_str();
  coord_cmd->add_flag("--insecure", coord.insecure,
                      "allow a non-loopback --bind without authentication");
  coord_cmd->add_option("--curve-secret", coord.curve_secret,
                        "our .key from mcsweep keygen: only --curve-allow keys get in");
  coord_cmd->add_option("--curve-allow", coord.curve_allow, ".pub files of allowed peers");
  coord_cmd->add_option("--heartbeat-ms", coord.heartbeat_ms, "heartbeat interval")
      ->capture_default_str()
      ->check(CLI::Range(10, 600000));
  coord_cmd->add_option("--liveness", coord.liveness, "missed heartbeats before a worker is dead")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  coord_cmd->add_option("--max-attempts", coord.max_attempts, "attempts before a job fails")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));

  mcsweep::WorkerCommandOptions work;
  CLI::App* worker_cmd = app.add_subcommand("worker", "run jobs for a coordinator");
  worker_cmd->add_option("--connect", work.connect, "coordinator endpoint")->required();
  worker_cmd->add_option("--threads", work.threads, "trainer threads (default: the cores)");
  worker_cmd->add_option("--name", work.name, "name shown by the coordinator (default host:pid)");
  AddClientKeyOptions(worker_cmd, &work.keys);
  worker_cmd->add_option("--heartbeat-ms", work.heartbeat_ms, "heartbeat interval")
      ->capture_default_str()
      ->check(CLI::Range(10, 600000));

  mcsweep::SubmitOptions submit;
  CLI::App* submit_cmd = app.add_subcommand("submit", "submit a sweep file; prints its id");
  submit_cmd->add_option("spec", submit.spec, "sweep file (YAML)")->required();
  submit_cmd->add_option("--coordinator", submit.coordinator, "coordinator endpoint")->required();
  submit_cmd->add_flag("--new", submit.force_new, "store it again even if submitted before");
  submit_cmd->add_option("--timeout-ms", submit.timeout_ms, "how long to wait")
      ->capture_default_str();
  AddClientKeyOptions(submit_cmd, &submit.keys);

  mcsweep::SourceOptions status_source;
  int64_t status_sweep = 0;
  CLI::App* status_cmd = app.add_subcommand("status", "jobs per state and progress");
  status_cmd->add_option("sweep", status_sweep, "sweep id (default: all)");
  AddSourceOptions(status_cmd, &status_source);

  mcsweep::SourceOptions watch_source;
  int64_t watch_sweep = 0;
  CLI::App* watch_cmd = app.add_subcommand("watch", "follow a sweep until it ends");
  watch_cmd->add_option("sweep", watch_sweep, "sweep id")->required();
  AddSourceOptions(watch_cmd, &watch_source);

  mcsweep::ResultsOptions results;
  CLI::App* results_cmd = app.add_subcommand("results", "one row per job of a sweep");
  results_cmd->add_option("sweep", results.sweep_id, "sweep id")->required();
  results_cmd->add_option("--format", results.format, "table, csv or json")->capture_default_str();
  results_cmd->add_option("--where", results.where, "keep jobs whose parameter key=value");
  results_cmd->add_option("--sort", results.sort,
                          "job, seed, status, episodes, final_moving_average, best, seconds or a "
                          "parameter; KEY:asc or KEY:desc");
  results_cmd->add_option("--top", results.top, "only the first N rows");
  AddSourceOptions(results_cmd, &results.source);

  mcsweep::ExportOptions export_options;
  CLI::App* export_cmd =
      app.add_subcommand("export", "every episode with its job's parameters, for pandas or R");
  export_cmd->add_option("sweep", export_options.sweep_id, "sweep id")->required();
  export_cmd->add_flag("--episodes", export_options.episodes, "export the episodes");
  export_cmd->add_option("--format", export_options.format, "csv or json")->capture_default_str();
  AddSourceOptions(export_cmd, &export_options.source);
  export_cmd->add_option("--out", export_options.out, "write here instead of stdout");

  mcsweep::ReportCommandOptions report;
  CLI::App* report_cmd =
      app.add_subcommand("report", "a self-contained HTML report with the learning curves");
  report_cmd->add_option("sweep", report.sweep_id, "sweep id")->required();
  AddSourceOptions(report_cmd, &report.source);
  report_cmd->add_option("--out", report.out, "the HTML file to write")->capture_default_str();
  report_cmd->add_option("--window", report.window, "moving-average window")->capture_default_str();
  report_cmd->add_option("--zoom-from", report.zoom_from,
                         "also plot the moving averages from this episode on");
  report_cmd
      ->add_option("--max-curves", report.max_curves,
                   "configurations drawn per plot, the best by final score")
      ->capture_default_str();
  report_cmd->add_option("--facet-by", report.facet_by,
                         "a set of curves per value of this swept parameter, or none "
                         "(default: the first of two or more, when it has at most 10 values)");

  mcsweep::SourceOptions cancel_source;
  int64_t cancel_sweep = 0;
  CLI::App* cancel_cmd = app.add_subcommand("cancel", "cancel a sweep's queued and running jobs");
  cancel_cmd->add_option("sweep", cancel_sweep, "sweep id")->required();
  cancel_cmd->add_option("--coordinator", cancel_source.coordinator, "coordinator endpoint")
      ->required();
  cancel_cmd->add_option("--timeout-ms", cancel_source.timeout_ms, "how long to wait")
      ->capture_default_str();
  AddClientKeyOptions(cancel_cmd, &cancel_source.keys);

  std::string keygen_name;
  CLI::App* keygen_cmd =
      app.add_subcommand("keygen", "make a CURVE key pair: NAME.key (secret) and NAME.pub");
  keygen_cmd->add_option("name", keygen_name, "file name without extension")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  if (train_cmd->parsed()) return mcsweep::RunTrain(train, std::cout, std::cerr);
  if (rollout_cmd->parsed()) return mcsweep::RunRollout(rollout, std::cout, std::cerr);
  if (keygen_cmd->parsed()) return mcsweep::RunKeygen(keygen_name, std::cout, std::cerr);
  InstallSignalHandlers();
  // Service logs go to stderr, so stdout stays for results (and the bound endpoint).
  spdlog::set_default_logger(spdlog::stderr_color_mt("mcsweep"));
  if (run_cmd->parsed()) spdlog::set_level(spdlog::level::warn);
  if (run_cmd->parsed()) return mcsweep::RunEmbedded(run, g_stop, std::cout, std::cerr);
  if (coord_cmd->parsed()) {
    return mcsweep::RunCoordinatorCommand(coord, g_stop, std::cout, std::cerr);
  }
  if (worker_cmd->parsed()) return mcsweep::RunWorkerCommand(work, g_stop, std::cerr);
  if (submit_cmd->parsed()) return mcsweep::RunSubmit(submit, std::cout, std::cerr);
  if (status_cmd->parsed()) {
    return mcsweep::RunStatus(status_source, status_sweep, std::cout, std::cerr);
  }
  if (watch_cmd->parsed()) {
    return mcsweep::RunWatch(watch_source, watch_sweep, g_stop, std::cout, std::cerr);
  }
  if (results_cmd->parsed()) return mcsweep::RunResults(results, std::cout, std::cerr);
  if (report_cmd->parsed()) return mcsweep::RunReport(report, std::cout, std::cerr);
  if (export_cmd->parsed()) return mcsweep::RunExport(export_options, std::cout, std::cerr);
  if (cancel_cmd->parsed()) {
    return mcsweep::RunCancel(cancel_source, cancel_sweep, std::cout, std::cerr);
  }
  return 2;
}
