// Trainer parameters: their declarations (ParamSpec), typed values (ParamValue) and a validated
// set of them (ParamSet).
//
// Every trainer declares its parameters once, with type, default, allowed range and help text.
// The command line (`--set key=value`), sweep files and the database all go through the same
// declarations, so a parameter has one name, one range and one error message everywhere.
// Everything here is a plain value; a ParamSet may be read from many threads at once.
#ifndef MCSWEEP_COMMON_PARAMS_H_
#define MCSWEEP_COMMON_PARAMS_H_

#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "common/status.h"

namespace mcsweep {

enum class ParamType { kInt, kDouble, kBool, kChoice, kIntList };

// int64_t for kInt, double for kDouble, bool for kBool, std::string for kChoice,
// std::vector<int64_t> for kIntList.
using ParamValue = std::variant<int64_t, double, bool, std::string, std::vector<int64_t>>;

// The numbers a parameter allows: each end included or excluded, or unbounded.
struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  // lo itself is excluded
  bool hi_open = false;  // hi itself is excluded

  static Interval Closed(double lo, double hi) { return {lo, hi, false, false}; }     // [lo, hi]
  static Interval OpenClosed(double lo, double hi) { return {lo, hi, true, false}; }  // (lo, hi]
  static Interval ClosedOpen(double lo, double hi) { return {lo, hi, false, true}; }  // [lo, hi)
  static Interval Open(double lo, double hi) { return {lo, hi, true, true}; }         // (lo, hi)
  static Interval Unbounded() { return {}; }

  bool Contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
};

// Where a parameter exists: where `param` has one of `values` (`when:` in a sweep file).
struct ParamCondition {
  std::string param;
  std::vector<ParamValue> values;
};

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::kDouble;
  ParamValue default_value;
  Interval range;                    // numbers (for kIntList, every element)
  std::vector<std::string> choices;  // kChoice only
  std::string help;
  // The trainer takes a new value between two episodes of a run (Trainer::Mutate): what
  // population-based training may mutate and a sweep file may give a schedule.
  bool can_change = false;
  // The trainer reads it only where these hold (Q-learning's epsilon under policy:
  // epsilon_greedy): a sweep's job lists it only there.
  std::vector<ParamCondition> only_when;

  // What values are allowed, in words: "a real number in (0, 1]", "one of greedy, random".
  std::string Allowed() const;
};

ParamSpec DoubleParam(std::string name, double default_value, Interval range, std::string help);
ParamSpec IntParam(std::string name, int64_t default_value, int64_t lo, int64_t hi,
                   std::string help);
ParamSpec BoolParam(std::string name, bool default_value, std::string help);
ParamSpec ChoiceParam(std::string name, std::string default_value, std::vector<std::string> choices,
                      std::string help);
ParamSpec IntListParam(std::string name, std::vector<int64_t> default_value, int64_t lo, int64_t hi,
                       std::string help);

// `value` as text: numbers in shortest round-trip form, lists as "[24, 48]".
std::string FormatParamValue(const ParamValue& value);

// Parses `text` as a value of `spec`'s type and checks it. On failure the message says what is
// allowed and what was given ("expected a real number in (0, 1], got '2'"); the caller adds
// where (a parameter name, a file and line).
StatusOr<ParamValue> ParseParamValue(const ParamSpec& spec, std::string_view text);

// Checks `value` against `spec`, converting an integer given for a real parameter. On success
// returns the value in `spec`'s type; on failure a message as ParseParamValue's.
StatusOr<ParamValue> CheckParamValue(const ParamSpec& spec, const ParamValue& value);

// A complete, validated assignment of values to one trainer's parameters.
class ParamSet {
 public:
  ParamSet() = default;

  // Precondition for the getters: the parameter exists and has that type (a bug otherwise).
  int64_t Int(std::string_view name) const;
  double Double(std::string_view name) const;
  bool Bool(std::string_view name) const;
  const std::string& Choice(std::string_view name) const;
  const std::vector<int64_t>& IntList(std::string_view name) const;

  using Values = std::map<std::string, ParamValue>;
  bool Has(std::string_view name) const { return values().count(std::string(name)) > 0; }
  void Set(const std::string& name, ParamValue value) { (*Mutable())[name] = std::move(value); }
  void Erase(const std::string& name) { Mutable()->erase(name); }
  const Values& values() const;
  // Whether this and `other` are copies of one set that neither changed since: then they are
  // equal, and so is their ToJson() (a sweep's seeds of one configuration share their values).
  bool SharesValuesWith(const ParamSet& other) const {
    return values_ != nullptr && values_ == other.values_;
  }

  // {"alpha":0.5,...} with keys in sorted order, so equal sets give equal text; reals always
  // with a point or an exponent, so they read back as reals.
  std::string ToJson() const;

 private:
  const ParamValue& Get(std::string_view name) const;
  // The values to change: this set's own, copied first while another set shares them.
  Values* Mutable();

  // Shared by copies until one of them changes (copy on write): a sweep's million jobs hold
  // their configurations' values, not a map each. Never changed while shared, so copies may be
  // read and copied from many threads at once.
  std::shared_ptr<Values> values_;
};

// Appends `more` to `specs`.
inline void AppendParams(std::vector<ParamSpec>* specs, std::vector<ParamSpec> more) {
  for (ParamSpec& p : more) specs->push_back(std::move(p));
}

const ParamSpec* FindParamSpec(const std::vector<ParamSpec>& specs, std::string_view name);

// The defaults of `specs` with `overrides` applied in order; each override is checked. On failure
// the message names the parameter ("unknown parameter 'x' for qlearning; known: ...").
StatusOr<ParamSet> ResolveParams(const std::string& owner, const std::vector<ParamSpec>& specs,
                                 const std::vector<std::pair<std::string, ParamValue>>& overrides);

// Reads back ParamSet::ToJson() text (a flat object of numbers, strings, booleans and integer
// lists), checking every value against `specs`; parameters missing from `json` get their
// defaults. Fails with InvalidArgument on malformed JSON or an unknown or bad value.
StatusOr<ParamSet> ParamSetFromJson(const std::string& owner, const std::vector<ParamSpec>& specs,
                                    std::string_view json);

// The members of ToJson() text as (name, value as text) pairs, in their order: numbers and
// booleans as JSON writes them, strings without quotes, lists as "[24,48]". Empty when `json` is
// not a JSON object.
std::vector<std::pair<std::string, std::string>> ParamFields(std::string_view json);
// The value of parameter `key` in ToJson() text, as ParamFields gives it ("" when absent).
std::string ParamText(std::string_view json, std::string_view key);

// Parses "key=value" into its two parts. Fails with a message when there is no '=' or no key.
StatusOr<std::pair<std::string, std::string>> SplitAssignment(std::string_view text);

// The parameters of each algorithm a sweep may name, by the algorithm's name.
using AlgorithmParams = std::map<std::string, std::vector<ParamSpec>>;

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_PARAMS_H_
