#include "coordinator/episode_validation.h"

#include <fmt/format.h>

#include <cmath>
#include <set>

#include "common/program_params.h"

namespace mcsweep {
namespace {

constexpr const char* kDiscrete = "MountainCar-v0";
constexpr const char* kContinuous = "MountainCarContinuous-v0";
// Gymnasium's time limits, at which greedy evaluations are cut.
constexpr double kDiscreteEvalSteps = 200;
constexpr double kGoalReward = 100;
// The most steps a program's episode may claim (the protocol's bound).
constexpr int64_t kMaxProgramSteps = 1000000000;

Status Bad(const EpisodeResult& e, const std::string& what) {
  return Status::InvalidArgument(fmt::format("episode {}: {}", e.episode, what));
}

Status CheckDiscrete(const EpisodeBounds& b, const EpisodeResult& e) {
  if (e.total_reward != -static_cast<double>(e.steps)) {
    return Bad(e,
               fmt::format("total reward {} is not minus its {} steps", e.total_reward, e.steps));
  }
  if (!std::isnan(e.eval_reward) &&
      !(e.eval_reward >= -kDiscreteEvalSteps && e.eval_reward <= -1)) {
    return Bad(e, fmt::format("evaluation reward {} outside [-200, -1]", e.eval_reward));
  }
  (void)b;
  return Status::Ok();
}

Status CheckContinuous(const EpisodeResult& e) {
  const double most = e.reached_goal ? kGoalReward : 0;
  if (!(e.total_reward <= most)) {
    return Bad(e, fmt::format("total reward {} above {}, the most it can be{}", e.total_reward,
                              most, e.reached_goal ? "" : " without the goal"));
  }
  if (!std::isnan(e.eval_reward) && !(e.eval_reward <= kGoalReward)) {
    return Bad(e, fmt::format("evaluation reward {} above 100", e.eval_reward));
  }
  return Status::Ok();
}

// A program's episode: what the protocol lets it say (docs/programs.md).
Status CheckProgramEpisode(const EpisodeResult& e) {
  if (e.steps < 0 || e.steps > kMaxProgramSteps) {
    return Bad(e, fmt::format("{} steps outside [0, {}]", e.steps, kMaxProgramSteps));
  }
  if (!std::isfinite(e.total_reward)) return Bad(e, "total reward not finite");
  if (!(e.seconds >= 0) || !std::isfinite(e.seconds)) return Bad(e, "seconds not a time");
  if (e.reached_goal || !std::isnan(e.epsilon) || !std::isnan(e.eval_reward)) {
    return Bad(e, "a program's episode has no goal flag, epsilon or evaluation");
  }
  if (e.metrics.size() > kMaxProgramMetrics) {
    return Bad(e, fmt::format("{} metrics, at most {}", e.metrics.size(), kMaxProgramMetrics));
  }
  std::set<std::string_view> names;
  for (const auto& [name, value] : e.metrics) {
    if (!IsMetricName(name) || !names.insert(name).second) {
      return Bad(e, "a metric's name is not a metric name, or is given twice");
    }
    if (!std::isfinite(value)) return Bad(e, "metric " + name + " not finite");
  }
  return Status::Ok();
}

}  // namespace

Status CheckEpisodeClaim(const EpisodeBounds& b, const EpisodeResult& e) {
  if (e.episode < 0 || e.episode >= b.episodes) {
    return Bad(e, fmt::format("index outside [0, {})", b.episodes));
  }
  if (b.environment == kProgramEnvironment) return CheckProgramEpisode(e);
  if (!e.metrics.empty()) return Bad(e, "metrics from a built-in trainer");
  if (e.steps < 1 || e.steps > b.max_steps) {
    return Bad(e, fmt::format("{} steps outside [1, {}]", e.steps, b.max_steps));
  }
  if (!e.reached_goal && e.steps != b.max_steps) {
    return Bad(e, fmt::format("ended after {} steps without the goal or the step limit {}", e.steps,
                              b.max_steps));
  }
  if (!std::isfinite(e.total_reward)) return Bad(e, "total reward not finite");
  if (!(e.seconds >= 0) || !std::isfinite(e.seconds)) return Bad(e, "seconds not a time");
  if (!std::isnan(e.epsilon) && !(e.epsilon >= 0 && e.epsilon <= 1)) {
    return Bad(e, fmt::format("epsilon {} outside [0, 1]", e.epsilon));
  }
  if (std::isinf(e.eval_reward)) return Bad(e, "evaluation reward not finite");
  if (b.environment == kDiscrete) return CheckDiscrete(b, e);
  if (b.environment == kContinuous) return CheckContinuous(e);
  return Status::Ok();
}

Status CheckBatchClaim(const EpisodeBounds& bounds, const std::vector<EpisodeResult>& batch) {
  for (size_t i = 0; i < batch.size(); ++i) {
    if (i > 0 && batch[i].episode != batch[i - 1].episode + 1) {
      return Bad(batch[i], fmt::format("follows episode {} in its batch", batch[i - 1].episode));
    }
    MCSWEEP_RETURN_IF_ERROR(CheckEpisodeClaim(bounds, batch[i]));
  }
  return Status::Ok();
}

Status CheckReplay(ResultsReader& reader, int64_t job_id, int64_t episodes_stored,
                   const std::vector<EpisodeResult>& rows) {
  if (rows.empty() || rows.front().episode >= episodes_stored) return Status::Ok();
  // The stored episodes among the batch's, matched by index: what is stored need not be one run
  // of indices (a batch lost in a coordinator's crash comes again after later ones were stored).
  auto stored =
      reader.EpisodesPage(job_id, rows.front().episode, static_cast<int64_t>(rows.size()));
  if (!stored.ok()) return Status::Ok();  // unreadable now: the insert keeps what is stored
  size_t at = 0;
  for (const EpisodeResult& was : *stored) {
    while (at < rows.size() && rows[at].episode < was.episode) ++at;
    if (at == rows.size()) break;
    if (rows[at].episode != was.episode) continue;
    if (auto why = EpisodeDifference(was, rows[at])) {
      return Status::InvalidArgument(
          *why +
          " (came again unlike the one stored): the run is not deterministic for its "
          "seed, or this machine computes otherwise");
    }
  }
  return Status::Ok();
}

}  // namespace mcsweep
