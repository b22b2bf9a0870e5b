// Sweep files: parsing and validating the YAML a user writes (its jobs: sweep_expansion.h; its
// identity: sweep_identity.h).
//
//   name: qlearning-alpha
//   algorithm: qlearning          # a registered trainer
//   episodes: 5000                # optional: the trainer's default otherwise
//   max_steps: 25000              # optional
//   seeds: [1, 2, 3]              # or `repeats: 3` (seeds 0, 1, 2); default one seed, 0
//   method: grid                  # or random (or tpe), with count: N and seed: S for the sampler;
//                                 # or pbt, with a pbt: section (PbtSpec)
//   parameters:                   # grid: a list is an axis, a scalar is fixed
//     alpha: [0.01, 0.25, 0.5]
//     gamma: 0.8
//   scheduler:                    # optional: stop unpromising jobs early (SchedulerSpec)
//     type: successive_halving
//     eta: 3
//
// In random search each parameter is a scalar (fixed), {uniform: [a, b]}, {log_uniform: [a, b]}
// or {choice: [...]} (a plain list is a choice too), sampled from the sweep's own seed, so the same
// file gives the same jobs. A list-valued parameter (hidden: [24, 48]) is one value; a list of
// lists is an axis over such values.
//
// Everything is checked against the trainer's declared parameters before anything is stored;
// errors name the file, line and key. Pure functions; safe from any thread.
#ifndef MCSWEEP_COMMON_SWEEP_SPEC_H_
#define MCSWEEP_COMMON_SWEEP_SPEC_H_

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/distribution.h"
#include "common/objective.h"
#include "common/params.h"
#include "common/resources.h"
#include "common/status.h"

namespace mcsweep {

// An early-stopping scheduler: jobs pause at rungs (episode counts) and are promoted or stopped
// there by the sweep's objective. Parsed with every default resolved, so it holds concrete
// numbers.
struct SchedulerSpec {
  enum class Kind { kMedian, kSuccessiveHalving, kHyperband, kAsha };

  Kind kind = Kind::kSuccessiveHalving;
  // The objective's metric over the `window` episodes before the rung (fewer when the rung comes
  // earlier; eval: the last greedy evaluation before it).
  int64_t window = 100;
  // successive_halving, hyperband, asha: rungs at episodes / eta^k, the first at least
  // min_episodes (default episodes / eta^3: three rungs).
  int64_t eta = 3;
  int64_t min_episodes = 0;
  // median: rungs at grace_episodes, then every interval (defaults episodes / 10 each); a
  // configuration is compared once at least min_peers others reached the rung.
  int64_t grace_episodes = 0;
  int64_t interval = 0;
  int64_t min_peers = 3;
  // false: a configuration's value is the mean over its seeds, and its seeds go on or stop
  // together; true: each job alone.
  bool per_job = false;
};

// The most rungs a median scheduler may have (halving's are logarithmic in the episodes).
inline constexpr int64_t kMaxSchedulerRungs = 1000;
// The most changes a parameter schedule may make, and generations a PBT sweep may have.
inline constexpr int64_t kMaxScheduleChanges = 1000;

// The scheduler's name as a sweep file spells it ("successive_halving").
std::string SchedulerKindName(SchedulerSpec::Kind kind);

// Which trained agents a sweep keeps (`models:`), ranked by the sweep's score (common/score.h):
// every job's (all), none, or the best: every job of the `best` best configurations (per
// sweep), or the `best` best jobs of each configuration (per configuration). The default keeps
// the 10 best configurations' agents, so a sweep's models stay a bounded share of its
// database however many jobs it has (docs/database.md gives the sizes).
struct ModelsRule {
  enum class Keep { kAll, kNone, kBest };
  Keep keep = Keep::kBest;
  int64_t best = 10;
  bool per_configuration = false;
};

// Population-based training (`method: pbt`, Jaderberg et al. 2017): `population` members, each
// a sampled configuration trained with every seed, pause every `interval` episodes. A generation
// is decided once every member has reached it: the members in the bottom `quantile` by their
// score (the sweep's objective over the last `window` episodes, aggregated over their seeds as
// it says) take the state of a member of the top quantile, seed by seed, and its
// parameters, each mutation resampled (with `resample_probability`) or perturbed: a real or
// integer times one of `factors`, kept within its distribution's range; a choice moved to a
// neighbouring value. Random draws come from the sweep's seed and the generation, ties go to
// the lower member, so the decisions replay exactly.
//
// `synchronous: false` is Ray Tune's asynchronous way instead: a member is decided as soon as
// all its seeds reach a generation, ranked among the members that have reached it by then, and
// takes the state of a top one that still holds its state there; no member waits for another,
// and the decisions depend on the order members arrive in (not replayable; each member's line
// still is, with mcsweep replay).
struct PbtSpec {
  int64_t population = 0;
  int64_t interval = 0;
  double quantile = 0.25;
  double resample_probability = 0.25;
  std::vector<double> factors = {0.8, 1.2};
  std::vector<ParamDistribution> mutations;  // what may change, and what it is resampled from
  int64_t window = 100;  // the objective's episodes before a generation (within the interval)
  bool synchronous = true;

  // Members in the bottom (and the top) quantile of `members`: ceil(quantile x members), at
  // most half of them.
  int64_t QuantileMembers(int64_t members) const;
};

// A parameter's values over a run (`lr: {schedule: {0: 0.001, 500: 0.0005}}`): each from its
// 0-based episode on; the episodes ascend from 0, each below the job's episodes.
struct ParamScheduleSpec {
  std::string name;
  std::vector<std::pair<int64_t, ParamValue>> points;
};

// Where a search stops proposing (`budget:`), whichever comes first: `seconds` after its submit,
// a configuration whose score reaches `target` (the objective's value, in its own direction), or
// `max_failed` failed jobs. Each is looked at before a batch is proposed, so the target and the
// failures decide on what is stored and replay exactly; the time does not replay.
struct SearchBudget {
  double seconds = 0;  // 0: no time limit
  std::optional<double> target;
  int64_t max_failed = 0;  // 0: no limit
};

// `start_from: {db: FILE, sweep: ID}`: an earlier sweep whose scored configurations open a TPE
// search's history (Optuna's add_trial). The file is read by the coordinator when the sweep is
// submitted, and what it gave is kept in this sweep's database: a restart reads nothing of it.
struct WarmStart {
  std::string db;
  int64_t sweep = 0;
};

// A configuration given to run first (`enqueue:`, Ray Tune's points_to_evaluate, Optuna's
// enqueue_trial): values for some of the sampled parameters; the others are drawn as usual.
using GivenConfiguration = std::vector<std::pair<std::string, ParamValue>>;

// A parameter that exists only where its conditions hold: the file's `when:` on it, and the
// trainer's own ParamSpec::only_when where the sweep varies what it names (`declared`: the file
// gave it).
struct ConditionalParam {
  std::string name;
  std::vector<ParamCondition> when;
  bool declared = false;
};

struct SweepSpec {
  enum class Method { kGrid, kRandom, kTpe, kPbt, kNsga2, kCmaes };
  using Draw = ParamDraw;

  struct Axis {  // grid: one swept parameter and its values, in file order
    std::string name;
    std::vector<ParamValue> values;
  };
  using Distribution = ParamDistribution;  // random search and TPE: one sampled parameter

  std::string name;
  std::string algorithm;
  Method method = Method::kGrid;
  std::vector<uint64_t> seeds = {0};
  int64_t count = 0;                                      // random search: configurations to sample
  uint64_t sampler_seed = 0;                              // random search
  std::vector<std::pair<std::string, ParamValue>> fixed;  // includes episodes / max_steps
  std::vector<Axis> axes;
  std::vector<Distribution> distributions;
  std::optional<SchedulerSpec> scheduler;
  // What ranks its configurations, for the search, the scheduler, PBT, the models it keeps and
  // every view: `objective:`, else what its tpe, scheduler or pbt section says (metric, mode;
  // tpe.window), else reward where it has such a section, else eval where every job evaluates
  // within its episodes, else reward. `objective_declared`: the file has `objective:`.
  Objective objective;
  bool objective_declared = false;
  // Several objectives (`objectives:`): all of them, in order, the first also `objective`; empty
  // for a sweep of one.
  std::vector<Objective> objectives;
  // Its objectives, one or several.
  std::vector<Objective> AllObjectives() const {
    return objectives.empty() ? std::vector<Objective>{objective} : objectives;
  }
  // method: tpe (common/tpe.h): proposals in batches of `tpe_batch` configurations, each from
  // the objective's values of every earlier batch. method: nsga2 (common/nsga2.h) proposes in
  // the same batches, its generations: `nsga2.population` sets tpe_batch.
  int64_t tpe_batch = 8;
  int64_t tpe_startup = 10;
  int64_t tpe_candidates = 24;
  bool tpe_multivariate = false;
  // method: cmaes (common/cmaes.h): its first population (0: 4 + floor(3 ln n); tpe_batch is
  // that too) and whether it restarts with twice the population when it stops improving.
  int64_t cma_population = 0;
  bool cma_restarts = true;
  // method: pbt. count is its population.
  std::optional<PbtSpec> pbt;
  // Parameters given a schedule; each one's value at episode 0 is among `fixed` too.
  std::vector<ParamScheduleSpec> schedules;
  ModelsRule models;
  // algorithm: program (common/program_params.h): the program's name, the longest its output
  // may be silent before its job fails (`timeout:`, seconds), and the parameters the file
  // declared by giving them.
  std::string program;
  double timeout_seconds = 600;
  std::vector<ParamSpec> program_params;
  // Its conditional parameters, each after every parameter its conditions name (grid, random and
  // tpe only). A job lists a parameter only where it exists (WithoutAbsent).
  std::vector<ConditionalParam> conditions;
  bool Conditional(const std::string& param) const {
    for (const ConditionalParam& c : conditions) {
      if (c.name == param) return true;
    }
    return false;
  }
  // A search's first configurations, given (`enqueue:`), counted in `count`.
  std::vector<GivenConfiguration> enqueued;
  std::optional<WarmStart> start_from;  // method: tpe
  std::optional<SearchBudget> budget;   // random, tpe, nsga2
  // The most of its jobs that run at once, on any number of workers (`max_concurrent:`, 0 to
  // kMaxConcurrentLimit); 0 for no limit. How many run at once, not which: no part of its identity.
  int64_t max_concurrent = 0;
  // What each job holds on its worker while it runs (`resources:`): CPUs, GPUs, memory, each a
  // count or an integer parameter's value. Where a job runs, not what it computes: no part of its
  // identity.
  ResourcesSpec resources;

  bool sampled() const { return method != Method::kGrid; }
  // A search that proposes batch after batch from the scores of the batches before (tpe, nsga2).
  bool searched() const {
    return method == Method::kTpe || method == Method::kNsga2 || method == Method::kCmaes;
  }
  // Its configurations queued batch by batch (of tpe_batch), each once those before have ended:
  // a search, and a random search with a budget (whose batches are its draws in order).
  bool batched() const { return searched() || (method == Method::kRandom && budget); }

  // Configurations x seeds, computed without expanding.
  int64_t JobCount() const;
};

// The declarations `spec`'s parameters are checked against: its program's, or its registered
// algorithm's in `algorithms`; InvalidArgument for an algorithm not there.
StatusOr<const std::vector<ParamSpec>*> SpecParams(const SweepSpec& spec,
                                                   const AlgorithmParams& algorithms);

// The method's name as a sweep file spells it: grid, random, tpe or pbt.
std::string MethodName(SweepSpec::Method method);

// The swept parameters a plot of them draws on a log axis: those drawn log_uniform, and grid
// axes of positive numbers over more than two decades (1e-4, 1e-3, 1e-2), in the file's order.
// The report and the dashboard both ask this of a sweep's file.
std::vector<std::string> LogScaleParameters(const SweepSpec& spec);
// The same rule for values alone, where no sweep file is at hand: every one a positive number,
// the largest over 100 times the smallest.
bool ValuesSpanDecades(const std::vector<double>& values);

// `values` with every parameter whose conditions do not hold taken out, in `conditions`' order
// (so one whose parent was taken out goes too).
void RemoveAbsent(const std::vector<ConditionalParam>& conditions,
                  std::map<std::string, ParamValue>* values);
// `set` with the parameters that do not exist in it taken out.
ParamSet WithoutAbsent(const SweepSpec& spec, const ParamSet& set);

// A grid's configurations, its combinations that exist (those of conditional parameters whose
// conditions fail are one), by walking them; JobCount's for grids of at most kMaxWalkedGrid.
int64_t GridConfigurations(const SweepSpec& spec);
inline constexpr int64_t kMaxWalkedGrid = 10000000;
// The grid's next point after `index` (one value's position per axis; the last axis moves
// fastest); false, every position back at 0, after the last.
bool NextGridPoint(const SweepSpec& spec, std::vector<size_t>* index);

// The largest max_concurrent.
inline constexpr int64_t kMaxConcurrentLimit = 1000000;

// The most objectives a sweep may have.
inline constexpr size_t kMaxObjectives = 8;

// The largest sweep file taken.
inline constexpr size_t kMaxSweepFileBytes = 1 << 20;
// The most YAML nodes a sweep file may hold once its aliases are expanded (a 1 MiB file of short
// list items holds about 520,000; aliases that repeat more are refused before any walk).
inline constexpr int64_t kMaxSweepNodes = 1000000;

// Parses and validates `text` (the contents of `file`, used in messages): at most 1 MiB of UTF-8,
// one YAML document, no key twice in a mapping. On failure the status is InvalidArgument with
// "file:line: key: what was expected".
StatusOr<SweepSpec> ParseSweepSpec(const std::string& text, const std::string& file,
                                   const AlgorithmParams& algorithms);

// The sweep file `text` with its top-level `count:` set to `count`, every other byte kept (a
// search extended: the file it would have been from the start). InvalidArgument when the text
// has no count written as a plain integer.
StatusOr<std::string> WithCount(const std::string& text, int64_t count);
// The sweep file `text` with its top-level `key:` set to the integer `value`: the value written
// in place when the key is there as a plain integer, else a line `key: value` added at the end.
StatusOr<std::string> WithTopLevelInt(const std::string& text, const std::string& key,
                                      int64_t value);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_SWEEP_SPEC_H_
