// Bounds on a YAML text checked before yaml-cpp builds any node of it: what the parser would
// otherwise take on trust. Pure functions; safe from any thread.
#ifndef MCSWEEP_COMMON_YAML_GUARD_H_
#define MCSWEEP_COMMON_YAML_GUARD_H_

#include <cstdint>
#include <string>

#include "common/status.h"

namespace mcsweep {

// InvalidArgument naming `file` and the line of the first byte that is not UTF-8 text (or is a
// NUL), OK otherwise.
Status CheckUtf8(const std::string& text, const std::string& file);

// Walks the text's parse events and refuses, with file, line and key, an alias inside the node it
// names (a cycle every later walk would follow) and aliases that expand the text past
// `max_nodes` nodes (the "billion laughs"). Throws YAML::Exception on a syntax error.
Status CheckAliases(const std::string& text, const std::string& file, int64_t max_nodes);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_YAML_GUARD_H_
