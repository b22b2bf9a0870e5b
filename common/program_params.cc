#include "common/program_params.h"

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <limits>
#include <optional>

#include "common/text.h"
#include "common/yaml_nodes.h"

namespace mcsweep {
namespace {

bool IsWordChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

// What one value says of its parameter's type: the type, and the value as text for a choice.
struct Seen {
  Seen(ParamType t, ParamValue v) : type(t), value(std::move(v)) {}
  ParamType type;
  ParamValue value;
};

StatusOr<Seen> TypeOfScalar(const YAML::Node& node, const std::string& file,
                            const std::string& key) {
  if (!node.IsScalar())
    return Bad(file, node, key, "expected a value (a number, true, false or a word)");
  const std::string& text = node.Scalar();
  if (const auto i = ParseInt(text)) return Seen{ParamType::kInt, *i};
  if (const auto d = ParseDouble(text)) return Seen{ParamType::kDouble, *d};
  if (text == "true" || text == "false") return Seen{ParamType::kBool, text == "true"};
  if (text.empty()) return Bad(file, node, key, "an empty value");
  return Seen{ParamType::kChoice, text};
}

StatusOr<Seen> TypeOfValue(const YAML::Node& node, const std::string& file,
                           const std::string& key) {
  if (!node.IsSequence()) return TypeOfScalar(node, file, key);
  std::vector<int64_t> list;
  for (const YAML::Node& item : node) {
    const auto v = item.IsScalar() ? ParseInt(item.Scalar()) : std::nullopt;
    if (!v) return Bad(file, item, key, "a list value holds integers only");
    list.push_back(*v);
  }
  return Seen{ParamType::kIntList, list};
}

// The values a parameter's node gives: a scalar, the items of an axis or a choice, or a
// distribution's bounds or choices.
StatusOr<std::vector<Seen>> ValuesOf(const YAML::Node& node, const std::string& file,
                                     const std::string& key) {
  std::vector<Seen> out;
  if (node.IsMap() && node.size() != 1) {
    return Bad(file, node, key, "expected {uniform|log_uniform|choice: ...}");
  }
  // Constructed, never assigned: assigning a YAML::Node writes into the node it refers to.
  const YAML::Node items = node.IsMap() ? node.begin()->second : node;
  if (node.IsMap()) {
    const std::string kind = node.begin()->first.Scalar();
    if (!items.IsSequence() || items.size() == 0) {
      return Bad(file, items, key + "." + kind, "expected a non-empty list");
    }
    if (kind == "uniform" || kind == "log_uniform") {
      // A range of reals, whatever its ends look like (for integers, use choice).
      for (const YAML::Node& end : items) {
        const auto d = end.IsScalar() ? ParseDouble(end.Scalar()) : std::nullopt;
        if (!d) return Bad(file, end, key + "." + kind, "expected a number");
        out.emplace_back(ParamType::kDouble, ParamValue(*d));
      }
      return out;
    }
    if (kind != "choice") return out;  // none: the sweep file's parser names the mistake
  }
  if (!items.IsSequence()) {
    auto one = TypeOfValue(items, file, key);
    if (!one.ok()) return one.status();
    out.push_back(*one);
    return out;
  }
  for (const YAML::Node& item : items) {
    auto v = TypeOfValue(item, file, key);
    if (!v.ok()) return v.status();
    out.push_back(*v);
  }
  return out;
}

StatusOr<ParamSpec> InferParam(const std::string& name, const YAML::Node& node,
                               const std::string& file, const std::string& key) {
  auto values = ValuesOf(node, file, key);
  if (!values.ok()) return values.status();
  // An unknown distribution: the sweep file's parser says what is wrong with it.
  if (values->empty()) return DoubleParam(name, 0.0, Interval::Unbounded(), "");
  ParamType type = (*values)[0].type;
  for (const Seen& s : *values) {
    const bool numbers = (type == ParamType::kInt || type == ParamType::kDouble) &&
                         (s.type == ParamType::kInt || s.type == ParamType::kDouble);
    if (numbers) {
      if (s.type == ParamType::kDouble) type = ParamType::kDouble;
    } else if (s.type != type) {
      return Bad(file, node, key,
                 "its values mix numbers, flags, words and lists; a parameter has one type");
    }
  }
  const ParamValue& first = (*values)[0].value;
  constexpr int64_t kLo = std::numeric_limits<int64_t>::min();
  constexpr int64_t kHi = std::numeric_limits<int64_t>::max();
  const std::string help = "given by the sweep file";
  switch (type) {
    case ParamType::kInt:
      return IntParam(name, std::get<int64_t>(first), kLo, kHi, help);
    case ParamType::kDouble: {
      const auto* i = std::get_if<int64_t>(&first);
      return DoubleParam(name, i != nullptr ? static_cast<double>(*i) : std::get<double>(first),
                         Interval::Unbounded(), help);
    }
    case ParamType::kBool:
      return BoolParam(name, std::get<bool>(first), help);
    case ParamType::kChoice: {
      std::vector<std::string> choices;
      for (const Seen& s : *values) choices.push_back(std::get<std::string>(s.value));
      return ChoiceParam(name, std::get<std::string>(first), choices, help);
    }
    case ParamType::kIntList:
      return IntListParam(name, std::get<std::vector<int64_t>>(first), kLo, kHi, help);
  }
  return Bad(file, node, key, "a value of no known type");
}

}  // namespace

Status CheckProgramName(std::string_view name) {
  bool ok =
      !name.empty() && name.size() <= kMaxProgramNameBytes && IsWordChar(name[0]) && name[0] != '_';
  for (const char c : name) ok = ok && (IsWordChar(c) || c == '.' || c == '-');
  if (ok) return Status::Ok();
  return Status::InvalidArgument(
      "expected a program's name (1 to 64 letters, digits, '_', '.' or '-', a letter or digit "
      "first), not a command or a path: a worker's operator says what it runs, with mcsweep "
      "worker --program NAME=COMMAND");
}

bool IsMetricName(std::string_view name) {
  if (name.empty() || name.size() > kMaxProgramNameBytes) return false;
  for (const char c : name) {
    if (!IsWordChar(c) && c != '.' && c != '-') return false;
  }
  return true;
}

Status CheckProgramParamName(std::string_view name) {
  bool ok =
      !name.empty() && name.size() <= kMaxProgramNameBytes && !(name[0] >= '0' && name[0] <= '9');
  for (const char c : name) ok = ok && IsWordChar(c);
  if (ok) return Status::Ok();
  return Status::InvalidArgument(
      "expected a parameter name of 1 to 64 letters, digits and '_', not a digit first");
}

StatusOr<std::vector<ParamSpec>> ProgramParams(const YAML::Node& parameters,
                                               const std::string& file) {
  std::vector<ParamSpec> specs = {
      IntParam("episodes", 1, 1, 1000000000, "episodes the program runs in each job")};
  if (!parameters) return specs;
  if (!parameters.IsMap()) {
    return Bad(file, parameters, "parameters", "expected a mapping of parameter names");
  }
  for (const auto& kv : parameters) {
    const std::string name = kv.first.IsScalar() ? kv.first.Scalar() : "";
    const std::string key = "parameters." + name;
    if (name == "episodes") continue;
    if (Status s = CheckProgramParamName(name); !s.ok())
      return Bad(file, kv.first, key, s.message());
    auto spec = InferParam(name, kv.second, file, key);
    if (!spec.ok()) return spec.status();
    specs.push_back(std::move(spec).value());
  }
  return specs;
}

}  // namespace mcsweep
