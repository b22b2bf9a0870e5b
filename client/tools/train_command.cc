// `mcsweep train`: one training run, no database, per-episode CSV.
#include <fmt/format.h>

#include <chrono>
#include <fstream>
#include <ostream>

#include "client/command_util.h"
#include "client/progress.h"
#include "client/tools/commands.h"
#include "client/tools/episode_csv.h"
#include "common/params.h"
#include "common/text.h"
#include "worker/trainer.h"

namespace mcsweep {
namespace {

// The overrides of --set, --episodes and --max-steps, parsed against `info`'s parameters.
StatusOr<ParamSet> TrainParams(const TrainerInfo& info, const TrainOptions& options) {
  std::vector<std::pair<std::string, std::string>> texts;
  for (const std::string& set : options.sets) {
    auto kv = SplitAssignment(set);
    if (!kv.ok()) return kv.status().WithContext("--set");
    texts.push_back(*kv);
  }
  if (options.episodes) texts.emplace_back(std::string(kEpisodesParam), *options.episodes);
  if (options.max_steps) texts.emplace_back(std::string(kMaxStepsParam), *options.max_steps);

  std::vector<std::pair<std::string, ParamValue>> overrides;
  for (const auto& [key, text] : texts) {
    const ParamSpec* spec = FindParamSpec(info.params, key);
    if (spec == nullptr) {
      // Let ResolveParams word the unknown-key message, listing the known ones.
      overrides.emplace_back(key, text);
      continue;
    }
    auto value = ParseParamValue(*spec, text);
    if (!value.ok()) return value.status().WithContext("parameter '" + key + "'");
    overrides.emplace_back(key, std::move(value).value());
  }
  return ResolveParams(info.name, info.params, overrides);
}

// A training run the options describe, checked.
struct TrainRun {
  const TrainerInfo* info = nullptr;
  ParamSet params;
  uint64_t seed = 0;
};

StatusOr<TrainRun> CheckOptions(const TrainOptions& options) {
  TrainRun run;
  auto info = FindTrainer(options.algo);
  if (!info.ok()) return info.status().WithContext("--algo");
  run.info = *info;
  auto params = TrainParams(*run.info, options);
  if (!params.ok()) return params.status();
  run.params = std::move(params).value();
  // The estimate and limit a sweep's jobs are held to, before anything is allocated.
  MCSWEEP_RETURN_IF_ERROR(RegisteredJobCheck()(run.info->name, run.params));
  auto seed = ParseSeedOption(options.seed);
  if (!seed.ok()) return seed.status();
  run.seed = *seed;
  return run;
}

// What the closing line reports.
struct TrainTotals {
  int64_t episodes = 0, steps = 0;
  double seconds = 0;
  std::vector<double> rewards;
};

// Trains, writing each episode's CSV row to `csv` as it ends, with a progress bar.
StatusOr<TrainTotals> Train(const TrainRun& run, std::ostream& csv) {
  TrainTotals totals;
  const int64_t episodes = run.params.Int(kEpisodesParam);
  std::unique_ptr<Trainer> trainer = run.info->create(run.params, run.seed);
  ProgressBar bar(episodes, "episodes");
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  csv << EpisodeCsvHeader();
  totals.episodes = RunTrainer(*trainer, episodes, [&](const EpisodeResult& r) {
    csv << EpisodeCsvRow(r);
    totals.steps += r.steps;
    totals.rewards.push_back(r.total_reward);
    if (bar.enabled()) {
      const double secs = elapsed();
      bar.Update(
          r.episode + 1,
          {{"reward " + FormatDouble(r.total_reward), 0},
           {FormatRate(secs > 0 ? static_cast<double>(totals.steps) / secs : 0) + " steps/s", 1}});
    }
    return true;
  });
  bar.Finish();
  csv.flush();
  if (!csv) return Status::IoError("writing the CSV failed");
  totals.seconds = elapsed();
  return totals;
}

std::string ClosingLine(const std::string& algorithm, const TrainTotals& t) {
  const size_t tail = std::min<size_t>(t.rewards.size(), 100);
  double sum = 0;
  for (size_t i = t.rewards.size() - tail; i < t.rewards.size(); ++i) sum += t.rewards[i];
  const double rate = t.seconds > 0 ? static_cast<double>(t.steps) / t.seconds : 0;
  return fmt::format(
      "{}: {} episodes, {} env steps, {:.3f} s, {} steps/s, mean reward of the last {}: {:.1f}\n",
      algorithm, t.episodes, t.steps, t.seconds, FormatRate(rate), tail,
      tail ? sum / static_cast<double>(tail) : 0.0);
}

}  // namespace

int RunTrain(const TrainOptions& options, std::ostream& out, std::ostream& err) {
  auto run = CheckOptions(options);
  if (!run.ok()) return Fail(err, "train", run.status());
  std::ofstream file;
  if (!options.out.empty()) {
    const Status target = CheckOutPath(options.out, "--out");
    if (!target.ok()) return Fail(err, "train", target);
    file.open(options.out, std::ios::out | std::ios::trunc);
    if (!file) {
      return Fail(err, "train",
                  Status::IoError("--out: cannot open '" + options.out + "' for writing"));
    }
  }
  auto totals = Train(*run, options.out.empty() ? out : file);
  if (!totals.ok()) return Fail(err, "train", totals.status());
  if (!options.quiet) err << ClosingLine(run->info->name, *totals);
  return 0;
}

}  // namespace mcsweep
