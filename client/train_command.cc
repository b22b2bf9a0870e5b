// `mcsweep train`: one training run, no database, per-episode CSV.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <ostream>

#include "client/commands.h"
#include "client/episode_csv.h"
#include "client/progress.h"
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

std::string Rate(double per_second) {
  char buf[32];
  if (per_second >= 1e6) {
    std::snprintf(buf, sizeof(buf), "%.2fM", per_second / 1e6);
  } else if (per_second >= 1e3) {
    std::snprintf(buf, sizeof(buf), "%.1fk", per_second / 1e3);
  } else {
    std::snprintf(buf, sizeof(buf), "%.0f", per_second);
  }
  return buf;
}

}  // namespace

int RunTrain(const TrainOptions& options, std::ostream& out, std::ostream& err) {
  auto info = FindTrainer(options.algo);
  if (!info.ok()) {
    err << "mcsweep train: --algo: " << info.status().message() << "\n";
    return 2;
  }
  auto params = TrainParams(**info, options);
  if (!params.ok()) {
    err << "mcsweep train: " << params.status().message() << "\n";
    return 2;
  }
  const auto seed = ParseInt(options.seed);
  if (!seed || *seed < 0) {
    err << "mcsweep train: --seed: expected a non-negative integer, got '" << options.seed << "'\n";
    return 2;
  }

  std::ofstream file;
  std::ostream* csv = &out;
  if (!options.out.empty()) {
    file.open(options.out, std::ios::out | std::ios::trunc);
    if (!file) {
      err << "mcsweep train: --out: cannot open '" << options.out << "' for writing\n";
      return 1;
    }
    csv = &file;
  }

  const int64_t episodes = params->Int(kEpisodesParam);
  std::unique_ptr<Trainer> trainer = (*info)->create(*params, static_cast<uint64_t>(*seed));
  ProgressBar bar(episodes, "episodes");
  int64_t total_steps = 0;
  double last_rewards = 0.0;
  std::vector<double> window;
  const auto start = std::chrono::steady_clock::now();
  *csv << EpisodeCsvHeader();
  RunTrainer(*trainer, episodes, [&](const EpisodeResult& r) {
    *csv << EpisodeCsvRow(r);
    total_steps += r.steps;
    window.push_back(r.total_reward);
    if (bar.enabled()) {
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      bar.Update(r.episode + 1, "reward " + FormatDouble(r.total_reward) + ", " +
                                    Rate(secs > 0 ? total_steps / secs : 0) + " steps/s");
    }
    return true;
  });
  bar.Finish();
  csv->flush();
  if (!*csv) {
    err << "mcsweep train: writing the CSV failed\n";
    return 1;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const size_t tail = std::min<size_t>(window.size(), 100);
  for (size_t i = window.size() - tail; i < window.size(); ++i) last_rewards += window[i];
  if (!options.quiet) {
    char line[256];
    std::snprintf(line, sizeof(line),
                  "%s: %lld episodes, %lld env steps, %.3f s, %s steps/s, mean reward of the "
                  "last %zu: %.1f\n",
                  (*info)->name.c_str(), static_cast<long long>(window.size()),
                  static_cast<long long>(total_steps), seconds,
                  Rate(seconds > 0 ? total_steps / seconds : 0).c_str(), tail,
                  tail ? last_rewards / tail : 0.0);
    err << line;
  }
  return 0;
}

}  // namespace mcsweep
