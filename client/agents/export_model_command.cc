// `mcsweep export-model`: a stored agent as ONNX or npz (client/agents/model_export.h), for
// numpy, PyTorch or a robot's runtime.
#include <fstream>
#include <ostream>

#include "client/agent_view/model_size.h"
#include "client/agents/agent_source.h"
#include "client/agents/commands.h"
#include "client/agents/model_export.h"
#include "client/command_util.h"

namespace mcsweep {

int RunExportModel(const ExportModelOptions& options, std::ostream& out, std::ostream& err) {
  const auto fail = [&err](const Status& s) { return Fail(err, "export-model", s); };
  if (options.format != "onnx" && options.format != "npz") {
    return fail(
        Status::InvalidArgument("--format: expected onnx or npz, got '" + options.format + "'"));
  }
  if (const Status s = CheckOutPath(options.out, "--out"); !s.ok()) return fail(s);
  std::string path;
  auto reader = OpenAgentDatabase(options.db, &path);
  if (!reader.ok()) return fail(reader.status());
  auto job = LoadJobModel(**reader, options.job_id, TrainedModelSize);
  if (!job.ok()) return fail(job.status());
  std::string bytes;
  if (options.format == "onnx") {
    auto onnx = ToOnnx(*job->model);
    if (!onnx.ok()) return fail(onnx.status().WithContext("job " + std::to_string(options.job_id)));
    bytes = *std::move(onnx);
  } else {
    bytes = ToNpz(*job->model);
  }
  std::ofstream file(options.out, std::ios::binary | std::ios::trunc);
  file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  file.close();
  if (!file) return fail(Status::IoError("cannot write " + options.out));
  out << "job " << options.job_id << ": " << job->model->algorithm() << " model, " << bytes.size()
      << " bytes of " << options.format << " in " << options.out << "\n";
  return 0;
}

}  // namespace mcsweep
