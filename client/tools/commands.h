// The `mcsweep` subcommands of one run (train, rollout, verify), each as an options struct filled
// by the command-line parser (client/main.cc) and a Run function that returns the process exit
// code: 0 success, 2 bad input (the message, naming the option or parameter, has gone to `err`), 1
// any other failure. Kept apart from the parser so tests and other front ends can call the commands
// directly.
#ifndef MCSWEEP_CLIENT_TOOLS_COMMANDS_H_
#define MCSWEEP_CLIENT_TOOLS_COMMANDS_H_

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mcsweep {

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

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_TOOLS_COMMANDS_H_
