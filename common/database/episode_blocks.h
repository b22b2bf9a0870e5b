// How schema 8 stores episodes: a job's episodes in runs of consecutive indices ("blocks"), one
// row of `episode_blocks` each, every field a JSON array of the run's values in order. One row
// per batch instead of one per episode is what lets one coordinator store millions of episodes
// a second; the views `episodes` and `episode_metrics` give SQL the one-row-per-episode shape
// of the versions before. Values are written in shortest round-trip form, so each reads back
// to the bit, through SQLite's JSON functions or through DecodeEpisodeBlock.
#ifndef MCSWEEP_COMMON_DATABASE_EPISODE_BLOCKS_H_
#define MCSWEEP_COMMON_DATABASE_EPISODE_BLOCKS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/episode.h"
#include "common/status.h"

struct sqlite3_stmt;

namespace mcsweep {

// The most episodes a block holds: a longer run is stored as several. The views find a field's
// value by its index in the block's array, a walk along it, so a block stays short.
inline constexpr int64_t kMaxBlockEpisodes = 128;

// The table and the two views over it. Both views read every field with json_extract (SQLite
// 3.9 on), not the `->>` of 3.38, so an older SQLite still opens the file.
inline constexpr const char* kEpisodeBlocksSql = R"sql(
CREATE TABLE IF NOT EXISTS episode_blocks (
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  first_episode INTEGER NOT NULL,
  episodes INTEGER NOT NULL CHECK (episodes BETWEEN 1 AND 128),
  total_reward TEXT NOT NULL,
  steps TEXT NOT NULL,
  reached_goal TEXT NOT NULL,
  epsilon TEXT,
  seconds TEXT NOT NULL,
  eval_reward TEXT,
  metrics TEXT,
  PRIMARY KEY (job_id, first_episode)
);
CREATE VIEW IF NOT EXISTS episodes AS
  SELECT b.job_id AS job_id, b.first_episode + r.key AS episode, r.value AS total_reward,
         json_extract(b.steps, '$[' || r.key || ']') AS steps,
         json_extract(b.reached_goal, '$[' || r.key || ']') AS reached_goal,
         json_extract(b.epsilon, '$[' || r.key || ']') AS epsilon,
         json_extract(b.seconds, '$[' || r.key || ']') AS seconds,
         json_extract(b.eval_reward, '$[' || r.key || ']') AS eval_reward
  FROM episode_blocks b, json_each(b.total_reward) r;
CREATE VIEW IF NOT EXISTS episode_metrics AS
  SELECT b.job_id AS job_id, b.first_episode + v.key AS episode, m.key AS name, v.value AS value
  FROM episode_blocks b, json_each(b.metrics) m, json_each(m.value) v
  WHERE v.type <> 'null';
)sql";

// A block's fields as the text of their columns. A nullable column is nullopt (SQL NULL) when
// no episode of the block has the field: epsilon, eval_reward, metrics.
struct EpisodeBlockText {
  std::string total_reward, steps, reached_goal, seconds;
  std::optional<std::string> epsilon, eval_reward;
  // {"name": [value or null, ...], ...}: each metric some episode of the block has, in the order
  // they first appear, null where an episode has not that one.
  std::optional<std::string> metrics;
};

// The text of `n` episodes of consecutive indices from `rows` (1 <= n <= kMaxBlockEpisodes).
// InvalidArgument for a field JSON cannot hold (a reward, a time or a metric not finite, an
// evaluation reward infinite, a metric's name that needs escaping), which the claim checks
// refuse before.
Status EncodeEpisodeBlock(const EpisodeResult* rows, size_t n, EpisodeBlockText* out);

// Binds the block's columns, total_reward to metrics in the table's order, to parameters
// [first, first + 7) of `s`, NULL where nullopt. The text is `t`'s, not copied: it must live until
// the statement has run.
void BindEpisodeBlock(sqlite3_stmt* s, int first, const EpisodeBlockText& t);

// A stored block's columns, as read (nullopt: NULL).
struct EpisodeBlockView {
  int64_t first_episode = 0;
  int64_t episodes = 0;
  std::string_view total_reward, steps, reached_goal, seconds;
  std::optional<std::string_view> epsilon, eval_reward, metrics;
};

// Appends the block's episodes to `out`, in order (NaN where a field is null). InvalidArgument
// when it is not what EncodeEpisodeBlock writes, or its arrays' lengths are not its count.
Status DecodeEpisodeBlock(const EpisodeBlockView& block, std::vector<EpisodeResult>* out);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_DATABASE_EPISODE_BLOCKS_H_
