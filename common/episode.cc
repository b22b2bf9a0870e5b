#include "common/episode.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "common/text.h"

namespace mcsweep {
namespace {

std::string BlankIfNan(double v) { return std::isnan(v) ? std::string() : FormatDouble(v); }

}  // namespace

std::array<std::string, kEpisodeColumns.size()> EpisodeFields(const EpisodeResult& e) {
  return {std::to_string(e.episode),  FormatDouble(e.total_reward), std::to_string(e.steps),
          e.reached_goal ? "1" : "0", BlankIfNan(e.epsilon),        FormatDouble(e.seconds),
          BlankIfNan(e.eval_reward)};
}

std::optional<std::string> EpisodeDifference(const EpisodeResult& stored,
                                             const EpisodeResult& now) {
  auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  auto by_name = [](std::vector<std::pair<std::string, double>> m) {
    std::sort(m.begin(), m.end());
    return m;
  };
  std::string what;
  if (now.episode != stored.episode)
    what = fmt::format("index {} for {}", now.episode, stored.episode);
  if (what.empty() && !(same(now.total_reward, stored.total_reward) && now.steps == stored.steps)) {
    what = fmt::format("reward {} and {} steps stored, {} and {} now", stored.total_reward,
                       stored.steps, now.total_reward, now.steps);
  }
  if (what.empty() &&
      (now.reached_goal != stored.reached_goal || !same(now.epsilon, stored.epsilon) ||
       !same(now.eval_reward, stored.eval_reward))) {
    what = "its goal, epsilon or evaluation differ";
  }
  if (what.empty() && by_name(now.metrics) != by_name(stored.metrics)) what = "its metrics differ";
  if (what.empty()) return std::nullopt;
  return fmt::format("episode {}: {}", stored.episode, what);
}

}  // namespace mcsweep
