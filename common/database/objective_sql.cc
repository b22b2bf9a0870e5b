#include "common/database/objective_sql.h"

#include <fmt/format.h>

namespace mcsweep {

std::string ObjectiveValueSql(std::string_view job, std::string_view end, std::string_view kind,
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

JobResultsSql JobResultsOf(std::string_view job) {
  const std::string j(job);
  return {
      "(SELECT AVG(total_reward) FROM (SELECT total_reward FROM episodes e WHERE e.job_id = " + j +
          " ORDER BY e.episode DESC LIMIT 100))",
      "(SELECT MAX(total_reward) FROM episodes e WHERE e.job_id = " + j + ")",
      "(SELECT COALESCE(SUM(seconds), 0) FROM episodes e WHERE e.job_id = " + j + ")",
      "(SELECT e.eval_reward FROM episodes e WHERE e.job_id = " + j +
          " AND e.episode = (SELECT MAX(e2.episode) FROM episodes e2 WHERE e2.job_id = " + j +
          " AND e2.eval_reward IS NOT NULL))",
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
FROM (SELECT id, sweep_id,
        (SELECT MAX(e.episode) + 1 FROM episodes e WHERE e.job_id = jobs.id) AS stored_end
      FROM jobs) j
JOIN objectives o ON o.sweep_id = j.sweep_id;
)sql";
}

std::string LegacyObjectiveKindSql(std::string_view sweep) {
  return fmt::format(
      "(CASE WHEN EXISTS (SELECT 1 FROM jobs j WHERE j.sweep_id = {0} AND j.episodes > 0) AND "
      "NOT EXISTS (SELECT 1 FROM jobs j WHERE j.sweep_id = {0} AND j.episodes > 0 AND NOT EXISTS "
      "(SELECT 1 FROM episodes e WHERE e.job_id = j.id AND e.eval_reward IS NOT NULL)) "
      "THEN 'eval' ELSE 'reward' END)",
      sweep);
}

}  // namespace mcsweep
