// The sweep file parser's parts shared between its files (sweep_spec.cc: the file and its
// parameters; sweep_spec_pbt.cc: population-based training and parameter schedules). Internal to
// ParseSweepSpec; messages name the file, line and key as its own do.
#ifndef MCSWEEP_COMMON_SWEEP_SPEC_PARTS_H_
#define MCSWEEP_COMMON_SWEEP_SPEC_PARTS_H_

#include <yaml-cpp/yaml.h>

#include <optional>
#include <string>
#include <vector>

#include "common/params.h"
#include "common/status.h"
#include "common/sweep_spec.h"

namespace mcsweep {

// One value of `spec` from a YAML scalar (or, for list parameters, a sequence of scalars).
StatusOr<ParamValue> ValueFromNode(const ParamSpec& spec, const YAML::Node& node,
                                   const std::string& file, const std::string& key);
// A plain list (a choice), {choice: [...]}, {uniform: [a, b]} or {log_uniform: [a, b]}.
Status ParseDistribution(const ParamSpec& spec, const YAML::Node& node, const std::string& file,
                         const std::string& key, SweepSpec::Distribution* d);
// The value a parameter has in every job: given at the top level or under parameters as a
// scalar, or the trainer's default. nullopt when it is swept.
std::optional<ParamValue> FixedValue(const SweepSpec& spec, const std::vector<ParamSpec>& params,
                                     const std::string& name);

// `{schedule: {EPISODE: VALUE, ...}}` under parameters.NAME (`path`): its points into
// spec->schedules, its first value into spec->fixed.
Status ParseSchedule(const ParamSpec& p, const std::vector<ParamSpec>& params,
                     const YAML::Node& value, const std::string& file, const std::string& path,
                     SweepSpec* spec);
// A parameters.NAME value that is a schedule.
inline bool IsSchedule(const YAML::Node& value) {
  return value.IsMap() && value.size() == 1 && value.begin()->first.Scalar() == "schedule";
}
// What needs the whole file: every schedule within the jobs' episodes, none in a pbt sweep.
Status CheckSchedules(const YAML::Node& root, const std::string& file,
                      const std::vector<ParamSpec>& params, const SweepSpec& spec);
// The `pbt:` section of a method: pbt sweep (its population becomes spec->count), after its
// parameters.
Status ParsePbt(const YAML::Node& root, const std::string& file,
                const std::vector<ParamSpec>& params, SweepSpec* spec);

// The sweep's objective (spec->objective) from `objective:` and what its tpe, scheduler and pbt
// sections say of it, after those sections are parsed: a section that contradicts an earlier
// word is refused with its file, line and key.
Status ParseObjective(const YAML::Node& root, const std::string& file,
                      const std::vector<ParamSpec>& params, SweepSpec* spec);

// A parameters.NAME value with `when:` (`{uniform: [a, b], when: {...}}`, `{values: [...],
// when: ...}`, `{value: X, when: ...}`): the value it gives (`inner`; a distribution's mapping
// rebuilt without `when`) and its condition's node.
Status SplitWhen(const YAML::Node& value, const std::string& file, const std::string& path,
                 YAML::Node* inner, YAML::Node* when);
inline bool HasWhen(const YAML::Node& value) { return value.IsMap() && value["when"]; }
// After the parameters: their `when:` conditions (`pending`, each conditional parameter's node,
// in file order) and the trainer's, checked (a parameter it names exists and can take the
// value; no cycle) and ordered into spec->conditions.
Status ParseConditions(const std::vector<std::pair<std::string, YAML::Node>>& pending,
                       const std::string& file, const std::vector<ParamSpec>& params,
                       SweepSpec* spec);

// What a search is given beyond its space (`enqueue:`, `start_from:`, `budget:`,
// `max_concurrent:`), after its parameters.
Status ParseSearchExtras(const YAML::Node& root, const std::string& file,
                         const std::vector<ParamSpec>& params, SweepSpec* spec);
// After the objectives: a budget's target is refused under several; CMA-ES takes one objective
// and numeric ranges, and its population sets spec->tpe_batch.
Status CheckSearchObjectives(const YAML::Node& root, const std::string& file, SweepSpec* spec);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_SWEEP_SPEC_PARTS_H_
