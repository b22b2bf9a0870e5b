#include "client/agent_view/job_model.h"

#include <fmt/format.h>

#include <string>

#include "common/algorithms/registry.h"
#include "common/sweep_spec.h"
#include "worker/model.h"

namespace mcsweep {
namespace {

// Why a job that ended as `job` is has no model when its trained agent, as its trainer makes one
// with its parameters, is over what a worker sends with a job's end; "" when it is not.
std::string TooBigToSend(const std::string& algorithm, const JobResult& job,
                         const ModelSizeFn& model_size) {
  if (!model_size) return "";
  const size_t bytes = model_size(algorithm, job);
  if (bytes <= kMaxModelBytes) return "";
  return fmt::format(
      " (its trained agent is {} bytes, over the {} a worker sends with a job's end: none was "
      "kept whatever the sweep's models: rule says; fewer bins or smaller layers make one that is)",
      bytes, kMaxModelBytes);
}

// What the sweep's models: rule keeps, in words, from its stored file; or why the job's agent
// was too big to keep.
std::string KeptByRule(ResultsReader& reader, int64_t sweep_id, const JobResult& job,
                       const ModelSizeFn& model_size) {
  auto sweep = reader.GetSweep(sweep_id);
  if (!sweep.ok()) return "";
  if (std::string why = TooBigToSend(sweep->algorithm, job, model_size); !why.empty()) {
    return why;
  }
  auto spec = ParseSweepSpec(sweep->spec_text, sweep->name, RegisteredAlgorithms());
  if (!spec.ok()) return "";
  const ModelsRule& rule = spec->models;
  const std::string which = "; sweep " + std::to_string(sweep_id) + " keeps ";
  if (rule.keep == ModelsRule::Keep::kNone) return which + "none (models: none)";
  const std::string n = rule.best == 1 ? "" : std::to_string(rule.best) + " ";
  if (rule.per_configuration) {
    return which + "the models of the " + n + (rule.best == 1 ? "best job" : "best jobs") +
           " of each configuration (models: in its file)";
  }
  return which + "the models of the jobs of its " + n +
         (rule.best == 1 ? "best configuration" : "best configurations") + " (models: in its file)";
}

}  // namespace

StatusOr<JobModel> LoadJobModel(ResultsReader& reader, int64_t job_id,
                                const ModelSizeFn& model_size) {
  auto sweep_id = reader.SweepOfJob(job_id);
  if (!sweep_id.ok()) return sweep_id.status();
  auto results = reader.Results(*sweep_id);
  if (!results.ok()) return results.status();
  for (const JobResult& r : *results) {
    if (r.job_id == job_id) return LoadJobModel(reader, r, *sweep_id, model_size);
  }
  return Status::NotFound("no job " + std::to_string(job_id));
}

StatusOr<JobModel> LoadJobModel(ResultsReader& reader, const JobResult& job, int64_t sweep_id,
                                const ModelSizeFn& model_size) {
  const int64_t job_id = job.job_id;
  JobModel out;
  out.job = job;
  if (out.job.status == JobStatus::kCancelled) {
    return Status::InvalidArgument(
        fmt::format("job {} was cancelled after {} episodes; a cancelled job's agent is not kept",
                    job_id, out.job.episodes));
  }
  auto stored = reader.Model(job_id);
  if (!stored.ok()) return stored.status();
  if (!stored->has_value()) {
    std::string why;
    if (out.job.status == JobStatus::kFailed) {
      why = " (it failed: a failed job keeps none)";
    } else if (IsFinal(out.job.status) || out.job.status == JobStatus::kPaused) {
      why = KeptByRule(reader, sweep_id, out.job, model_size);
    } else {
      why = fmt::format(" yet (it is {}; its agent is kept when it ends)",
                        JobStatusName(out.job.status));
    }
    return Status::InvalidArgument(fmt::format("job {} has no stored model{}", job_id, why));
  }
  out.stored = std::move(**stored);
  auto model = LoadModel(out.stored.data);
  if (!model.ok()) return model.status().WithContext("job " + std::to_string(job_id));
  // A model of another trainer than the job's is no agent of that job, however well it loads.
  auto sweep = reader.GetSweep(sweep_id);
  if (!sweep.ok()) return sweep.status();
  if ((*model)->algorithm() != sweep->algorithm) {
    return Status::InvalidArgument(fmt::format(
        "job {}: its stored model is a {} agent, but the job is of {}; the database was changed",
        job_id, (*model)->algorithm(), sweep->algorithm));
  }
  out.model = std::move(model).value();
  return out;
}

}  // namespace mcsweep
