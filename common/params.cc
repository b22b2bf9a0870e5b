#include "common/params.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <optional>

#include "common/text.h"

namespace mcsweep {
namespace {

const char* TypeWord(ParamType type) {
  switch (type) {
    case ParamType::kInt:
      return "an integer";
    case ParamType::kDouble:
      return "a real number";
    case ParamType::kBool:
      return "true or false";
    case ParamType::kChoice:
      return "one of";
    case ParamType::kIntList:
      return "a list of integers";
  }
  std::abort();
}

std::string Bound(const ParamSpec& spec, double v) {
  const bool integral = spec.type == ParamType::kInt || spec.type == ParamType::kIntList;
  return integral ? std::to_string(static_cast<int64_t>(v)) : FormatDouble(v);
}

std::string RangeText(const ParamSpec& spec) {
  const Interval& r = spec.range;
  const bool has_lo = std::isfinite(r.lo);
  const bool has_hi = std::isfinite(r.hi);
  if (has_lo && has_hi) {
    return std::string(r.lo_open ? "(" : "[") + Bound(spec, r.lo) + ", " + Bound(spec, r.hi) +
           (r.hi_open ? ")" : "]");
  }
  if (has_lo) return std::string(r.lo_open ? "> " : ">= ") + Bound(spec, r.lo);
  if (has_hi) return std::string(r.hi_open ? "< " : "<= ") + Bound(spec, r.hi);
  return "";
}

bool InRange(const ParamSpec& spec, double v) { return spec.range.Contains(v); }

// What was expected and what came; the caller names the parameter (see params.h).
Status BadValue(const ParamSpec& spec, const std::string& got) {
  return Status::InvalidArgument("expected " + spec.Allowed() + ", got " + got);
}

// A visitor from lambdas, one per alternative.
template <typename... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <typename... F>
Overloaded(F...) -> Overloaded<F...>;

const char* ValueKind(const ParamValue& value) {
  return std::visit(
      Overloaded{[](int64_t) { return "an integer"; }, [](double) { return "a real number"; },
                 [](bool) { return "a boolean"; }, [](const std::string&) { return "a string"; },
                 [](const std::vector<int64_t>&) { return "a list"; }},
      value);
}

nlohmann::json ToJsonValue(const ParamValue& value) {
  return std::visit([](const auto& v) { return nlohmann::json(v); }, value);
}

// A JSON value as a ParamValue of the type it reads as; nullopt for objects, nulls and lists
// of anything but integers.
std::optional<ParamValue> FromJsonValue(const nlohmann::json& j) {
  if (j.is_boolean()) return ParamValue(j.get<bool>());
  if (j.is_number_integer()) {
    if (j.is_number_unsigned() && j.get<uint64_t>() > static_cast<uint64_t>(INT64_MAX)) {
      return std::nullopt;
    }
    return ParamValue(j.get<int64_t>());
  }
  if (j.is_number_float()) return ParamValue(j.get<double>());
  if (j.is_string()) return ParamValue(j.get<std::string>());
  if (!j.is_array()) return std::nullopt;
  std::vector<int64_t> list;
  for (const nlohmann::json& e : j) {
    if (!e.is_number_integer() ||
        (e.is_number_unsigned() && e.get<uint64_t>() > static_cast<uint64_t>(INT64_MAX))) {
      return std::nullopt;
    }
    list.push_back(e.get<int64_t>());
  }
  return ParamValue(std::move(list));
}

}  // namespace

std::string ParamSpec::Allowed() const {
  std::string out = TypeWord(type);
  if (type == ParamType::kChoice) {
    out += " ";
    for (size_t i = 0; i < choices.size(); ++i) out += (i ? ", " : "") + choices[i];
    return out;
  }
  const std::string range = RangeText(*this);
  if (range.empty()) return out;
  if (type == ParamType::kIntList) return out + ", each " + range;
  return out + (range[0] == '(' || range[0] == '[' ? " in " : " ") + range;
}

ParamSpec DoubleParam(std::string name, double default_value, Interval range, std::string help) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::kDouble;
  s.default_value = default_value;
  s.range = range;
  s.help = std::move(help);
  return s;
}

ParamSpec IntParam(std::string name, int64_t default_value, int64_t lo, int64_t hi,
                   std::string help) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::kInt;
  s.default_value = default_value;
  s.range = Interval::Closed(static_cast<double>(lo), static_cast<double>(hi));
  s.help = std::move(help);
  return s;
}

ParamSpec BoolParam(std::string name, bool default_value, std::string help) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::kBool;
  s.default_value = default_value;
  s.help = std::move(help);
  return s;
}

ParamSpec ChoiceParam(std::string name, std::string default_value, std::vector<std::string> choices,
                      std::string help) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::kChoice;
  s.default_value = std::move(default_value);
  s.choices = std::move(choices);
  s.help = std::move(help);
  return s;
}

ParamSpec IntListParam(std::string name, std::vector<int64_t> default_value, int64_t lo, int64_t hi,
                       std::string help) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::kIntList;
  s.default_value = std::move(default_value);
  s.range = Interval::Closed(static_cast<double>(lo), static_cast<double>(hi));
  s.help = std::move(help);
  return s;
}

std::string FormatParamValue(const ParamValue& value) {
  return std::visit(Overloaded{[](int64_t v) { return std::to_string(v); },
                               [](double v) { return FormatDouble(v); },
                               [](bool v) { return std::string(v ? "true" : "false"); },
                               [](const std::string& v) { return v; },
                               [](const std::vector<int64_t>& list) {
                                 std::string out = "[";
                                 for (size_t i = 0; i < list.size(); ++i) {
                                   out += (i ? ", " : "") + std::to_string(list[i]);
                                 }
                                 return out + "]";
                               }},
                    value);
}

StatusOr<ParamValue> CheckParamValue(const ParamSpec& spec, const ParamValue& value) {
  switch (spec.type) {
    case ParamType::kInt: {
      const auto* v = std::get_if<int64_t>(&value);
      if (v == nullptr) return BadValue(spec, ValueKind(value));
      if (!InRange(spec, static_cast<double>(*v))) return BadValue(spec, std::to_string(*v));
      return value;
    }
    case ParamType::kDouble: {
      // An integer is taken for a real ("alpha: 1").
      double v;
      if (const auto* i = std::get_if<int64_t>(&value)) {
        v = static_cast<double>(*i);
      } else if (const auto* d = std::get_if<double>(&value)) {
        v = *d;
      } else {
        return BadValue(spec, ValueKind(value));
      }
      if (!std::isfinite(v) || !InRange(spec, v)) return BadValue(spec, FormatDouble(v));
      return ParamValue(v);
    }
    case ParamType::kBool:
      if (!std::holds_alternative<bool>(value)) return BadValue(spec, ValueKind(value));
      return value;
    case ParamType::kChoice: {
      const auto* v = std::get_if<std::string>(&value);
      if (v == nullptr) return BadValue(spec, ValueKind(value));
      if (std::find(spec.choices.begin(), spec.choices.end(), *v) == spec.choices.end()) {
        return BadValue(spec, "'" + *v + "'");
      }
      return value;
    }
    case ParamType::kIntList: {
      const auto* list = std::get_if<std::vector<int64_t>>(&value);
      if (list == nullptr) return BadValue(spec, ValueKind(value));
      if (list->empty()) return BadValue(spec, "an empty list");
      for (const int64_t v : *list) {
        if (!InRange(spec, static_cast<double>(v))) return BadValue(spec, FormatParamValue(value));
      }
      return value;
    }
  }
  std::abort();
}

StatusOr<ParamValue> ParseParamValue(const ParamSpec& spec, std::string_view raw) {
  const std::string_view text = Trim(raw);
  const std::string shown = "'" + std::string(text) + "'";
  switch (spec.type) {
    case ParamType::kInt: {
      const auto v = ParseInt(text);
      if (!v) return BadValue(spec, shown);
      return CheckParamValue(spec, *v);
    }
    case ParamType::kDouble: {
      const auto v = ParseDouble(text);
      if (!v) return BadValue(spec, shown);
      return CheckParamValue(spec, *v);
    }
    case ParamType::kBool: {
      if (text == "true" || text == "1" || text == "yes") return ParamValue(true);
      if (text == "false" || text == "0" || text == "no") return ParamValue(false);
      return BadValue(spec, shown);
    }
    case ParamType::kChoice:
      return CheckParamValue(spec, std::string(text));
    case ParamType::kIntList: {
      std::string_view body = text;
      if (!body.empty() && body.front() == '[') {
        if (body.back() != ']') return BadValue(spec, shown);
        body = body.substr(1, body.size() - 2);
      }
      std::vector<int64_t> list;
      if (!Trim(body).empty()) {
        for (const std::string& field : Split(body, ',')) {
          const auto v = ParseInt(field);
          if (!v) return BadValue(spec, shown);
          list.push_back(*v);
        }
      }
      return CheckParamValue(spec, list);
    }
  }
  std::abort();
}

const ParamSet::Values& ParamSet::values() const {
  static const Values kNone;
  return values_ ? *values_ : kNone;
}

ParamSet::Values* ParamSet::Mutable() {
  if (!values_) {
    values_ = std::make_shared<Values>();
  } else if (values_.use_count() > 1) {
    values_ = std::make_shared<Values>(*values_);
  }
  return values_.get();
}

const ParamValue& ParamSet::Get(std::string_view name) const {
  const auto it = values().find(std::string(name));
  if (it == values().end()) std::abort();  // a trainer asked for a parameter it did not declare
  return it->second;
}

int64_t ParamSet::Int(std::string_view name) const { return std::get<int64_t>(Get(name)); }
double ParamSet::Double(std::string_view name) const { return std::get<double>(Get(name)); }
bool ParamSet::Bool(std::string_view name) const { return std::get<bool>(Get(name)); }
const std::string& ParamSet::Choice(std::string_view name) const {
  return std::get<std::string>(Get(name));
}
const std::vector<int64_t>& ParamSet::IntList(std::string_view name) const {
  return std::get<std::vector<int64_t>>(Get(name));
}

std::string ParamSet::ToJson() const {
  nlohmann::json out = nlohmann::json::object();  // a sorted map, as values_
  for (const auto& [name, value] : values()) out[name] = ToJsonValue(value);
  return out.dump();
}

const ParamSpec* FindParamSpec(const std::vector<ParamSpec>& specs, std::string_view name) {
  for (const ParamSpec& spec : specs) {
    if (spec.name == name) return &spec;
  }
  return nullptr;
}

StatusOr<ParamSet> ResolveParams(const std::string& owner, const std::vector<ParamSpec>& specs,
                                 const std::vector<std::pair<std::string, ParamValue>>& overrides) {
  ParamSet set;
  for (const ParamSpec& spec : specs) set.Set(spec.name, spec.default_value);
  for (const auto& [name, value] : overrides) {
    const ParamSpec* spec = FindParamSpec(specs, name);
    if (spec == nullptr) {
      std::string known;
      for (const ParamSpec& s : specs) known += (known.empty() ? "" : ", ") + s.name;
      return Status::InvalidArgument("unknown parameter '" + name + "' for " + owner +
                                     "; known: " + known);
    }
    auto checked = CheckParamValue(*spec, value);
    if (!checked.ok()) return checked.status().WithContext("parameter '" + name + "'");
    set.Set(name, std::move(checked).value());
  }
  return set;
}

StatusOr<ParamSet> ParamSetFromJson(const std::string& owner, const std::vector<ParamSpec>& specs,
                                    std::string_view json) {
  const auto bad = [&] {
    return Status::InvalidArgument("malformed parameter JSON: " + std::string(json.substr(0, 200)));
  };
  const nlohmann::json parsed = nlohmann::json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (!parsed.is_object()) return bad();
  std::vector<std::pair<std::string, ParamValue>> values;
  for (const auto& [key, value] : parsed.items()) {
    auto v = FromJsonValue(value);
    if (!v) return bad();
    values.emplace_back(key, std::move(*v));
  }
  return ResolveParams(owner, specs, values);
}

namespace {

// The fields of the last text this thread read: a sweep's jobs come seeds innermost, so a
// million jobs' parameters are a thousand texts each read many times in a row.
const std::vector<std::pair<std::string, std::string>>& LastFields(std::string_view json) {
  thread_local std::string last;
  thread_local std::vector<std::pair<std::string, std::string>> fields;
  thread_local bool read = false;
  if (read && json == last) return fields;
  fields.clear();
  last.assign(json);
  read = true;
  const nlohmann::json parsed = nlohmann::json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (!parsed.is_object()) return fields;
  for (const auto& [key, value] : parsed.items()) {
    fields.emplace_back(key, value.is_string() ? value.get<std::string>() : value.dump());
  }
  return fields;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> ParamFields(std::string_view json) {
  return LastFields(json);
}

std::string ParamText(std::string_view json, std::string_view key) {
  for (const auto& [k, v] : LastFields(json)) {
    if (k == key) return v;
  }
  return "";
}

StatusOr<std::pair<std::string, std::string>> SplitAssignment(std::string_view text) {
  const size_t eq = text.find('=');
  if (eq == std::string_view::npos || Trim(text.substr(0, eq)).empty()) {
    return Status::InvalidArgument("expected key=value, got '" + std::string(text) + "'");
  }
  return std::make_pair(std::string(Trim(text.substr(0, eq))),
                        std::string(Trim(text.substr(eq + 1))));
}

}  // namespace mcsweep
