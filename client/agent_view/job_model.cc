#include "client/agent_view/job_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "common/algorithms/registry.h"
#include "common/model_retention.h"
#include "common/program_params.h"
#include "common/sweep_spec.h"
#include "worker/model.h"
#include "worker/models/program_artifact.h"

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

// What the sweep's models: rule keeps, in words.
std::string RuleInWords(int64_t sweep_id, const ModelsRule& rule) {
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

// Why a job that ended (or paused) has no model: its agent too big to send, the sweep's models:
// rule (only when the rule, ranking the sweep as it does, drops this job), or, the rule keeping
// it, that none came: a program that named no artifact and wrote no checkpoint.
std::string NoModelReason(ResultsReader& reader, int64_t sweep_id, const JobResult& job,
                          const ModelSizeFn& model_size) {
  auto sweep = reader.GetSweep(sweep_id);
  if (!sweep.ok()) return "";
  const bool program = sweep->algorithm == kProgramAlgorithm;
  if (!program) {
    if (std::string why = TooBigToSend(sweep->algorithm, job, model_size); !why.empty()) {
      return why;
    }
  }
  auto spec = ParseSweepSpec(sweep->spec_text, sweep->name, RegisteredAlgorithms());
  if (!spec.ok()) return "";
  const ModelsRule& rule = spec->models;
  auto results = reader.Results(sweep_id);
  auto objectives = reader.Objectives(sweep_id);
  if (!results.ok() || !objectives.ok() || objectives->empty()) return RuleInWords(sweep_id, rule);
  const std::vector<int64_t> dropped = ModelsToDrop(*results, rule, objectives->front());
  if (std::find(dropped.begin(), dropped.end(), job.job_id) != dropped.end()) {
    return RuleInWords(sweep_id, rule);
  }
  if (program) {
    return " (its program named no artifact and wrote no checkpoint at its end: a program's "
           "agent is the file its {\"artifact\": PATH, \"episode\": i} line names, else its last "
           "checkpoint; see docs/programs.md)";
  }
  return " (none came with its end)";
}

// The job's stored model, or why there is none.
StatusOr<StoredModel> StoredOrWhy(ResultsReader& reader, const JobResult& job, int64_t sweep_id,
                                  const ModelSizeFn& model_size) {
  const int64_t job_id = job.job_id;
  if (job.status == JobStatus::kCancelled) {
    return Status::InvalidArgument(
        fmt::format("job {} was cancelled after {} episodes; a cancelled job's agent is not kept",
                    job_id, job.episodes));
  }
  auto stored = reader.Model(job_id);
  if (!stored.ok()) return stored.status();
  if (stored->has_value()) return std::move(**stored);
  std::string why;
  if (job.status == JobStatus::kFailed) {
    why = " (it failed: a failed job keeps none)";
  } else if (IsFinal(job.status) || job.status == JobStatus::kPaused) {
    why = NoModelReason(reader, sweep_id, job, model_size);
  } else {
    why = fmt::format(" yet (it is {}; its agent is kept when it ends)", JobStatusName(job.status));
  }
  return Status::InvalidArgument(fmt::format("job {} has no stored model{}", job_id, why));
}

// The row of `job_id`, and its sweep.
StatusOr<std::pair<JobResult, int64_t>> JobRow(ResultsReader& reader, int64_t job_id) {
  auto sweep_id = reader.SweepOfJob(job_id);
  if (!sweep_id.ok()) return sweep_id.status();
  auto results = reader.Results(*sweep_id);
  if (!results.ok()) return results.status();
  for (const JobResult& r : *results) {
    if (r.job_id == job_id) return std::make_pair(r, *sweep_id);
  }
  return Status::NotFound("no job " + std::to_string(job_id));
}

}  // namespace

StatusOr<JobModel> LoadJobModel(ResultsReader& reader, int64_t job_id,
                                const ModelSizeFn& model_size) {
  auto row = JobRow(reader, job_id);
  if (!row.ok()) return row.status();
  return LoadJobModel(reader, row->first, row->second, model_size);
}

StatusOr<JobModel> LoadJobModel(ResultsReader& reader, const JobResult& job, int64_t sweep_id,
                                const ModelSizeFn& model_size) {
  const int64_t job_id = job.job_id;
  JobModel out;
  out.job = job;
  auto stored = StoredOrWhy(reader, job, sweep_id, model_size);
  if (!stored.ok()) return stored.status();
  out.stored = std::move(stored).value();
  if (IsProgramArtifact(out.stored.data)) {
    auto artifact = LoadProgramArtifact(out.stored.data);
    if (!artifact.ok()) return artifact.status().WithContext("job " + std::to_string(job_id));
    return Status::InvalidArgument(fmt::format(
        "job {}'s agent is its program's own file ({}, {} bytes), which only the program can "
        "run: evaluate, play and the agent's maps need a built-in trainer's agent (qlearning, "
        "dqn, a2c); mcsweep export-model {} --out FILE writes the file back as it was written",
        job_id, artifact->file_name, artifact->bytes.size(), job_id));
  }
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

StatusOr<JobArtifact> LoadJobArtifact(ResultsReader& reader, int64_t job_id) {
  auto row = JobRow(reader, job_id);
  if (!row.ok()) return row.status();
  auto stored = StoredOrWhy(reader, row->first, row->second, nullptr);
  if (!stored.ok()) return stored.status();
  if (!IsProgramArtifact(stored->data)) {
    return Status::InvalidArgument(fmt::format(
        "job {}'s agent is a built-in trainer's, not a program's file: export it as onnx or npz",
        job_id));
  }
  auto artifact = LoadProgramArtifact(stored->data);
  if (!artifact.ok()) return artifact.status().WithContext("job " + std::to_string(job_id));
  return JobArtifact{row->first, std::move(artifact).value()};
}

}  // namespace mcsweep
