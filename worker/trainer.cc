#include "worker/trainer.h"

#include <chrono>

#include "worker/a2c.h"
#include "worker/dqn.h"
#include "worker/qlearning.h"

namespace mcsweep {

Status Trainer::Mutate(const ParamSet& /*params*/) {
  return Status::InvalidArgument("this trainer takes no parameter change during a run");
}

Status CheckParamChange(const std::vector<ParamSpec>& specs, const ParamSet& from,
                        const ParamSet& to) {
  for (const ParamSpec& spec : specs) {
    const auto a = from.values().find(spec.name);
    const auto b = to.values().find(spec.name);
    const bool same = (a == from.values().end()) == (b == to.values().end()) &&
                      (a == from.values().end() || a->second == b->second);
    if (!same && !spec.can_change) {
      return Status::InvalidArgument(spec.name + " cannot change during a run");
    }
  }
  for (const auto& [name, value] : to.values()) {
    if (FindParamSpec(specs, name) == nullptr) {
      return Status::InvalidArgument("unknown parameter '" + name + "'");
    }
  }
  return Status::Ok();
}

const std::vector<TrainerInfo>& Trainers() {
  static const std::vector<TrainerInfo> kTrainers = {
      QLearningTrainerInfo(),
      DqnTrainerInfo(),
      A2cTrainerInfo(),
  };
  return kTrainers;
}

StatusOr<const TrainerInfo*> FindTrainer(std::string_view name) {
  std::string known;
  for (const TrainerInfo& info : Trainers()) {
    if (info.name == name) return &info;
    known += (known.empty() ? "" : ", ") + info.name;
  }
  return Status::InvalidArgument("unknown algorithm '" + std::string(name) +
                                 "'; expected one of " + known);
}

int64_t RunTrainer(Trainer& trainer, int64_t episodes, const EpisodeCallback& on_episode,
                   const std::atomic<bool>* stop) {
  using Clock = std::chrono::steady_clock;
  int64_t done = 0;
  while (done < episodes && !(stop != nullptr && stop->load(std::memory_order_relaxed))) {
    const auto start = Clock::now();
    EpisodeResult result = trainer.TrainEpisode();
    result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    ++done;
    if (on_episode && !on_episode(result)) break;
  }
  return done;
}

}  // namespace mcsweep
