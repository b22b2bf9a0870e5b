#include "client/agent_view/model_size.h"
#include "common/params.h"
#include "worker/trainer.h"

namespace mcsweep {

size_t TrainedModelSize(const std::string& algorithm, const JobResult& job) {
  auto info = FindTrainer(algorithm);
  if (!info.ok()) return 0;
  auto params = ParamSetFromJson(algorithm, (*info)->params, job.params_json);
  if (!params.ok()) return 0;
  // Within the limit for one job (checked when the sweep was submitted), so this fits too.
  return (*info)->create(*params, job.seed)->SaveModel().size();
}

}  // namespace mcsweep
