// `verify JOB`: a stored job run again on this machine, with its parameters and seed, and every
// episode held to the stored one: whether the run is deterministic, and whether this machine
// computes what the one that ran it did. A built-in trainer runs in this process; a user's
// program runs as a worker would run it (docs/programs.md), from the command --program gives.
#include <fmt/format.h>
#include <stdlib.h>

#include <filesystem>
#include <ostream>

#include "client/command_util.h"
#include "client/tools/commands.h"
#include "common/database/results_reader.h"
#include "common/program_params.h"
#include "common/sweep_spec.h"
#include "worker/program_run.h"
#include "worker/trainer.h"

namespace mcsweep {
namespace {

struct StoredJob {
  JobResult job;
  SweepSpec spec;
  std::vector<EpisodeResult> episodes;
};

StatusOr<StoredJob> ReadJob(ResultsReader& db, int64_t job_id) {
  auto sweep_id = db.SweepOfJob(job_id);
  if (!sweep_id.ok()) return sweep_id.status();
  auto sweep = db.GetSweep(*sweep_id);
  if (!sweep.ok()) return sweep.status();
  auto spec = ParseSweepSpec(sweep->spec_text, sweep->name, RegisteredAlgorithms());
  if (!spec.ok()) return spec.status().WithContext("its sweep's stored file");
  auto jobs = db.Results(*sweep_id);
  if (!jobs.ok()) return jobs.status();
  StoredJob out;
  out.spec = std::move(spec).value();
  for (const JobResult& j : *jobs) {
    if (j.job_id == job_id) out.job = j;
  }
  auto episodes = db.Episodes(job_id);
  if (!episodes.ok()) return episodes.status();
  out.episodes = std::move(episodes).value();
  return out;
}

// The trainer's first `n` episodes with the job's parameters and seed.
StatusOr<std::vector<EpisodeResult>> RunTrainerAgain(const StoredJob& s, int64_t n) {
  auto info = FindTrainer(s.spec.algorithm);
  if (!info.ok()) return info.status();
  auto params = ParamSetFromJson((*info)->name, (*info)->params, s.job.params_json);
  if (!params.ok()) return params.status();
  MCSWEEP_RETURN_IF_ERROR(RegisteredJobCheck()((*info)->name, *params));
  std::vector<EpisodeResult> out;
  auto trainer = (*info)->create(*params, s.job.seed);
  RunTrainer(*trainer, n, [&](const EpisodeResult& r) {
    out.push_back(r);
    return true;
  });
  return out;
}

// The program's first `n` episodes, run as a worker runs it, in a directory of its own.
StatusOr<std::vector<EpisodeResult>> RunProgramAgain(const StoredJob& s, int64_t n,
                                                     const std::vector<std::string>& given) {
  auto programs = ParsePrograms(given);
  if (!programs.ok()) return programs.status();
  const auto command = programs->find(s.spec.program);
  if (command == programs->end()) {
    return Status::InvalidArgument("program '" + s.spec.program +
                                   "' is not declared; say what runs it with --program " +
                                   s.spec.program + "=COMMAND");
  }
  auto params = ProgramParamsAndEpisodes(s.job.params_json);
  if (!params.ok()) return params.status();
  std::string dir = (std::filesystem::temp_directory_path() / "mcsweep-verify-XXXXXX").string();
  if (mkdtemp(dir.data()) == nullptr) return Status::IoError("cannot make a directory in " + dir);
  ProgramRunOptions o;
  o.command = command->second;
  o.working_dir = dir;
  o.job.job_id = s.job.job_id;
  o.job.seed = s.job.seed;
  o.job.episodes = params->second;
  o.job.params_json = params->first;
  o.job.checkpoint_dir = dir;
  o.stop_after = n < params->second ? n : 0;
  o.timeout_seconds = s.spec.timeout_seconds;
  std::vector<EpisodeResult> out;
  const ProgramRunResult result = RunProgram(
      o,
      [&](const ProgramEpisode& e) {
        out.push_back(AsEpisodeResult(e));
        return static_cast<int64_t>(out.size()) < n;
      },
      [](const ProgramCheckpoint&) { return Status::Ok(); });
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  if (!result.status.ok()) {
    return Status::InvalidArgument("the program failed: " + result.status.message());
  }
  return out;
}

}  // namespace

int RunVerify(const VerifyOptions& options, std::ostream& out, std::ostream& err) {
  auto path = DatabaseOrDefault(options.db, "--db FILE");
  if (!path.ok()) return Fail(err, "verify", path.status());
  auto db = ResultsReader::Open(*path);
  if (!db.ok()) return Fail(err, "verify", db.status());
  auto stored = ReadJob(**db, options.job_id);
  if (!stored.ok()) return Fail(err, "verify", stored.status());
  const int64_t n = static_cast<int64_t>(stored->episodes.size());
  if (n == 0) {
    return Fail(
        err, "verify",
        Status::InvalidArgument(fmt::format("job {} has no stored episode", options.job_id)));
  }
  auto again = stored->spec.algorithm == kProgramAlgorithm
                   ? RunProgramAgain(*stored, n, options.programs)
                   : RunTrainerAgain(*stored, n);
  if (!again.ok()) return Fail(err, "verify", again.status());
  for (int64_t i = 0; i < n; ++i) {
    if (i >= static_cast<int64_t>(again->size())) {
      out << fmt::format("job {}: differs: the run again gave {} of its {} stored episodes\n",
                         options.job_id, again->size(), n);
      return 1;
    }
    if (auto why = EpisodeDifference(stored->episodes[i], (*again)[i])) {
      out << fmt::format("job {}: differs at {} (the first of {} stored episodes that does)\n",
                         options.job_id, *why, n);
      return 1;
    }
  }
  out << fmt::format("job {}: all {} stored episodes came again, equal\n", options.job_id, n);
  return 0;
}

}  // namespace mcsweep
