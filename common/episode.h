// An episode as a trainer produces it, the store keeps it and the CSV spells it, and an episode
// of a stored agent's evaluation. Plain values and pure functions, safe from any thread.
#ifndef MCSWEEP_COMMON_EPISODE_H_
#define MCSWEEP_COMMON_EPISODE_H_

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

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
  // built-in trainers. Stored with the episode, in its block (the episode_metrics view).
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

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_EPISODE_H_
