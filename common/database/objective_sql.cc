#include "common/database/objective_sql.h"

#include <fmt/format.h>

#include "common/database/episode_blocks.h"

namespace mcsweep {

namespace {

// Rows of job `job`'s blocks each with one value of its field `column` (`r.value`) at episode
// `e` (b.first_episode + r.key); `blocks` narrows the blocks read (an SQL condition on b).
std::string BlockValues(std::string_view column, std::string_view job, std::string_view blocks) {
  return fmt::format(
      "FROM episode_blocks b, json_each(b.{0}) r WHERE b.job_id = {1}{2} AND r.type <> 'null'",
      column, job, blocks);
}

std::string RowsObjectiveValue(std::string_view job, std::string_view end, std::string_view kind,
                               std::string_view metric, std::string_view window) {
  // A constant LIMIT keeps the subquery's order: SQLite may drop an ORDER BY without one.
  const auto mean = [&](std::string_view column, std::string_view table, std::string_view extra) {
    return fmt::format(
        "(SELECT AVG(w.v) FROM (SELECT x.{0} AS v FROM {1} x WHERE x.job_id = {2}{3} AND "
        "x.episode < {4} AND x.episode >= {4} - {5} ORDER BY x.episode DESC LIMIT "
        "9223372036854775807) w)",
        column, table, job, extra, end, window);
  };
  return fmt::format(
      "(CASE {0} WHEN 'eval' THEN (SELECT x.eval_reward FROM episodes x WHERE x.job_id = {1} AND "
      "x.episode < {2} AND x.eval_reward IS NOT NULL ORDER BY x.episode DESC LIMIT 1) "
      "WHEN 'steps' THEN {3} WHEN 'metric' THEN {4} WHEN 'env_steps' THEN (SELECT "
      "CAST(SUM(x.steps) AS REAL) FROM episodes x WHERE x.job_id = {1} AND x.episode < {2}) "
      "ELSE {5} END)",
      kind, job, end, mean("steps", "episodes", ""),
      mean("value", "episode_metrics", fmt::format(" AND x.name = {}", metric)),
      mean("total_reward", "episodes", ""));
}

std::string BlocksObjectiveValue(std::string_view job, std::string_view end, std::string_view kind,
                                 std::string_view metric, std::string_view window) {
  // The blocks that may hold an episode of [end - window, end): a range of the primary key.
  const std::string in_window = fmt::format(
      " AND b.first_episode < {0} AND b.first_episode > {0} - {1} - {2} AND b.first_episode + "
      "r.key < {0} AND b.first_episode + r.key >= {0} - {1}",
      end, window, kMaxBlockEpisodes);
  const auto mean = [&](std::string_view column) {
    return fmt::format(
        "(SELECT AVG(w.v) FROM (SELECT r.value AS v {} ORDER BY b.first_episode DESC, r.key DESC "
        "LIMIT 9223372036854775807) w)",
        BlockValues(column, job, in_window));
  };
  const std::string before_end =
      fmt::format(" AND b.first_episode < {0} AND b.first_episode + r.key < {0}", end);
  return fmt::format(
      "(CASE {0} WHEN 'eval' THEN (SELECT r.value {1} ORDER BY b.first_episode DESC, r.key DESC "
      "LIMIT 1) WHEN 'steps' THEN {2} WHEN 'metric' THEN {3} WHEN 'env_steps' THEN (SELECT "
      "CAST(SUM(r.value) AS REAL) {4}) ELSE {5} END)",
      kind, BlockValues("eval_reward", job, before_end + " AND b.eval_reward IS NOT NULL"),
      mean("steps"), mean(fmt::format("metrics, '$.\"' || {} || '\"'", metric)),
      BlockValues("steps", job, before_end), mean("total_reward"));
}

}  // namespace

std::string ObjectiveValueSql(std::string_view job, std::string_view end, std::string_view kind,
                              std::string_view metric, std::string_view window,
                              EpisodeLayout layout) {
  return layout == EpisodeLayout::kRows ? RowsObjectiveValue(job, end, kind, metric, window)
                                        : BlocksObjectiveValue(job, end, kind, metric, window);
}

std::string StoredEndSql(std::string_view job, EpisodeLayout layout) {
  if (layout == EpisodeLayout::kRows) {
    return fmt::format("(SELECT MAX(e.episode) + 1 FROM episodes e WHERE e.job_id = {})", job);
  }
  return fmt::format(
      "(SELECT b.first_episode + b.episodes FROM episode_blocks b WHERE b.job_id = {} ORDER BY "
      "b.first_episode DESC LIMIT 1)",
      job);
}

std::string RecentStepsSql(std::string_view job, EpisodeLayout layout) {
  if (layout == EpisodeLayout::kRows) {
    return fmt::format(
        "(SELECT AVG(steps) FROM (SELECT steps FROM episodes e WHERE e.job_id = {} ORDER BY "
        "episode DESC LIMIT 10))",
        job);
  }
  return fmt::format(
      "(SELECT AVG(v) FROM (SELECT r.value AS v {} ORDER BY b.first_episode DESC, r.key DESC "
      "LIMIT 10))",
      BlockValues("steps", job, ""));
}

JobResultsSql JobResultsOf(std::string_view job, EpisodeLayout layout) {
  const std::string j(job);
  if (layout == EpisodeLayout::kRows) {
    return {
        "(SELECT AVG(total_reward) FROM (SELECT total_reward FROM episodes e WHERE e.job_id = " +
            j + " ORDER BY e.episode DESC LIMIT 100))",
        "(SELECT MAX(total_reward) FROM episodes e WHERE e.job_id = " + j + ")",
        "(SELECT COALESCE(SUM(seconds), 0) FROM episodes e WHERE e.job_id = " + j + ")",
        "(SELECT e.eval_reward FROM episodes e WHERE e.job_id = " + j +
            " AND e.episode = (SELECT MAX(e2.episode) FROM episodes e2 WHERE e2.job_id = " + j +
            " AND e2.eval_reward IS NOT NULL))",
    };
  }
  // In the rows' order (a job's blocks by first episode, each in its order), as above.
  return {
      "(SELECT AVG(v) FROM (SELECT r.value AS v " + BlockValues("total_reward", j, "") +
          " ORDER BY b.first_episode DESC, r.key DESC LIMIT 100))",
      "(SELECT MAX(r.value) " + BlockValues("total_reward", j, "") + ")",
      "(SELECT COALESCE(SUM(r.value), 0) " + BlockValues("seconds", j, "") + ")",
      "(SELECT r.value " + BlockValues("eval_reward", j, " AND b.eval_reward IS NOT NULL") +
          " ORDER BY b.first_episode DESC, r.key DESC LIMIT 1)",
  };
}

std::string ObjectiveSchemaSql() {
  return R"sql(
CREATE TABLE IF NOT EXISTS objectives (
  sweep_id INTEGER NOT NULL REFERENCES sweeps(id),
  position INTEGER NOT NULL,
  kind TEXT NOT NULL CHECK (kind IN ('reward', 'eval', 'steps', 'metric', 'env_steps')),
  metric TEXT,
  mode TEXT NOT NULL CHECK (mode IN ('max', 'min')),
  last_episodes INTEGER NOT NULL CHECK (last_episodes >= 1),
  over_seeds TEXT NOT NULL,
  PRIMARY KEY (sweep_id, position)
) WITHOUT ROWID;
CREATE VIEW IF NOT EXISTS job_scores AS
SELECT j.id AS job_id, j.sweep_id AS sweep_id, o.position AS position, o.mode AS mode, )sql" +
         ObjectiveValueSql("j.id", "j.stored_end", "o.kind", "o.metric", "o.last_episodes") +
         R"sql( AS value
FROM (SELECT id, sweep_id, )sql" +
         StoredEndSql("jobs.id") + R"sql( AS stored_end FROM jobs) j
JOIN objectives o ON o.sweep_id = j.sweep_id;
)sql";
}

std::string LegacyObjectiveKindSql(std::string_view sweep, EpisodeLayout layout) {
  const std::string evaluated =
      layout == EpisodeLayout::kRows
          ? "(SELECT 1 FROM episodes e WHERE e.job_id = j.id AND e.eval_reward IS NOT NULL)"
          : "(SELECT 1 FROM episode_blocks b WHERE b.job_id = j.id AND b.eval_reward IS NOT NULL)";
  return fmt::format(
      "(CASE WHEN EXISTS (SELECT 1 FROM jobs j WHERE j.sweep_id = {0} AND j.episodes > 0) AND "
      "NOT EXISTS (SELECT 1 FROM jobs j WHERE j.sweep_id = {0} AND j.episodes > 0 AND NOT EXISTS "
      "{1}) THEN 'eval' ELSE 'reward' END)",
      sweep, evaluated);
}

}  // namespace mcsweep
