// What a job's trained agent weighs: to say, when a job kept no model, that its agent was over
// what a worker sends with a job's end. The trainers know it (TrainedModelSize, which links
// them); the query side takes it as a ModelSizeFn from whoever links them, and without one says
// only what the sweep's models: rule keeps.
#ifndef MCSWEEP_CLIENT_AGENT_VIEW_MODEL_SIZE_H_
#define MCSWEEP_CLIENT_AGENT_VIEW_MODEL_SIZE_H_

#include <cstddef>
#include <functional>
#include <string>

#include "common/database/results_reader.h"

namespace mcsweep {

// The bytes of the model a trainer of `algorithm` makes for `job` (its parameters and seed); 0
// when unknown.
using ModelSizeFn = std::function<size_t(const std::string& algorithm, const JobResult& job)>;

// A ModelSizeFn: the model of a trainer built with the job's parameters and seed, untrained (its
// size does not depend on training); 0 for an algorithm that is no built-in trainer's or
// parameters that do not read back. Defined in trained_model_size.cc, which links the trainers.
size_t TrainedModelSize(const std::string& algorithm, const JobResult& job);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_AGENT_VIEW_MODEL_SIZE_H_
