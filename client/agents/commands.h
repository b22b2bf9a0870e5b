// The `mcsweep` subcommands of a sweep's stored agents (evaluate, play, export-model), each as an
// options struct filled by the command-line parser (client/main.cc) and a Run function that returns
// the process exit code: 0 success, 2 bad input (the message, naming the option or parameter, has
// gone to `err`), 1 any other failure. Kept apart from the parser so tests and other front ends can
// call the commands directly.
#ifndef MCSWEEP_CLIENT_AGENTS_COMMANDS_H_
#define MCSWEEP_CLIENT_AGENTS_COMMANDS_H_

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "client/source_options.h"

namespace mcsweep {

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
  std::string above;             // a reward: the share of seeds past it is printed; "": none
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
  std::string format;  // onnx (the default) | npz; a program's file goes as it was, none given
  std::string out;
};
int RunExportModel(const ExportModelOptions& options, std::ostream& out, std::ostream& err);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_AGENTS_COMMANDS_H_
