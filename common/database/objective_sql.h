// The one formula of a job's score: its value of an objective, from its stored episodes, as SQL
// (common/objective.h says what an objective is). Everything that scores a job reads it through
// here: the results every view ranks (ResultsReader::Results), what a scheduler ranks at a rung
// and PBT at a generation (ResultsReader::ObjectiveValue), and, through the job_scores view, a
// user's own SQL and the Python client.
#ifndef MCSWEEP_COMMON_DATABASE_OBJECTIVE_SQL_H_
#define MCSWEEP_COMMON_DATABASE_OBJECTIVE_SQL_H_

#include <string>
#include <string_view>

namespace mcsweep {

// How a file stores its episodes: schema 8's blocks (common/database/episode_blocks.h), or a row
// each (version 7 and before, read as it is). The SQL below reads blocks straight, not through
// the views: a job's last episodes are a seek to its last blocks, not a walk over all of them.
enum class EpisodeLayout { kRows, kBlocks };

// An SQL expression: the value of job `job` from its episodes before `end` under an objective
// whose kind (reward, eval, steps, metric), metric name and window are `kind`, `metric` and
// `window`; each argument an SQL expression. reward, steps and a metric: the mean over the
// episodes [end - window, end), summed newest first (the order final_ma100 has always summed
// in, so the two agree to the bit); eval: the last greedy evaluation before `end`; env_steps:
// the steps of all its episodes before `end`. NULL where there is none.
std::string ObjectiveValueSql(std::string_view job, std::string_view end, std::string_view kind,
                              std::string_view metric, std::string_view window,
                              EpisodeLayout layout = EpisodeLayout::kBlocks);

// An SQL expression: the number of the episode after job `job`'s last stored one (NULL without).
std::string StoredEndSql(std::string_view job, EpisodeLayout layout = EpisodeLayout::kBlocks);

// An SQL expression: the mean steps of job `job`'s last 10 stored episodes (NULL without).
std::string RecentStepsSql(std::string_view job, EpisodeLayout layout = EpisodeLayout::kBlocks);

// What results shows of a job `job` (an SQL expression) from its stored episodes, as SQL
// expressions: the mean reward of its last 100 episodes (summed newest first), its best reward,
// its seconds in all (0 without episodes) and its last greedy evaluation; NULL where there is
// none. The store keeps them on an ended job's row (schema 7) and ResultsReader computes them for
// the other jobs from this one text, so the two agree to the bit.
struct JobResultsSql {
  std::string last100_mean, best_reward, total_seconds, last_eval;
};
JobResultsSql JobResultsOf(std::string_view job, EpisodeLayout layout = EpisodeLayout::kBlocks);

// The objectives table (a sweep's objectives, by position) and the job_scores view (each job's
// value of each of its sweep's objectives, from all its stored episodes), created when missing.
// Needs the jobs and episode_blocks tables.
std::string ObjectiveSchemaSql();

// The objective a sweep stored before objectives were (schema 4 and older) ranked by, as the
// views then decided it: eval when every job with episodes has a greedy evaluation, else
// reward; an SQL expression for the sweep whose id is `sweep`.
std::string LegacyObjectiveKindSql(std::string_view sweep,
                                   EpisodeLayout layout = EpisodeLayout::kBlocks);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_DATABASE_OBJECTIVE_SQL_H_
