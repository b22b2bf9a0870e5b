// What the fuzz targets and their seed maker share: the registered algorithms as a sweep file
// sees them, the job check `run` and the coordinator apply, and the small trainers whose
// checkpoints the checkpoint target restores (small so that each input runs in about a
// millisecond; a checkpoint holds its trainer's parameters, so the seeds use the same ones).
#ifndef MCSWEEP_TESTS_FUZZ_FUZZ_SETUP_H_
#define MCSWEEP_TESTS_FUZZ_FUZZ_SETUP_H_

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/params.h"
#include "common/sweep_expansion.h"
#include "common/sweep_spec.h"
#include "worker/trainer.h"

namespace mcsweep::fuzz {

inline const AlgorithmParams& Algorithms() {
  static const AlgorithmParams* algorithms = [] {
    auto* a = new AlgorithmParams;
    for (const TrainerInfo& t : Trainers()) (*a)[t.name] = t.params;
    return a;
  }();
  return *algorithms;
}

inline JobCheck MemoryCheck() {
  return [](const std::string& algorithm, const ParamSet& params) -> Status {
    auto trainer = FindTrainer(algorithm);
    if (!trainer.ok()) return trainer.status();
    if (!(*trainer)->cost) return Status::Ok();
    return CheckJobCost((*trainer)->cost(params), kMaxJobBytes, "the limit for one job");
  };
}

// The trainer the checkpoint target restores into: the `index`th registered one (mod their
// count), with small networks and short episodes.
inline std::unique_ptr<Trainer> SmallTrainer(size_t index) {
  const TrainerInfo& info = Trainers()[index % Trainers().size()];
  std::vector<std::pair<std::string, ParamValue>> overrides = {{"max_steps", int64_t{30}}};
  if (info.name == "dqn") {
    overrides.emplace_back("hidden", std::vector<int64_t>{8, 8});
    overrides.emplace_back("batch_size", int64_t{8});
    overrides.emplace_back("replay_size", int64_t{200});
  } else if (info.name == "a2c") {
    overrides.emplace_back("actor_hidden", std::vector<int64_t>{8});
    overrides.emplace_back("critic_hidden", std::vector<int64_t>{8});
  } else if (info.name == "qlearning") {
    overrides.emplace_back("bins", int64_t{6});
  }
  auto params = ResolveParams(info.name, info.params, overrides);
  if (!params.ok()) return nullptr;
  return info.create(*params, 7);
}

}  // namespace mcsweep::fuzz

#endif  // MCSWEEP_TESTS_FUZZ_FUZZ_SETUP_H_
