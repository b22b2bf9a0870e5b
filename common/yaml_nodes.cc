#include "common/yaml_nodes.h"

#include "common/text.h"

namespace mcsweep {

std::string Where(const std::string& file, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return file;
  return file + ":" + std::to_string(mark.line + 1);
}

Status Bad(const std::string& file, const YAML::Node& node, const std::string& key,
           const std::string& what) {
  return Status::InvalidArgument(Where(file, node) + ": " + key + ": " + what);
}

bool IsListOfLists(const YAML::Node& node) {
  return node.IsSequence() && node.size() > 0 && node[0].IsSequence();
}

StatusOr<int64_t> IntFromNode(const YAML::Node& node, const std::string& file,
                              const std::string& key, int64_t lo, int64_t hi) {
  const auto v = node.IsScalar() ? ParseInt(node.Scalar()) : std::nullopt;
  if (!v || *v < lo || *v > hi) {
    return Bad(file, node, key,
               "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" +
                   (node.IsScalar() ? ", got '" + node.Scalar() + "'" : ""));
  }
  return *v;
}

StatusOr<std::string> StringFromNode(const YAML::Node& node, const std::string& file,
                                     const std::string& key) {
  if (!node.IsScalar() || node.Scalar().empty()) return Bad(file, node, key, "expected a string");
  return node.Scalar();
}

}  // namespace mcsweep
