// The records every part of mcsweep shares, and their one conversion to and from the wire:
// an episode as a trainer produces it, the store keeps it, the protocol carries it and the CSV
// spells it; a job's row of results; a sweep's job counts. Plain values and pure functions,
// safe from any thread.
#ifndef MCSWEEP_COMMON_RECORDS_H_
#define MCSWEEP_COMMON_RECORDS_H_

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/job_status.h"
#include "common/objective.h"
#include "proto/mcsweep.pb.h"

namespace mcsweep {

// What one training episode produced.
struct EpisodeResult {
  int64_t episode = 0;  // 0-based index within the run
  double total_reward = 0.0;
  int64_t steps = 0;
  bool reached_goal = false;      // terminated at the goal rather than cut by the step limit
  double epsilon = std::nan("");  // exploration rate used for the episode; NaN where none applies
  double seconds = 0.0;           // wall time of the episode; the only non-deterministic field
  double eval_reward = std::nan("");  // mean greedy-evaluation reward; NaN where none ran
  // A user's program's named metrics (docs/programs.md), in its line's order; none for the
  // built-in trainers. Stored with the episode (the episode_metrics table).
  std::vector<std::pair<std::string, double>> metrics;
};

// Why `now` is not `stored` come again: every field but the wall time (metrics compared by name);
// nullopt when it is. What a rerun from episode 0 and `mcsweep verify` hold episodes to.
std::optional<std::string> EpisodeDifference(const EpisodeResult& stored, const EpisodeResult& now);

// One episode of a stored agent's evaluation (`mcsweep evaluate`): the `episode`-th (0-based)
// from the start states `seed` draws, acting without exploration and without learning.
struct EvaluationEpisode {
  uint64_t seed = 0;
  int64_t episode = 0;
  double total_reward = 0.0;
  int64_t steps = 0;
  bool reached_goal = false;
};

// The episode's fields as columns (CSV headers, export keys, `episodes` table columns), in order.
inline constexpr std::array<std::string_view, 7> kEpisodeColumns = {
    "episode", "total_reward", "steps", "reached_goal", "epsilon", "seconds", "eval_reward"};

// The fields of `e` as text in kEpisodeColumns order: integers, 0/1 for reached_goal, doubles in
// shortest round-trip form, NaN (no epsilon, no evaluation) as "".
std::array<std::string, kEpisodeColumns.size()> EpisodeFields(const EpisodeResult& e);

// One step of a member of a population-based training sweep (the pbt_lineage table): from
// `episode` on (its generation x the interval), job `job_id` trains with `params_json`, from the
// state job `parent_job_id` had there (itself when it kept its own; 0 at generation 0). `score`
// is its member's at the decision (the mean over its seeds; NaN at generation 0 and for a
// member left out of the ranking).
struct LineageStep {
  int64_t sweep_id = 0;
  int64_t job_id = 0;
  int64_t generation = 0;
  int64_t episode = 0;
  int64_t member = 0;
  int64_t parent_job_id = 0;
  int64_t parent_member = -1;
  std::string params_json;
  double score = 0;

  bool exploited() const { return parent_job_id != 0 && parent_job_id != job_id; }
};

// One job of a sweep as `results` shows it.
struct JobResult {
  int64_t job_id = 0;
  std::string params_json;
  uint64_t seed = 0;
  JobStatus status = JobStatus::kQueued;
  int64_t episodes = 0;
  double final_moving_average = 0;  // mean of the last 100 episodes; NaN without episodes
  double best_reward = 0;           // NaN without episodes
  double last_eval = NAN;           // the last greedy evaluation stored; NaN without one
  double seconds = 0;
  int64_t attempts = 0;
  std::string worker;
  std::string error;  // failed: why; stopped: the scheduler's reason
  // A user's program's metrics: the mean of each over the job's last 100 episodes, by name.
  std::vector<std::pair<std::string, double>> final_metrics;
  // Its value of each of its sweep's objectives, in their order (common/score.h reads them):
  // what the one formula (common/database/objective_sql.h) computes from its episodes; NaN where
  // it has none.
  std::vector<double> scores;
};

// A sweep's jobs by state and its episodes, as `status` shows them.
struct SweepCounts {
  int64_t sweep_id = 0;
  std::string name;
  std::string algorithm;
  double created_at = 0;
  int64_t queued = 0, running = 0, done = 0, failed = 0, cancelled = 0;
  int64_t paused = 0, stopped = 0;
  int64_t to_propose = 0;  // a search's jobs not created yet (TPE: its later batches)
  int64_t episodes_stored = 0;
  // The planned episodes: a stopped or failed job counts what it ran (its run is over); a
  // cancelled job, and a cancelled sweep's jobs still to come, count whole.
  int64_t episodes_total = 0;
  int64_t interrupted = 0;  // queued jobs with episodes stored: interrupted part-way, to resume
  // From a coordinator: seconds until it ends, estimated from environment steps (common/eta.h);
  // -1 when it cannot be estimated yet (or from a database file).
  double eta_seconds = -1;
  // A sweep of a user's program (from a coordinator): the program, whether its queued jobs wait
  // for a worker that declared it, and its jobs started again from episode 0 with episodes stored.
  std::string program;
  bool waiting_for_program = false;
  int64_t replayed = 0;

  // The jobs in `status`.
  int64_t Of(JobStatus status) const;
};

// A population-based training lineage by member, as its views show it (a member's seeds share
// its parameters, parent and score at each generation): the first step stored of each
// (generation, member), by generation then member.
std::vector<const LineageStep*> MemberSteps(const std::vector<LineageStep>& steps);
// The parameters whose values differ between `jobs` (the swept ones), in first-seen order.
std::vector<std::string> SweptParameters(const std::vector<JobResult>& jobs);

void ToWire(const EpisodeResult& e, wire::Episode* out);
EpisodeResult FromWire(const wire::Episode& e);
void ToWire(const JobResult& j, wire::JobRow* out);
JobResult FromWire(const wire::JobRow& j);
// A peer's objective: nullopt when it is not one (an unknown kind, a window below 1, a metric
// name without kind metric or the other way round, a name no program may report, an unknown
// over_seeds).
void ToWire(const Objective& o, wire::Objective* out);
std::optional<Objective> FromWire(const wire::Objective& o);
void ToWire(const SweepCounts& c, wire::SweepStatus* out);
SweepCounts FromWire(const wire::SweepStatus& s);
void ToWire(const LineageStep& s, wire::LineageRow* out);
LineageStep FromWire(int64_t sweep_id, const wire::LineageRow& r);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_RECORDS_H_
