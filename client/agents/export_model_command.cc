// `mcsweep export-model`: a stored agent as ONNX or npz (client/agents/model_export.h), for
// numpy, PyTorch or a robot's runtime.
#include <fstream>
#include <ostream>

#include "client/agent_view/model_size.h"
#include "client/agents/agent_source.h"
#include "client/agents/commands.h"
#include "client/agents/model_export.h"
#include "client/command_util.h"
#include "common/program_params.h"

namespace mcsweep {
namespace {

Status WriteOut(const std::string& out, const std::string& bytes) {
  std::ofstream file(out, std::ios::binary | std::ios::trunc);
  file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  file.close();
  if (!file) return Status::IoError("cannot write " + out);
  return Status::Ok();
}

// A program's job: its agent's file written back as the program wrote it.
int ExportArtifact(ResultsReader& reader, const ExportModelOptions& options, std::ostream& out,
                   std::ostream& err) {
  const auto fail = [&err](const Status& s) { return Fail(err, "export-model", s); };
  if (!options.format.empty()) {
    return fail(Status::InvalidArgument(
        "--format " + options.format + ": job " + std::to_string(options.job_id) +
        " is of a program, whose agent is its own file, written back as it was: leave out "
        "--format"));
  }
  auto job = LoadJobArtifact(reader, options.job_id);
  if (!job.ok()) return fail(job.status());
  const ProgramArtifact& a = job->artifact;
  if (const Status s = WriteOut(options.out, a.bytes); !s.ok()) return fail(s);
  out << "job " << options.job_id << ": its program's "
      << (a.from_checkpoint ? "last checkpoint " : "file ") << a.file_name << " (" << a.bytes.size()
      << " bytes, after episode " << a.episodes - 1 << ") as it was written, in " << options.out
      << "\n";
  return 0;
}

}  // namespace

int RunExportModel(const ExportModelOptions& options, std::ostream& out, std::ostream& err) {
  const auto fail = [&err](const Status& s) { return Fail(err, "export-model", s); };
  if (!options.format.empty() && options.format != "onnx" && options.format != "npz") {
    return fail(
        Status::InvalidArgument("--format: expected onnx or npz, got '" + options.format + "'"));
  }
  if (const Status s = CheckOutPath(options.out, "--out"); !s.ok()) return fail(s);
  std::string path;
  auto reader = OpenAgentDatabase(options.db, &path);
  if (!reader.ok()) return fail(reader.status());
  auto sweep_id = (*reader)->SweepOfJob(options.job_id);
  if (!sweep_id.ok()) return fail(sweep_id.status());
  auto sweep = (*reader)->GetSweep(*sweep_id);
  if (!sweep.ok()) return fail(sweep.status());
  if (sweep->algorithm == kProgramAlgorithm) return ExportArtifact(**reader, options, out, err);
  auto job = LoadJobModel(**reader, options.job_id, TrainedModelSize);
  if (!job.ok()) return fail(job.status());
  const std::string format = options.format.empty() ? "onnx" : options.format;
  std::string bytes;
  if (format == "onnx") {
    auto onnx = ToOnnx(*job->model);
    if (!onnx.ok()) return fail(onnx.status().WithContext("job " + std::to_string(options.job_id)));
    bytes = *std::move(onnx);
  } else {
    bytes = ToNpz(*job->model);
  }
  if (const Status s = WriteOut(options.out, bytes); !s.ok()) return fail(s);
  out << "job " << options.job_id << ": " << job->model->algorithm() << " model, " << bytes.size()
      << " bytes of " << format << " in " << options.out << "\n";
  return 0;
}

}  // namespace mcsweep
