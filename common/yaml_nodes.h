// Reading a sweep file's YAML nodes into checked values, with messages that say where: the file,
// the node's line and its key ("sweep.yaml:7: parameters.alpha: expected ..."). Shared by the
// sweep file's parser and its program parameters' inference. Pure functions; safe from any thread.
#ifndef MCSWEEP_COMMON_YAML_NODES_H_
#define MCSWEEP_COMMON_YAML_NODES_H_

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <string>

#include "common/status.h"

namespace mcsweep {

// Where a node sits, for messages: "sweep.yaml:7" (the file alone when the node has no mark).
std::string Where(const std::string& file, const YAML::Node& node);

// InvalidArgument "file:line: key: what".
Status Bad(const std::string& file, const YAML::Node& node, const std::string& key,
           const std::string& what);

// A non-empty sequence whose first item is a sequence.
bool IsListOfLists(const YAML::Node& node);

// An integer scalar in [lo, hi].
StatusOr<int64_t> IntFromNode(const YAML::Node& node, const std::string& file,
                              const std::string& key, int64_t lo, int64_t hi);

// A non-empty scalar.
StatusOr<std::string> StringFromNode(const YAML::Node& node, const std::string& file,
                                     const std::string& key);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_YAML_NODES_H_
