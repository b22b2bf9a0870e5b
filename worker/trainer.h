// Trainer: the interface every learning algorithm implements, and the registry that finds one by
// name.
//
// A trainer is built from a validated ParamSet (see TrainerInfo::params) and a seed, and trains
// one episode per call to TrainEpisode(). Everything a trainer computes depends only on its
// parameters and seed, so the same pair gives the same episodes bit for bit on any machine and in
// any process; only the wall-clock `seconds` differs. A trainer is used by one thread at a time.
//
// Adding an algorithm means one new file that defines a TrainerInfo, and one line in
// trainer.cc's registry list.
#ifndef MCSWEEP_WORKER_TRAINER_H_
#define MCSWEEP_WORKER_TRAINER_H_

#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/params.h"
#include "common/records.h"
#include "common/status.h"

namespace mcsweep {

class Trainer {
 public:
  virtual ~Trainer() = default;

  // Trains one more episode and returns its result (seconds left at 0: the runner times it).
  virtual EpisodeResult TrainEpisode() = 0;
};

// Called with every finished episode; return false to stop the run early.
using EpisodeCallback = std::function<bool(const EpisodeResult&)>;

// Trains `params`' "episodes" episodes (or until `stop` becomes true or the callback returns
// false), timing each one. Returns the number of episodes run.
int64_t RunTrainer(Trainer& trainer, int64_t episodes, const EpisodeCallback& on_episode,
                   const std::atomic<bool>* stop = nullptr);

// Parameters every trainer has.
inline constexpr std::string_view kEpisodesParam = "episodes";
inline constexpr std::string_view kMaxStepsParam = "max_steps";

struct TrainerInfo {
  std::string name;         // "qlearning"
  std::string environment;  // "MountainCar-v0"
  std::string summary;      // one line for --help
  std::vector<ParamSpec> params;  // episodes and max_steps included
  // Reports also plot steps per episode: where the reward does not show how long an episode
  // took (the continuous car's reward is about the goal bonus, not the steps).
  bool plots_steps = false;
  // Precondition: `params` was resolved against `this->params`.
  std::function<std::unique_ptr<Trainer>(const ParamSet& params, uint64_t seed)> create;
};

// All registered trainers, in a fixed order.
const std::vector<TrainerInfo>& Trainers();

// The trainer named `name`, or an InvalidArgument status listing the known names.
StatusOr<const TrainerInfo*> FindTrainer(std::string_view name);

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_TRAINER_H_
