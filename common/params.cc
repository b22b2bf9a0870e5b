#include "common/params.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>

#include "common/text.h"

namespace mcsweep {
namespace {

const char* TypeWord(ParamType type) {
  switch (type) {
    case ParamType::kInt: return "an integer";
    case ParamType::kDouble: return "a real number";
    case ParamType::kBool: return "true or false";
    case ParamType::kChoice: return "one of";
    case ParamType::kIntList: return "a list of integers";
  }
  std::abort();
}

std::string Bound(const ParamSpec& spec, double v) {
  const bool integral = spec.type == ParamType::kInt || spec.type == ParamType::kIntList;
  return integral ? std::to_string(static_cast<int64_t>(v)) : FormatDouble(v);
}

std::string RangeText(const ParamSpec& spec) {
  const bool has_lo = std::isfinite(spec.lo);
  const bool has_hi = std::isfinite(spec.hi);
  if (has_lo && has_hi) {
    return std::string(spec.lo_open ? "(" : "[") + Bound(spec, spec.lo) + ", " +
           Bound(spec, spec.hi) + (spec.hi_open ? ")" : "]");
  }
  if (has_lo) return std::string(spec.lo_open ? "> " : ">= ") + Bound(spec, spec.lo);
  if (has_hi) return std::string(spec.hi_open ? "< " : "<= ") + Bound(spec, spec.hi);
  return "";
}

bool InRange(const ParamSpec& spec, double v) {
  if (spec.lo_open ? !(v > spec.lo) : !(v >= spec.lo)) return false;
  if (spec.hi_open ? !(v < spec.hi) : !(v <= spec.hi)) return false;
  return true;
}

Status Bad(const ParamSpec& spec, const std::string& got) {
  return Status::InvalidArgument("parameter '" + spec.name + "': expected " + spec.Allowed() +
                                 ", got " + got);
}

const char* ValueKind(const ParamValue& value) {
  switch (value.index()) {
    case 0: return "an integer";
    case 1: return "a real number";
    case 2: return "a boolean";
    case 3: return "a string";
    default: return "a list";
  }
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

ParamSpec DoubleParam(std::string name, double default_value, double lo, double hi, bool lo_open,
                      bool hi_open, std::string help) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::kDouble;
  s.default_value = default_value;
  s.lo = lo;
  s.hi = hi;
  s.lo_open = lo_open;
  s.hi_open = hi_open;
  s.help = std::move(help);
  return s;
}

ParamSpec IntParam(std::string name, int64_t default_value, int64_t lo, int64_t hi,
                   std::string help) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::kInt;
  s.default_value = default_value;
  s.lo = static_cast<double>(lo);
  s.hi = static_cast<double>(hi);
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

ParamSpec ChoiceParam(std::string name, std::string default_value,
                      std::vector<std::string> choices, std::string help) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::kChoice;
  s.default_value = std::move(default_value);
  s.choices = std::move(choices);
  s.help = std::move(help);
  return s;
}

ParamSpec IntListParam(std::string name, std::vector<int64_t> default_value, int64_t lo,
                       int64_t hi, std::string help) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::kIntList;
  s.default_value = std::move(default_value);
  s.lo = static_cast<double>(lo);
  s.hi = static_cast<double>(hi);
  s.help = std::move(help);
  return s;
}

std::string FormatParamValue(const ParamValue& value) {
  switch (value.index()) {
    case 0: return std::to_string(std::get<int64_t>(value));
    case 1: return FormatDouble(std::get<double>(value));
    case 2: return std::get<bool>(value) ? "true" : "false";
    case 3: return std::get<std::string>(value);
    default: {
      std::string out = "[";
      const auto& list = std::get<std::vector<int64_t>>(value);
      for (size_t i = 0; i < list.size(); ++i) out += (i ? ", " : "") + std::to_string(list[i]);
      return out + "]";
    }
  }
}

std::string ParamValueToJson(const ParamValue& value) {
  if (value.index() == 3) return JsonQuote(std::get<std::string>(value));
  if (value.index() == 4) {
    std::string out = "[";
    const auto& list = std::get<std::vector<int64_t>>(value);
    for (size_t i = 0; i < list.size(); ++i) out += (i ? "," : "") + std::to_string(list[i]);
    return out + "]";
  }
  if (value.index() == 1) {
    // Keep reals recognisable as reals in JSON ("1.0" rather than "1").
    std::string text = FormatDouble(std::get<double>(value));
    if (text.find_first_of(".en") == std::string::npos) text += ".0";
    return text;
  }
  return FormatParamValue(value);
}

StatusOr<ParamValue> CheckParamValue(const ParamSpec& spec, const ParamValue& value) {
  switch (spec.type) {
    case ParamType::kInt: {
      if (value.index() != 0) return Bad(spec, ValueKind(value));
      const int64_t v = std::get<int64_t>(value);
      if (!InRange(spec, static_cast<double>(v))) return Bad(spec, std::to_string(v));
      return value;
    }
    case ParamType::kDouble: {
      double v;
      if (value.index() == 0) {
        v = static_cast<double>(std::get<int64_t>(value));
      } else if (value.index() == 1) {
        v = std::get<double>(value);
      } else {
        return Bad(spec, ValueKind(value));
      }
      if (!std::isfinite(v) || !InRange(spec, v)) return Bad(spec, FormatDouble(v));
      return ParamValue(v);
    }
    case ParamType::kBool:
      if (value.index() != 2) return Bad(spec, ValueKind(value));
      return value;
    case ParamType::kChoice: {
      if (value.index() != 3) return Bad(spec, ValueKind(value));
      const auto& v = std::get<std::string>(value);
      if (std::find(spec.choices.begin(), spec.choices.end(), v) == spec.choices.end()) {
        return Bad(spec, "'" + v + "'");
      }
      return value;
    }
    case ParamType::kIntList: {
      if (value.index() != 4) return Bad(spec, ValueKind(value));
      const auto& list = std::get<std::vector<int64_t>>(value);
      if (list.empty()) return Bad(spec, "an empty list");
      for (const int64_t v : list) {
        if (!InRange(spec, static_cast<double>(v))) return Bad(spec, FormatParamValue(value));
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
      if (!v) return Bad(spec, shown);
      return CheckParamValue(spec, *v);
    }
    case ParamType::kDouble: {
      const auto v = ParseDouble(text);
      if (!v) return Bad(spec, shown);
      return CheckParamValue(spec, *v);
    }
    case ParamType::kBool: {
      if (text == "true" || text == "1" || text == "yes") return ParamValue(true);
      if (text == "false" || text == "0" || text == "no") return ParamValue(false);
      return Bad(spec, shown);
    }
    case ParamType::kChoice:
      return CheckParamValue(spec, std::string(text));
    case ParamType::kIntList: {
      std::string_view body = text;
      if (!body.empty() && body.front() == '[') {
        if (body.back() != ']') return Bad(spec, shown);
        body = body.substr(1, body.size() - 2);
      }
      std::vector<int64_t> list;
      if (!Trim(body).empty()) {
        for (const std::string& field : Split(body, ',')) {
          const auto v = ParseInt(field);
          if (!v) return Bad(spec, shown);
          list.push_back(*v);
        }
      }
      return CheckParamValue(spec, list);
    }
  }
  std::abort();
}

const ParamValue& ParamSet::Get(std::string_view name) const {
  const auto it = values_.find(std::string(name));
  if (it == values_.end()) std::abort();  // a trainer asked for a parameter it did not declare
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
  std::string out = "{";
  bool first = true;
  for (const auto& [name, value] : values_) {
    if (!first) out += ",";
    first = false;
    out += JsonQuote(name) + ":" + ParamValueToJson(value);
  }
  return out + "}";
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
    if (!checked.ok()) return checked.status();
    set.Set(name, std::move(checked).value());
  }
  return set;
}

namespace {

// A cursor over flat JSON: just what ParamSet::ToJson() writes.
class JsonReader {
 public:
  explicit JsonReader(std::string_view text) : text_(text) {}

  bool Consume(char c) {
    SkipSpace();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  bool AtEnd() {
    SkipSpace();
    return pos_ == text_.size();
  }
  std::optional<std::string> String() {
    if (!Consume('"')) return std::nullopt;
    std::string out;
    while (pos_ < text_.size() && text_[pos_] != '"') {
      char c = text_[pos_++];
      if (c == '\\') {
        if (pos_ >= text_.size()) return std::nullopt;
        const char e = text_[pos_++];
        c = e == 'n' ? '\n' : e == 't' ? '\t' : e == 'r' ? '\r' : e;
        if (e == 'u') return std::nullopt;  // never written for parameter values
      }
      out += c;
    }
    if (pos_ >= text_.size()) return std::nullopt;
    ++pos_;
    return out;
  }
  // The raw text of a number or literal: up to the next delimiter.
  std::string_view Token() {
    SkipSpace();
    const size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != ',' && text_[pos_] != '}' &&
           text_[pos_] != ']' && text_[pos_] != ' ') {
      ++pos_;
    }
    return text_.substr(start, pos_ - start);
  }
  bool PeekIs(char c) {
    SkipSpace();
    return pos_ < text_.size() && text_[pos_] == c;
  }

 private:
  void SkipSpace() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\n')) ++pos_;
  }
  std::string_view text_;
  size_t pos_ = 0;
};

std::optional<ParamValue> ReadJsonValue(JsonReader& r) {
  if (r.PeekIs('"')) {
    auto s = r.String();
    if (!s) return std::nullopt;
    return ParamValue(*s);
  }
  if (r.Consume('[')) {
    std::vector<int64_t> list;
    if (r.Consume(']')) return ParamValue(list);
    do {
      const auto v = ParseInt(r.Token());
      if (!v) return std::nullopt;
      list.push_back(*v);
    } while (r.Consume(','));
    if (!r.Consume(']')) return std::nullopt;
    return ParamValue(list);
  }
  const std::string_view token = r.Token();
  if (token == "true") return ParamValue(true);
  if (token == "false") return ParamValue(false);
  if (token.find_first_of(".eE") == std::string_view::npos) {
    const auto v = ParseInt(token);
    if (v) return ParamValue(*v);
    return std::nullopt;
  }
  const auto v = ParseDouble(token);
  if (v) return ParamValue(*v);
  return std::nullopt;
}

}  // namespace

StatusOr<ParamSet> ParamSetFromJson(const std::string& owner, const std::vector<ParamSpec>& specs,
                                    std::string_view json) {
  JsonReader r(json);
  std::vector<std::pair<std::string, ParamValue>> values;
  const auto bad = [&] {
    return Status::InvalidArgument("malformed parameter JSON: " + std::string(json.substr(0, 200)));
  };
  if (!r.Consume('{')) return bad();
  if (!r.Consume('}')) {
    do {
      auto key = r.String();
      if (!key || !r.Consume(':')) return bad();
      auto value = ReadJsonValue(r);
      if (!value) return bad();
      values.emplace_back(std::move(*key), std::move(*value));
    } while (r.Consume(','));
    if (!r.Consume('}')) return bad();
  }
  if (!r.AtEnd()) return bad();
  return ResolveParams(owner, specs, values);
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
