// Trainer: the interface every learning algorithm implements, and the registry that finds one by
// name.
//
// A trainer is built from a validated ParamSet (see TrainerInfo::params) and a seed, and trains
// one episode per call to TrainEpisode(). Everything a trainer computes depends only on its
// parameters and seed, so the same pair gives the same episodes bit for bit on any machine and in
// any process; only the wall-clock `seconds` differs. A trainer is used by one thread at a time.
//
// Adding an algorithm means its declaration in common/algorithms/ (its config, parameters and
// cost, and a line in registry.cc's list), one new file here that defines its TrainerInfo from
// that, and one line in trainer.cc's list; a test holds the two lists to the same names in the
// same order.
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

#include "common/algorithms/registry.h"
#include "common/params.h"
#include "common/records.h"
#include "common/status.h"

namespace mcsweep {

class Trainer {
 public:
  virtual ~Trainer() = default;

  // Trains one more episode and returns its result (seconds left at 0: the runner times it).
  virtual EpisodeResult TrainEpisode() = 0;

  // The whole state between two episodes (tables or networks, optimiser moments, replay memory,
  // every random stream, the exploration schedule, the episode count) as a checkpoint
  // (worker/checkpoint.h). A trainer built with the same parameters and restored from it trains
  // the same episodes, bit for bit, as the one that saved it.
  virtual std::string SaveCheckpoint() const = 0;
  // Restores what SaveCheckpoint() wrote. InvalidArgument for a corrupt, truncated or foreign
  // checkpoint, or one of other parameters; the trainer must then not be used (build another).
  virtual Status RestoreCheckpoint(std::string_view checkpoint) = 0;

  // The trained agent as it stands (worker/model.h): what acts and is evaluated, without what
  // only learning needs. LoadModel() of it acts as this trainer's greedy policy does.
  virtual std::string SaveModel() const = 0;

  // Trains with `params` from the next episode on: the run's parameters with new values of some
  // that can change (ParamSpec::can_change; CheckParamChange() has checked that nothing else
  // differs). What a new value means is each trainer's to say (a new epsilon is the exploration
  // rate from here, decaying as before). A trainer built with `params` and restored from this
  // one's checkpoint trains the same episodes, bit for bit, as this one after Mutate(params):
  // population-based training takes the first way, a replay of its schedule the second.
  // InvalidArgument from a trainer that takes no change.
  virtual Status Mutate(const ParamSet& params);
};

// OK when `to` differs from `from` only in parameters of `specs` that can change; otherwise
// InvalidArgument naming the first that cannot ("bins cannot change during a run").
Status CheckParamChange(const std::vector<ParamSpec>& specs, const ParamSet& from,
                        const ParamSet& to);

// Called with every finished episode; return false to stop the run early.
using EpisodeCallback = std::function<bool(const EpisodeResult&)>;

// Trains `params`' "episodes" episodes (or until `stop` becomes true or the callback returns
// false), timing each one. Returns the number of episodes run.
int64_t RunTrainer(Trainer& trainer, int64_t episodes, const EpisodeCallback& on_episode,
                   const std::atomic<bool>* stop = nullptr);

// What a linear schedule (`lr_schedule: linear`) multiplies its start value by in 0-based
// `episode` of a run of `episodes`: from 1 at the first towards 0 at the end.
inline double LinearScheduleFactor(int64_t episode, int64_t episodes) {
  const double left = 1.0 - static_cast<double>(episode) /
                                static_cast<double>(episodes > 1 ? episodes : int64_t{1});
  return left > 0.0 ? left : 0.0;
}

// A trainer: its algorithm as common/algorithms/registry.h declares it (its name, environment,
// parameters and cost), and what builds one.
struct TrainerInfo : AlgorithmSpec {
  // Precondition: `params` was resolved against `this->params`.
  std::function<std::unique_ptr<Trainer>(const ParamSet& params, uint64_t seed)> create;
};

// All registered trainers, in a fixed order.
const std::vector<TrainerInfo>& Trainers();

// The trainer named `name`, or an InvalidArgument status listing the known names.
StatusOr<const TrainerInfo*> FindTrainer(std::string_view name);

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_TRAINER_H_
