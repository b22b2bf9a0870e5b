#include "worker/trainer.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>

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

AlgorithmParams RegisteredAlgorithms() {
  AlgorithmParams out;
  for (const TrainerInfo& t : Trainers()) out[t.name] = t.params;
  return out;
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

std::string LayersText(const std::vector<int64_t>& sizes) {
  const bool equal = std::all_of(sizes.begin(), sizes.end(),
                                 [&](int64_t s) { return s == sizes.front(); });
  if (sizes.size() > 4 && equal) return fmt::format("{} x {}", sizes.front(), sizes.size());
  return fmt::format("{}", fmt::join(sizes, ", "));
}

std::string FormatBytes(int64_t bytes) {
  const double b = static_cast<double>(bytes);
  if (b >= double(int64_t{1} << 30)) return fmt::format("{:.1f} GiB", b / double(int64_t{1} << 30));
  if (b >= double(1 << 20)) return fmt::format("{:.1f} MiB", b / double(1 << 20));
  if (b >= double(1 << 10)) return fmt::format("{:.1f} KiB", b / double(1 << 10));
  return fmt::format("{} B", bytes);
}

Status CheckJobCost(const JobCost& cost, int64_t limit, const std::string& limit_name) {
  if (cost.bytes <= limit) return Status::Ok();
  return Status::InvalidArgument(fmt::format("a job would need about {} ({}); {} is {}",
                                             FormatBytes(cost.bytes), cost.what, limit_name,
                                             FormatBytes(limit)));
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
