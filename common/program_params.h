// A sweep of a user's own program (`algorithm: program`, docs/programs.md): the name it gives
// the program, and the parameters it declares by giving them. A sweep file is data: it names a
// program, and only a worker's operator says what that name runs (`worker --program
// NAME=COMMAND`), so the name is held to a plain word that no shell or path could read as more.
// A program declares no parameters to mcsweep; each one the file gives is typed by its values.
// Pure functions; safe from any thread.
#ifndef MCSWEEP_COMMON_PROGRAM_PARAMS_H_
#define MCSWEEP_COMMON_PROGRAM_PARAMS_H_

#include <string>
#include <string_view>
#include <vector>

#include "common/params.h"
#include "common/status.h"

namespace YAML {
class Node;
}  // namespace YAML

namespace mcsweep {

// The algorithm name of a sweep whose jobs a user's program runs.
inline constexpr std::string_view kProgramAlgorithm = "program";
inline constexpr size_t kMaxProgramNameBytes = 64;
// The longest `timeout:` a sweep may give (SweepSpec::timeout_seconds): a week of silence.
inline constexpr double kMaxProgramTimeoutSeconds = 7 * 24 * 3600.0;

// OK for 1 to 64 letters, digits, '_', '.' and '-', starting with a letter or a digit; an
// InvalidArgument saying so otherwise (a path, a command, shell syntax, a space).
Status CheckProgramName(std::string_view name);

// A metric a program reports with an episode: at most kMaxProgramMetrics of them, each named by
// 1 to 64 letters, digits, '_', '.' or '-' (the worker and the coordinator both check).
inline constexpr size_t kMaxProgramMetrics = 32;
bool IsMetricName(std::string_view name);

// The same rule for a parameter's name (it becomes a key of the program's JSON): a letter or '_'
// first, then letters, digits and '_', at most 64.
Status CheckProgramParamName(std::string_view name);

// The declarations of a program sweep's parameters, from the `parameters:` mapping of `file`
// (may be null): each typed by what it is given (integers an integer, any real a real, true or
// false a flag, words a choice among them, lists of integers an integer list), unbounded, with
// its first value as its default; `episodes` first (at least 1). Errors name file, line and key.
StatusOr<std::vector<ParamSpec>> ProgramParams(const YAML::Node& parameters,
                                               const std::string& file);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_PROGRAM_PARAMS_H_
