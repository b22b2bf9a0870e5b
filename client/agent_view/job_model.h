// A job's stored model, checked and loaded, or refused with the reason a user can act on: an
// unknown job, a cancelled one, one whose sweep's models: rule did not keep it, a program's that
// named no artifact, a program's artifact where an agent must act, a model that does not load
// (another format version, corrupt). For the agent commands and the dashboard.
#ifndef MCSWEEP_CLIENT_AGENT_VIEW_JOB_MODEL_H_
#define MCSWEEP_CLIENT_AGENT_VIEW_JOB_MODEL_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "client/agent_view/model_size.h"
#include "common/database/results_reader.h"
#include "common/status.h"
#include "worker/model.h"
#include "worker/models/program_artifact.h"

namespace mcsweep {

struct JobModel {
  JobResult job;
  StoredModel stored;
  std::unique_ptr<AgentModel> model;
};

// InvalidArgument (exit 2) for a cancelled job, one without a model (saying why) and a model
// that does not load; NotFound for an unknown job.
StatusOr<JobModel> LoadJobModel(ResultsReader& reader, int64_t job_id,
                                const ModelSizeFn& model_size = nullptr);
// The same for a job whose row (of sweep `sweep_id`) the caller has read already.
StatusOr<JobModel> LoadJobModel(ResultsReader& reader, const JobResult& job, int64_t sweep_id,
                                const ModelSizeFn& model_size = nullptr);

// A program's job's agent: the file it named (or its last checkpoint), as it was written.
struct JobArtifact {
  JobResult job;
  ProgramArtifact artifact;
};
// Refused as LoadJobModel refuses, and for a built-in trainer's agent; NotFound for an unknown
// job.
StatusOr<JobArtifact> LoadJobArtifact(ResultsReader& reader, int64_t job_id);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_AGENT_VIEW_JOB_MODEL_H_
