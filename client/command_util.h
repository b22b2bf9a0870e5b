// What the command implementations share: the failure line and exit code, reading a sweep file,
// the registered algorithms' parameters, the default thread count, and a coordinator's Error
// reply as a Status. Pure helpers, safe from any thread.
#ifndef MCSWEEP_CLIENT_COMMAND_UTIL_H_
#define MCSWEEP_CLIENT_COMMAND_UTIL_H_

#include <functional>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"
#include "common/sweep_expansion.h"
#include "common/sweep_spec.h"
#include "proto/mcsweep.pb.h"

namespace mcsweep {

// Writes "mcsweep COMMAND: message" to `err` and returns the status's exit code.
int Fail(std::ostream& err, std::string_view command, const Status& status);

// The text of the sweep file at `path`; InvalidArgument naming it when it cannot be read.
StatusOr<std::string> ReadSpec(const std::string& path);

// OK when `path` names nothing yet or a regular file, the only things an --out replaces;
// InvalidArgument naming `option` for a device, a directory, a link or an empty path.
Status CheckOutPath(const std::string& path, std::string_view option);

// A command's text output: to `out` when `path` is empty, else into the file `path` (an --out,
// checked by CheckOutPath) with its name on `out`. Returns the exit code, the error on `err`.
int WriteOutput(const std::string& text, const std::string& path, std::string_view command,
                std::ostream& out, std::ostream& err);

// A --seed's value: a non-negative integer, read exactly (no clamping); InvalidArgument naming
// it otherwise.
StatusOr<uint64_t> ParseSeedOption(const std::string& text);

// `given`, or when it is empty ./mcsweep.db (where `mcsweep run` writes) if it is there;
// InvalidArgument otherwise, naming what to give instead (`instead`: "--db FILE").
StatusOr<std::string> DatabaseOrDefault(const std::string& given, std::string_view instead);

// Every built-in algorithm's environment, by name, for checking workers' claims.
std::map<std::string, std::string> RegisteredEnvironments();

// What a job of each built-in algorithm would cost, checked against the limit for one job
// (kMaxJobBytes): the check sweeps are validated with.
JobCheck RegisteredJobCheck();

// `--program NAME=COMMAND` options as the worker takes them: by name, the command. Each NAME a
// program's name (common/program_params.h), given once; each COMMAND 1 to 4096 bytes.
StatusOr<std::map<std::string, std::string>> ParsePrograms(const std::vector<std::string>& given);
// `given`, or when it is empty this user's own coordinator on this machine (PrivateEndpoint: a
// coordinator started with no --bind); Unavailable when that directory cannot be used.
StatusOr<std::string> EndpointOrPrivate(const std::string& given);
// This user's own coordinator's endpoint when one is listening there now (a connection to its
// socket is taken, not merely a file left by one that died); nullopt otherwise.
std::optional<std::string> ListeningPrivateCoordinator();

// `requested` when positive, else the machine's cores (at least 1).
int DefaultThreads(int requested);

// A coordinator's Error reply as a Status: bad requests and unknown ids are bad input (exit 2).
Status FromWireError(const wire::Error& e);
// What a submit's reply says of the history its search starts from (start_from:), as "; ..."
// to follow its line; "" when it starts from none.
std::string WarmStartNote(const wire::SubmitReply& r);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_COMMAND_UTIL_H_
