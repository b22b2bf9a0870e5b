// `mcsweep evaluate`: the stored agents of a sweep on start states they never trained from,
// acting without exploration (greedy, or A2C's mean action) and without learning. The work is
// split by (job, seed) over threads, each with its own copy of the model: the numbers depend on
// neither the thread count nor where the sweep ran. Stored (client/agents/evaluation_store.h)
// and printed by configuration.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <ctime>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <thread>

#include "client/agent_view/agent_run.h"
#include "client/agent_view/model_size.h"
#include "client/agents/agent_source.h"
#include "client/agents/commands.h"
#include "client/agents/evaluation_store.h"
#include "client/command_util.h"
#include "client/output_cells.h"
#include "client/report/stats.h"
#include "common/params.h"
#include "common/program_params.h"
#include "common/score.h"
#include "common/text.h"

namespace mcsweep {
namespace {

// Bounds: what one evaluation may ask for.
constexpr int64_t kMaxSeeds = 10000;
constexpr int64_t kMaxEpisodesPerSeed = 1000;
constexpr int64_t kMaxEvaluationSteps = 100000;
constexpr int64_t kMaxEpisodesInAll = 10000000;

struct SeedRange {
  uint64_t first = 0, last = 0;
  int64_t count() const { return static_cast<int64_t>(last - first) + 1; }
};

StatusOr<SeedRange> ParseSeeds(const std::string& text) {
  const std::string expected =
      "--seeds: expected A-B (seeds A to B, 0 <= A <= B) or one seed, got '" + text + "'";
  const size_t dash = text.find('-');
  const auto first = ParseInt(Trim(text.substr(0, dash)));
  const auto last = dash == std::string::npos ? first : ParseInt(Trim(text.substr(dash + 1)));
  if (!first || !last || *first < 0 || *last < *first) return Status::InvalidArgument(expected);
  SeedRange r{static_cast<uint64_t>(*first), static_cast<uint64_t>(*last)};
  if (static_cast<uint64_t>(*last - *first) >= static_cast<uint64_t>(kMaxSeeds)) {
    return Status::InvalidArgument(
        fmt::format("--seeds {}: {} seeds; an evaluation takes at most {} (give a shorter range)",
                    text, static_cast<uint64_t>(*last - *first) + 1, kMaxSeeds));
  }
  return r;
}

// "3,5-7" as job ids.
StatusOr<std::vector<int64_t>> ParseJobIds(const std::string& text) {
  std::vector<int64_t> ids;
  for (const std::string& field : Split(text, ',')) {
    const std::string f(Trim(field));
    const size_t dash = f.find('-', 1);
    const auto a = ParseInt(f.substr(0, dash));
    const auto b = dash == std::string::npos ? a : ParseInt(f.substr(dash + 1));
    if (!a || !b || *a < 1 || *b < *a || *b - *a >= 100000) {
      return Status::InvalidArgument("--jobs: expected job ids and ranges (3,5-7), got '" + f +
                                     "'");
    }
    for (int64_t id = *a; id <= *b; ++id) ids.push_back(id);
    if (ids.size() > 100000) return Status::InvalidArgument("--jobs: at most 100000 jobs");
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

Status CheckOptions(const EvaluateOptions& o) {
  if (!o.jobs.empty() && o.top > 0) {
    return Status::InvalidArgument("--jobs and --top: give one of them");
  }
  if (o.episodes < 1 || o.episodes > kMaxEpisodesPerSeed) {
    return Status::InvalidArgument(fmt::format("--episodes: expected 1 to {} per seed, got {}",
                                               kMaxEpisodesPerSeed, o.episodes));
  }
  if (o.max_steps < 0 || o.max_steps > kMaxEvaluationSteps) {
    return Status::InvalidArgument(
        fmt::format("--max-steps: expected 1 to {} (0: Gymnasium's limit), got {}",
                    kMaxEvaluationSteps, o.max_steps));
  }
  if (o.format != "table" && o.format != "csv" && o.format != "json") {
    return Status::InvalidArgument("--format: expected table, csv or json, got '" + o.format + "'");
  }
  return Status::Ok();
}

// --above: a finite reward to count the seeds past (empty: none asked).
StatusOr<double> ParseAbove(const std::string& text) {
  if (text.empty()) return 0.0;
  double v = 0;
  const char* end = text.data() + text.size();
  const auto [at, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || at != end || !std::isfinite(v)) {
    return Status::InvalidArgument("--above: expected a reward (a finite number), got '" + text +
                                   "'");
  }
  return v;
}

// The jobs to evaluate: --jobs (each one's model checked), or those with a model of the --top
// best configurations, or of all.
StatusOr<std::vector<JobModel>> SelectJobs(ResultsReader& reader, const EvaluateOptions& o,
                                           const std::vector<JobResult>* results) {
  std::vector<int64_t> ids;
  if (!o.jobs.empty()) {
    auto given = ParseJobIds(o.jobs);
    if (!given.ok()) return given.status();
    for (const int64_t id : *given) {
      const bool ours = std::any_of(results->begin(), results->end(),
                                    [id](const JobResult& r) { return r.job_id == id; });
      if (!ours) {
        return Status::InvalidArgument(
            fmt::format("--jobs: job {} is not in sweep {}", id, o.sweep_id));
      }
    }
    ids = *given;
  } else {
    auto sizes = reader.ModelSizes(o.sweep_id);
    if (!sizes.ok()) return sizes.status();
    std::set<int64_t> kept;
    for (const auto& [id, bytes] : *sizes) kept.insert(id);
    std::vector<JobResult> usable;
    for (const JobResult& r : *results) {
      if (kept.count(r.job_id) && r.status != JobStatus::kCancelled) usable.push_back(r);
    }
    auto objectives = reader.Objectives(o.sweep_id);
    if (!objectives.ok()) return objectives.status();
    const std::vector<ConfigScore> configs = ScoreConfigurations(usable, objectives->front());
    const std::vector<size_t> order = BestFirst(configs);
    const size_t top =
        o.top > 0 ? std::min(order.size(), static_cast<size_t>(o.top)) : order.size();
    for (size_t i = 0; i < top; ++i) {
      const std::vector<int64_t>& jobs = configs[order[i]].jobs;
      ids.insert(ids.end(), jobs.begin(), jobs.end());
    }
    std::sort(ids.begin(), ids.end());
    if (ids.empty()) {
      return Status::InvalidArgument(fmt::format(
          "sweep {} has no stored models (a sweep keeps them from this version on; see models: "
          "in its file)",
          o.sweep_id));
    }
  }
  // Each job's row from the sweep's, read once (not once a job).
  std::map<int64_t, const JobResult*> rows;
  for (const JobResult& r : *results) rows[r.job_id] = &r;
  std::vector<JobModel> out;
  for (const int64_t id : ids) {
    auto m = LoadJobModel(reader, *rows.at(id), o.sweep_id, TrainedModelSize);
    if (!m.ok()) return m.status();
    out.push_back(std::move(m).value());
  }
  return out;
}

// Every (job, seed)'s episodes, by job then seed, computed over `threads` threads.
std::vector<std::vector<EvaluationEpisode>> Run(const std::vector<JobModel>& jobs,
                                                const SeedRange& seeds, int64_t episodes,
                                                int64_t max_steps, int threads) {
  const size_t per_job = static_cast<size_t>(seeds.count());
  std::vector<std::vector<EvaluationEpisode>> units(jobs.size() * per_job);
  std::atomic<size_t> next{0};
  auto work = [&] {
    // Each thread its own copy of a model (a model is for one thread), loaded once per job.
    std::map<size_t, std::unique_ptr<AgentModel>> copies;
    for (size_t u; (u = next.fetch_add(1)) < units.size();) {
      const size_t j = u / per_job;
      auto& model = copies[j];
      if (!model) model = std::move(LoadModel(jobs[j].stored.data)).value();
      const int64_t limit = max_steps > 0 ? max_steps : GymTimeLimit(*model);
      units[u] = EvaluateSeed(*model, seeds.first + u % per_job, episodes, limit);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  return units;
}

// One configuration's figures over its (job, seed) means.
struct ConfigEvaluation {
  std::string params_json;
  std::vector<int64_t> jobs;
  std::vector<double> seed_means;  // one per (job, seed)
  int64_t episodes = 0, reached = 0;
  double steps = 0;
  MeanInterval mean;
  MedianInterval median;
  double worst = NAN;
  double above = NAN;  // the share of seed means above --above's figure; NaN without it
};

std::vector<ConfigEvaluation> ByConfiguration(
    const std::vector<JobModel>& jobs, const std::vector<std::vector<EvaluationEpisode>>& units,
    size_t per_job, std::optional<double> above) {
  std::vector<ConfigEvaluation> configs;
  std::map<std::string, size_t> index;
  for (size_t j = 0; j < jobs.size(); ++j) {
    const std::string& key = jobs[j].job.params_json;
    if (!index.count(key)) {
      index[key] = configs.size();
      configs.push_back(ConfigEvaluation{key, {}, {}, 0, 0, 0, {}, {}, NAN, NAN});
    }
    ConfigEvaluation& c = configs[index[key]];
    c.jobs.push_back(jobs[j].job.job_id);
    for (size_t s = 0; s < per_job; ++s) {
      double sum = 0;
      for (const EvaluationEpisode& e : units[j * per_job + s]) {
        sum += e.total_reward;
        c.steps += static_cast<double>(e.steps);
        c.reached += e.reached_goal ? 1 : 0;
        ++c.episodes;
      }
      c.seed_means.push_back(sum / static_cast<double>(units[j * per_job + s].size()));
    }
  }
  for (ConfigEvaluation& c : configs) {
    c.mean = Mean95(c.seed_means);
    c.median = Median95(c.seed_means);
    c.worst = *std::min_element(c.seed_means.begin(), c.seed_means.end());
    if (above) {
      const auto over = std::count_if(c.seed_means.begin(), c.seed_means.end(),
                                      [&](double v) { return v > *above; });
      c.above = static_cast<double>(over) / static_cast<double>(c.seed_means.size());
    }
    c.steps /= static_cast<double>(c.episodes);
  }
  std::stable_sort(configs.begin(), configs.end(),
                   [](const ConfigEvaluation& a, const ConfigEvaluation& b) {
                     return a.mean.mean > b.mean.mean;
                   });
  return configs;
}

std::string Json(const std::vector<ConfigEvaluation>& configs) {
  OrderedJson all = OrderedJson::array();
  for (const ConfigEvaluation& c : configs) {
    OrderedJson row;
    row["params"] = ParamsJson(c.params_json);
    row["jobs"] = c.jobs;
    row["seeds"] = c.seed_means.size() / c.jobs.size();
    row["episodes"] = c.episodes;
    row["mean"] = c.mean.mean;
    row["median"] = c.median.median;
    row["ci95_low"] = c.mean.n > 1 ? c.mean.mean - c.mean.half_width : NAN;  // NaN: null
    row["ci95_high"] = c.mean.n > 1 ? c.mean.mean + c.mean.half_width : NAN;
    row["median_ci95_low"] = c.median.low;
    row["median_ci95_high"] = c.median.high;
    row["worst"] = c.worst;
    if (!std::isnan(c.above)) row["above"] = c.above;
    row["goal_rate"] = static_cast<double>(c.reached) / static_cast<double>(c.episodes);
    row["mean_steps"] = c.steps;
    all.push_back(std::move(row));
  }
  return all.dump(1) + "\n";
}

std::string Print(const std::vector<ConfigEvaluation>& configs,
                  const std::vector<std::string>& swept, const std::string& format,
                  std::optional<double> above) {
  if (format == "json") return Json(configs);
  const bool table = format == "table";
  // The table reads left to right; CSV keeps its columns from before the median's interval,
  // the worst and --above were added, in their places, and adds those at the end.
  std::vector<std::string> header = swept;
  if (table) {
    for (const char* h :
         {"jobs", "seeds", "episodes", "mean", "95% interval", "median", "its 95%", "worst"}) {
      header.push_back(h);
    }
    if (above) header.push_back(fmt::format("above {}", *above));  // as given, shortest
    header.push_back("goal");
    header.push_back("steps");
  } else {
    for (const char* h :
         {"jobs", "seeds", "episodes", "mean", "median", "ci95_low", "ci95_high", "goal_rate",
          "mean_steps", "median_ci95_low", "median_ci95_high", "worst"}) {
      header.push_back(h);
    }
    if (above) header.push_back("above");
  }
  std::vector<std::vector<std::string>> rows;
  const auto interval = [](double low, double high) {
    return std::isnan(low) ? std::string() : "[" + Num(low, 1) + ", " + Num(high, 1) + "]";
  };
  for (const ConfigEvaluation& c : configs) {
    std::vector<std::string> row;
    std::map<std::string, std::string> fields = ParamMap(c.params_json);
    for (const std::string& k : swept) row.push_back(fields[k]);
    const size_t seeds = c.seed_means.size() / c.jobs.size();
    row.push_back(std::to_string(c.jobs.size()));
    row.push_back(std::to_string(seeds));
    row.push_back(std::to_string(c.episodes));
    const double low = c.mean.n > 1 ? c.mean.mean - c.mean.half_width : NAN;
    const double high = c.mean.n > 1 ? c.mean.mean + c.mean.half_width : NAN;
    const double rate = static_cast<double>(c.reached) / static_cast<double>(c.episodes);
    if (table) {
      row.push_back(Num(c.mean.mean, 1));
      row.push_back(interval(low, high));
      row.push_back(Num(c.median.median, 1));
      row.push_back(interval(c.median.low, c.median.high));
      row.push_back(Num(c.worst, 1));
      if (above) row.push_back(Num(100 * c.above, 0) + "%");
      row.push_back(Num(100 * rate, 0) + "%");
      row.push_back(Num(c.steps, 1));
    } else {
      for (const double v : {c.mean.mean, c.median.median, low, high, rate, c.steps, c.median.low,
                             c.median.high, c.worst}) {
        row.push_back(Optional(v));
      }
      if (above) row.push_back(Optional(c.above));
    }
    rows.push_back(std::move(row));
  }
  return Rows(header, rows, format);
}

}  // namespace

int RunEvaluate(const EvaluateOptions& options, std::ostream& out, std::ostream& err) {
  const auto fail = [&err](const Status& s) { return Fail(err, "evaluate", s); };
  if (const Status s = CheckOptions(options); !s.ok()) return fail(s);
  const StatusOr<double> above_figure = ParseAbove(options.above);
  if (!above_figure.ok()) return fail(above_figure.status());
  auto seeds = ParseSeeds(options.seeds);
  if (!seeds.ok()) return fail(seeds.status());
  std::string path;
  auto reader = OpenAgentDatabase(options.db, &path);
  if (!reader.ok()) return fail(reader.status());
  if (const Status s = (*reader)->CheckSweep(options.sweep_id); !s.ok()) return fail(s);
  if (auto sweep = (*reader)->GetSweep(options.sweep_id);
      sweep.ok() && sweep->algorithm == kProgramAlgorithm) {
    return fail(Status::InvalidArgument(fmt::format(
        "sweep {} is of a program: its agents are the program's own files, which only it can "
        "run; evaluate needs a built-in trainer's agents (qlearning, dqn, a2c). mcsweep "
        "export-model JOB --out FILE writes a job's file back as it was written",
        options.sweep_id)));
  }
  auto results = (*reader)->Results(options.sweep_id);
  if (!results.ok()) return fail(results.status());
  auto jobs = SelectJobs(**reader, options, &*results);
  if (!jobs.ok()) return fail(jobs.status());
  const int64_t in_all = static_cast<int64_t>(jobs->size()) * seeds->count() * options.episodes;
  if (in_all > kMaxEpisodesInAll) {
    return fail(Status::InvalidArgument(fmt::format(
        "{} jobs x {} seeds x {} episodes is {} episodes; an evaluation runs at most {}",
        jobs->size(), seeds->count(), options.episodes, in_all, kMaxEpisodesInAll)));
  }
  const int threads = std::max(1, std::min<int>(DefaultThreads(options.threads),
                                                static_cast<int>(jobs->size() * seeds->count())));
  const auto units = Run(*jobs, *seeds, options.episodes, options.max_steps, threads);
  const size_t per_job = static_cast<size_t>(seeds->count());
  std::vector<StoredEvaluation> stored;
  for (size_t j = 0; j < jobs->size(); ++j) {
    StoredEvaluation e;
    e.job_id = (*jobs)[j].job.job_id;
    e.model_episodes = (*jobs)[j].stored.episodes;
    e.first_seed = seeds->first;
    e.last_seed = seeds->last;
    e.episodes = options.episodes;
    e.max_steps = options.max_steps > 0 ? options.max_steps : GymTimeLimit(*(*jobs)[j].model);
    for (size_t s = 0; s < per_job; ++s) {
      const auto& u = units[j * per_job + s];
      e.rows.insert(e.rows.end(), u.begin(), u.end());
    }
    stored.push_back(std::move(e));
  }
  if (const Status s = SaveEvaluations(path, stored, static_cast<double>(std::time(nullptr)));
      !s.ok()) {
    return fail(s);
  }
  const std::optional<double> above =
      options.above.empty() ? std::nullopt : std::optional<double>(*above_figure);
  out << Print(ByConfiguration(*jobs, units, per_job, above), SweptParameters(*results),
               options.format, above);
  return 0;
}

}  // namespace mcsweep
