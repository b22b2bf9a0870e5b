#include "client/dashboard/dashboard.h"

#include <httplib.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <set>
#include <thread>
#include <utility>
#include <variant>
#include <vector>

#include "client/agent_view/agent_view.h"
#include "client/agent_view/job_model.h"
#include "client/dashboard/assets.h"
#include "client/dashboard/bounded_server.h"
#include "client/report/importance.h"
#include "common/algorithms/registry.h"
#include "common/database/results_reader.h"
#include "common/params.h"
#include "common/records.h"
#include "common/score.h"
#include "common/sweep_spec.h"
#include "common/text.h"

namespace mcsweep {
namespace {

using Json = nlohmann::ordered_json;
using Query = std::vector<std::pair<std::string, std::string>>;

constexpr size_t kMaxQueryValue = 16384;  // bytes of one query parameter
constexpr size_t kMaxListedJobs = 10000;  // jobs in one incremental curves request
constexpr int64_t kMaxEpisodesPage = 100000;
// A sweep of more than kInlineJobs jobs is paged: /api/sweeps/ID sends the rows its chart draws
// (its best kChartConfigurations configurations', at most kChartJobs) and a bounded search
// history; its table comes kMaxTableRows rows at most a request from /api/sweeps/ID/jobs.
constexpr size_t kInlineJobs = 2000;
constexpr size_t kChartConfigurations = 20;
constexpr size_t kChartJobs = 1000;
constexpr size_t kMaxHistory = 5000;
constexpr int64_t kMaxTableRows = 1000;

// With a charset, cpp-httplib leaves a reply uncompressed: it would brotli a curve reply of a
// million episodes for seconds (1.9 s, measured, against 0.05 s to send it raw on loopback).
constexpr const char* kJsonType = "application/json; charset=utf-8";

HttpReply JsonReply(const Json& body, int status = 200) {
  // NaN and infinities have no JSON spelling: null, as the CLI's JSON writes them.
  return {status, kJsonType, body.dump(-1, ' ', false, Json::error_handler_t::replace)};
}

HttpReply ErrorReply(int status, const std::string& message) {
  return JsonReply(Json{{"error", message}}, status);
}

HttpReply FromStatus(const Status& s) {
  return ErrorReply(s.code() == Status::Code::kNotFound ? 404 : 500, s.message());
}

Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json CountsJson(const SweepCounts& c) {
  Json counts = Json{{"id", c.sweep_id},
                     {"name", c.name},
                     {"algorithm", c.algorithm},
                     {"created_at", c.created_at}};
  for (const JobStatus s : kJobStatusesShown) counts[std::string(JobStatusName(s))] = c.Of(s);
  counts["to_propose"] = c.to_propose;
  counts["episodes_stored"] = c.episodes_stored;
  counts["episodes_total"] = c.episodes_total;
  return counts;
}

// `text` as a whole decimal integer: digits with an optional '-' and nothing else (no spaces, no
// '+', unlike ParseInt in common/text.h: a URL's numbers are taken exactly as written).
std::optional<int64_t> ExactInt(std::string_view text) {
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return v;
}

// A query parameter that must be an integer in [lo, hi]; `fallback` when absent. The message
// names the parameter and what it expected.
StatusOr<int64_t> IntParam(const Query& query, const std::string& name, int64_t lo, int64_t hi,
                           std::optional<int64_t> fallback) {
  for (const auto& [key, value] : query) {
    if (key != name) continue;
    const std::optional<int64_t> v = ExactInt(value);
    if (!v || *v < lo || *v > hi) {
      return Status::InvalidArgument(name + ": expected an integer in [" + std::to_string(lo) +
                                     ", " + std::to_string(hi) + "]");
    }
    return *v;
  }
  if (fallback) return *fallback;
  return Status::InvalidArgument(name + ": required");
}

// A comma-separated list of integers in [lo, hi], at most `max` of them ("" is the empty list).
StatusOr<std::vector<int64_t>> IntListParam(const Query& query, const std::string& name, int64_t lo,
                                            int64_t hi, size_t max) {
  std::vector<int64_t> out;
  for (const auto& [key, value] : query) {
    if (key != name || value.empty()) continue;
    for (const std::string& item : Split(value, ',')) {
      const std::optional<int64_t> v = ExactInt(item);
      if (!v || *v < lo || *v > hi) {
        return Status::InvalidArgument(name + ": expected integers in [" + std::to_string(lo) +
                                       ", " + std::to_string(hi) + "], comma-separated");
      }
      if (out.size() == max) {
        return Status::InvalidArgument(name + ": at most " + std::to_string(max) + " values");
      }
      out.push_back(*v);
    }
  }
  return out;
}

// Only these parameter names are accepted, each once.
Status CheckQuery(const Query& query, std::initializer_list<const char*> allowed) {
  std::map<std::string, int> seen;
  for (const auto& [key, value] : query) {
    if (value.size() > kMaxQueryValue) {
      return Status::InvalidArgument(key + ": longer than " + std::to_string(kMaxQueryValue) +
                                     " bytes");
    }
    if (key == "token") continue;  // checked before routing
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known) return Status::InvalidArgument("unknown query parameter '" + key + "'");
    if (++seen[key] > 1) return Status::InvalidArgument(key + ": given twice");
  }
  return Status::Ok();
}

HttpReply Sweeps(ResultsReader& store) {
  auto counts = store.Counts(0);
  if (!counts.ok()) return FromStatus(counts.status());
  Json sweeps = Json::array();
  for (const SweepCounts& c : *counts) sweeps.push_back(CountsJson(c));
  return JsonReply(Json{{"sweeps", std::move(sweeps)}});
}

// What the page needs of the sweep's file: its method, the parameters drawn on a log scale, the
// scheduler's type. The file was validated when it was submitted; anything unreadable here is
// left out, not an error.
// What the page needs of the sweep's file: its method, its scheduler and the parameters drawn
// on log axes (LogScaleParameters, as the report draws them); a file that no longer parses
// (written by another version) as a grid without either.
Json SpecSummary(const std::string& spec_text) {
  Json out{{"method", "grid"}, {"log_params", Json::array()}, {"scheduler", nullptr}};
  auto spec = ParseSweepSpec(spec_text, "the stored sweep", RegisteredAlgorithms());
  if (!spec.ok()) return out;
  out["method"] = MethodName(spec->method);
  if (spec->scheduler) out["scheduler"] = SchedulerKindName(spec->scheduler->kind);
  for (const std::string& name : LogScaleParameters(*spec)) out["log_params"].push_back(name);
  return out;
}

// The configurations best first (their jobs' ids: the page draws the best N of them and ranks
// nothing itself), the scored ones in the order tried with the best so far, and each swept
// parameter's importance (client/report/importance.h); scored as `results` and the report score
// them (common/score.h).
// A paged sweep's (`paged`) sends its best kChartConfigurations configurations, and at most
// kMaxHistory trials of its history: every one that improved the best so far, and others evenly
// spaced between.
Json SearchJson(const std::vector<JobResult>& jobs, const std::vector<std::string>& swept,
                const Objective& objective, bool paged) {
  const std::vector<ConfigScore> all = ScoreConfigurations(jobs, objective);
  Json best_first = Json::array();
  for (const size_t i : BestFirst(all)) {
    if (paged && best_first.size() == kChartConfigurations) break;
    best_first.push_back(all[i].jobs);
  }
  const std::vector<ConfigScore> configs = OnlyScored(all);
  const std::vector<double> best = BestSoFar(configs);
  const size_t stride = configs.size() > kMaxHistory ? configs.size() / (kMaxHistory / 2) + 1 : 1;
  Json history = Json::array();
  for (size_t i = 0; i < configs.size(); ++i) {
    const bool improved = i == 0 || !(best[i] == best[i - 1]);
    if (i % stride != 0 && !improved) continue;
    history.push_back(Json{{"trial", i + 1},
                           {"first_job", configs[i].first_job},
                           {"params", Json::parse(configs[i].params_json, nullptr, false)},
                           {"seeds", configs[i].seeds},
                           {"score", Number(configs[i].score)},
                           {"best_so_far", Number(best[i])},
                           {std::string(JobStatusName(JobStatus::kStopped)), configs[i].stopped}});
  }
  Json importance = Json::array();
  for (const Importance& imp : ParameterImportance(configs, swept)) {
    importance.push_back(Json{
        {"parameter", imp.parameter}, {"eta_squared", imp.eta_squared}, {"groups", imp.groups}});
  }
  return Json{{"objective", Json{{"metric", objective.MetricName()},
                                 {"column", objective.Column()},
                                 {"over_seeds", objective.OverSeedsName()},
                                 {"minimize", objective.minimize},
                                 {"words", JobValueWords(objective)},
                                 {"rule", RankingRule(objective)}}},
              {"best_first", std::move(best_first)},
              {"configurations", all.size()},
              {"history", std::move(history)},
              {"history_total", configs.size()},
              {"importance", std::move(importance)}};
}

// Several objectives: the configurations front by front (as results --pareto ranks them; the
// page draws the first two objectives against each other and joins front 0), each with its
// jobs and its score under each objective; null for a sweep of one objective.
Json FrontJson(const std::vector<JobResult>& jobs, const std::vector<Objective>& objectives) {
  if (objectives.size() < 2) return Json(nullptr);
  Json described = Json::array();
  for (const Objective& o : objectives) {
    described.push_back(Json{{"column", o.Column()}, {"mode", std::string(o.Mode())}});
  }
  Json points = Json::array();
  for (const ParetoConfig& p : ParetoFronts(jobs, objectives)) {
    Json scores = Json::array();
    for (const double v : p.scores) scores.push_back(Number(v));
    points.push_back(Json{{"jobs", p.config.jobs},
                          {"params", Json::parse(p.config.params_json, nullptr, false)},
                          {"front", p.front},
                          {"scores", std::move(scores)}});
  }
  return Json{{"objectives", std::move(described)}, {"points", std::move(points)}};
}

// A population-based training sweep's lineage for the page: a step per member and generation
// from the first (the member whose state it took, or null), and each member's final score (the
// mean of its seeds' final moving averages, at the most episodes a job has); null for any other
// sweep.
StatusOr<Json> LineageJson(ResultsReader& store, int64_t sweep, const std::vector<JobResult>& jobs,
                           const Objective& objective) {
  auto lineage = store.Lineage(sweep);
  if (!lineage.ok()) return lineage.status();
  if (lineage->empty()) return Json(nullptr);
  Json steps = Json::array();
  for (const LineageStep* s : MemberSteps(*lineage)) {  // a member's seeds share a step
    if (s->generation == 0) continue;
    steps.push_back(Json{{"generation", s->generation},
                         {"episode", s->episode},
                         {"member", s->member},
                         {"from", s->exploited() ? Json(s->parent_member) : Json(nullptr)},
                         {"score", Number(s->score)}});
  }
  int64_t episodes = 0;
  for (const JobResult& j : jobs) episodes = std::max(episodes, j.episodes);
  Json finals = Json::array();
  for (const auto& [member, score] : MemberFinals(*lineage, jobs, objective)) {
    finals.push_back(Json{{"member", member}, {"episode", episodes}, {"score", score}});
  }
  // Each job's member (by job id), so the page names a member's curves by it.
  Json member_of = Json::object();
  for (const LineageStep& s : *lineage) member_of[std::to_string(s.job_id)] = s.member;
  return Json{{"steps", std::move(steps)},
              {"finals", std::move(finals)},
              {"member_of", std::move(member_of)}};
}

// A job's row, as the page's table and chart read it.
Json JobRow(const JobResult& j) {
  Json row = Json{{"id", j.job_id},
                  {"params", Json::parse(j.params_json.str(), nullptr, false)},
                  {"seed", j.seed},
                  {"status", std::string(JobStatusName(j.status))},
                  {"episodes", j.episodes},
                  {"final_moving_average", Number(j.final_moving_average)},
                  {"best_reward", Number(j.best_reward)},
                  {"last_eval", Number(j.last_eval)},
                  {"seconds", j.seconds},
                  {"attempts", j.attempts},
                  {"error", j.error},
                  {"score", Number(JobScore(j))}};
  if (!j.devices.empty()) {
    row["worker"] = j.worker;
    row["devices"] = j.devices;
  }
  for (const auto& [name, value] : j.final_metrics) row["final_" + name] = Number(value);
  return row;
}

// The replies of /api/sweeps/ID by database and sweep, kept while the sweep's counts (every
// state and the episodes stored) stay the same: a page polling a finished sweep of a million
// episodes costs one cheap count a second, not a scan of them all.
class SweepReplyCache {
 public:
  std::optional<HttpReply> Find(const std::string& key, const std::string& fingerprint) {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = entries_.find(key);
    if (it == entries_.end() || it->second.first != fingerprint) return std::nullopt;
    return it->second.second;
  }
  void Put(const std::string& key, const std::string& fingerprint, const HttpReply& reply) {
    std::lock_guard<std::mutex> lock(mu_);
    if (entries_.size() >= 16 && entries_.count(key) == 0) entries_.erase(entries_.begin());
    entries_[key] = {fingerprint, reply};
  }

 private:
  std::mutex mu_;
  std::map<std::string, std::pair<std::string, HttpReply>> entries_;
};

SweepReplyCache& ReplyCache() {
  static SweepReplyCache cache;
  return cache;
}

HttpReply SweepJobs(ResultsReader& store, const std::string& db, int64_t sweep) {
  auto counts = store.Counts(sweep);
  if (!counts.ok()) return FromStatus(counts.status());
  const std::string key = db + "\n" + std::to_string(sweep);
  const std::string fingerprint = CountsJson(counts->front()).dump();
  if (auto cached = ReplyCache().Find(key, fingerprint)) return *cached;
  auto results = store.Results(sweep);
  if (!results.ok()) return FromStatus(results.status());
  auto objectives = store.Objectives(sweep);
  if (!objectives.ok()) return FromStatus(objectives.status());
  const Objective& objective = objectives->front();
  const bool paged = results->size() > kInlineJobs;
  const std::vector<std::string> swept = SweptParameters(*results);
  Json search = SearchJson(*results, swept, objective, paged);
  // A paged sweep's rows: the chart's, the first kChartJobs / kChartConfigurations seeds of each
  // of its best configurations (the page says how many of how many it draws).
  std::set<int64_t> charted;
  for (const Json& ids : search["best_first"]) {
    for (size_t k = 0; k < ids.size() && k < kChartJobs / kChartConfigurations; ++k) {
      charted.insert(ids[k].get<int64_t>());
    }
  }
  Json jobs = Json::array();
  std::set<std::string> metrics;  // a program's, each job's mean over its last 100 episodes
  for (const JobResult& j : *results) {
    for (const auto& [name, value] : j.final_metrics) metrics.insert(name);
    if (paged && charted.count(j.job_id) == 0) continue;
    jobs.push_back(JobRow(j));
  }
  auto stored = store.GetSweep(sweep);
  if (!stored.ok()) return FromStatus(stored.status());
  auto lineage = LineageJson(store, sweep, *results, objective);
  if (!lineage.ok()) return FromStatus(lineage.status());
  HttpReply reply = JsonReply(Json{{"sweep", CountsJson(counts->front())},
                                   {"spec", SpecSummary(stored->spec_text)},
                                   {"swept", swept},
                                   {"metrics", metrics},
                                   {"paged", paged},
                                   {"jobs_total", results->size()},
                                   {"jobs", std::move(jobs)},
                                   {"search", std::move(search)},
                                   {"pareto", FrontJson(*results, *objectives)},
                                   {"lineage", std::move(lineage).value()}});
  ReplyCache().Put(key, fingerprint, reply);
  return reply;
}

// A table cell's value to sort and filter by: a number, a text, or none (sorted last).
using Cell = std::optional<std::variant<double, std::string>>;

Cell CellOf(const JobResult& j, const std::string& key) {
  const auto number = [](double v) { return std::isnan(v) ? Cell() : Cell(v); };
  if (key == "id") return static_cast<double>(j.job_id);
  if (key == "seed") return static_cast<double>(j.seed);
  if (key == "episodes") return static_cast<double>(j.episodes);
  if (key == "attempts") return static_cast<double>(j.attempts);
  if (key == "status") return std::string(JobStatusName(j.status));
  if (key == "error") return j.error;
  if (key == "worker") return j.worker;
  if (key == "devices") return j.devices;
  if (key == "final_moving_average") return number(j.final_moving_average);
  if (key == "last_eval") return number(j.last_eval);
  if (key == "best_reward") return number(j.best_reward);
  if (key == "seconds") return number(j.seconds);
  if (key == "score") return number(JobScore(j));
  for (const auto& [name, value] : j.final_metrics) {
    if (key == "final_" + name) return number(value);
  }
  for (const auto& [name, value] : ParamFields(j.params_json)) {
    if (name != key) continue;
    if (const auto v = ParseDouble(value)) return *v;
    return value.size() >= 2 && value.front() == '"' ? value.substr(1, value.size() - 2) : value;
  }
  return std::nullopt;
}

// Whether `cell` reads as `text`: a number equal to it as a number, else the same text.
bool CellIs(const Cell& cell, const std::string& text) {
  if (!cell) return text.empty();
  if (const double* v = std::get_if<double>(&*cell)) {
    const auto want = ParseDouble(text);
    return want && *want == *v;
  }
  return std::get<std::string>(*cell) == text;
}

// The sweeps' tables in the order a request sorted them (expansion positions), by database,
// sweep, sort and filter, while the sweep's counts stay the same: a page of a million jobs
// turned to the next costs a page, not a sort of them all.
class TableOrderCache {
 public:
  std::shared_ptr<const std::vector<int64_t>> Find(const std::string& key,
                                                   const std::string& fingerprint) {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = entries_.find(key);
    if (it == entries_.end() || it->second.first != fingerprint) return nullptr;
    return it->second.second;
  }
  void Put(const std::string& key, const std::string& fingerprint,
           std::shared_ptr<const std::vector<int64_t>> order) {
    std::lock_guard<std::mutex> lock(mu_);
    if (entries_.size() >= 4 && entries_.count(key) == 0) entries_.erase(entries_.begin());
    entries_[key] = {fingerprint, std::move(order)};
  }

 private:
  std::mutex mu_;
  std::map<std::string, std::pair<std::string, std::shared_ptr<const std::vector<int64_t>>>>
      entries_;
};

// The expansion positions (jobs.idx) of the sweep's jobs sorted by `sort` (nulls last; ties by
// position) and filtered by `key`=`value` (none when `key` is empty).
StatusOr<std::vector<int64_t>> SortedPositions(ResultsReader& store, int64_t sweep,
                                               const std::string& sort, bool descending,
                                               const std::string& key, const std::string& value) {
  auto results = store.Results(sweep);
  if (!results.ok()) return results.status();
  std::vector<std::pair<Cell, int64_t>> cells;  // (its value, its position)
  for (const JobResult& j : *results) {
    if (!key.empty() && !CellIs(CellOf(j, key), value)) continue;
    cells.emplace_back(CellOf(j, sort), j.index);
  }
  std::stable_sort(cells.begin(), cells.end(), [descending](const auto& a, const auto& b) {
    if (!a.first || !b.first) return a.first.has_value() && !b.first.has_value();
    if (a.first->index() != b.first->index()) return a.first->index() < b.first->index();
    return descending ? *b.first < *a.first : *a.first < *b.first;
  });
  std::vector<int64_t> positions;
  positions.reserve(cells.size());
  for (const auto& [cell, index] : cells) positions.push_back(index);
  return positions;
}

// /api/sweeps/ID/jobs?offset=O&limit=L&sort=KEY&desc=0|1&where=K=V: rows [O, O + L) of the
// sweep's table sorted by KEY (a column or a parameter; id by default), those where K reads as V
// only, and how many there are in all. By id it reads just those rows; sorted otherwise, or
// filtered, it sorts every job once (kept while the counts stay the same).
HttpReply SweepTable(ResultsReader& store, const std::string& db, int64_t sweep,
                     const Query& query) {
  if (Status s = CheckQuery(query, {"offset", "limit", "sort", "desc", "where"}); !s.ok()) {
    return ErrorReply(400, s.message());
  }
  auto offset = IntParam(query, "offset", 0, int64_t{1} << 40, 0);
  if (!offset.ok()) return ErrorReply(400, offset.status().message());
  auto limit = IntParam(query, "limit", 1, kMaxTableRows, 100);
  if (!limit.ok()) return ErrorReply(400, limit.status().message());
  auto desc = IntParam(query, "desc", 0, 1, 0);
  if (!desc.ok()) return ErrorReply(400, desc.status().message());
  std::string sort = "id", where;
  for (const auto& [k, v] : query) {
    if (k == "sort") sort = v;
    if (k == "where") where = v;
  }
  if (sort.empty() || sort.size() > 200) return ErrorReply(400, "sort: expected a column's name");
  const size_t eq = where.find('=');
  if (!where.empty() && (eq == std::string::npos || eq == 0)) {
    return ErrorReply(400, "where: expected KEY=VALUE");
  }
  const std::string key = where.empty() ? "" : std::string(Trim(where.substr(0, eq)));
  const std::string value = where.empty() ? "" : std::string(Trim(where.substr(eq + 1)));
  auto counts = store.Counts(sweep);
  if (!counts.ok()) return FromStatus(counts.status());
  const SweepCounts& c = counts->front();
  Json rows = Json::array();
  int64_t total = c.queued + c.running + c.paused + c.done + c.failed + c.cancelled + c.stopped;
  if (sort == "id" && key.empty()) {
    // Expansion order is id order: the rows are read by position, the first at the offset's.
    const int64_t first = *desc ? std::max<int64_t>(0, total - *offset - *limit) : *offset;
    const int64_t end = *desc ? total - *offset : *offset + *limit;
    auto from = store.IndexAt(sweep, first);
    if (!from.ok()) return FromStatus(from.status());
    auto to = store.IndexAt(sweep, end);
    if (!to.ok()) return FromStatus(to.status());
    if (*from && end > first) {
      auto page = store.Results(sweep, {}, std::nullopt,
                                {**from, *to ? **to : std::numeric_limits<int64_t>::max()});
      if (!page.ok()) return FromStatus(page.status());
      if (*desc) std::reverse(page->begin(), page->end());
      for (const JobResult& j : *page) rows.push_back(JobRow(j));
    }
  } else {
    static TableOrderCache cache;
    const std::string cache_key = db + "\n" + std::to_string(sweep) + "\n" + sort + "\n" +
                                  std::to_string(*desc) + "\n" + where;
    const std::string fingerprint = CountsJson(c).dump();
    auto order = cache.Find(cache_key, fingerprint);
    if (order == nullptr) {
      auto sorted = SortedPositions(store, sweep, sort, *desc != 0, key, value);
      if (!sorted.ok()) return FromStatus(sorted.status());
      order = std::make_shared<const std::vector<int64_t>>(std::move(sorted).value());
      cache.Put(cache_key, fingerprint, order);
    }
    total = static_cast<int64_t>(order->size());
    // Each row of the page by its position.
    for (int64_t k = *offset; k < std::min(total, *offset + *limit); ++k) {
      const int64_t at = (*order)[static_cast<size_t>(k)];
      auto one = store.Results(sweep, {}, std::nullopt, {at, at + 1});
      if (!one.ok()) return FromStatus(one.status());
      for (const JobResult& j : *one) rows.push_back(JobRow(j));
    }
  }
  return JsonReply(Json{{"total", total}, {"offset", *offset}, {"rows", std::move(rows)}});
}

HttpReply Curves(ResultsReader& store, int64_t sweep, const Query& query) {
  if (Status s = CheckQuery(query, {"width", "jobs", "from"}); !s.ok()) {
    return ErrorReply(400, s.message());
  }
  auto width = IntParam(query, "width", 1, 1'000'000'000, std::nullopt);
  if (!width.ok()) return ErrorReply(400, width.status().message());
  auto jobs = IntListParam(query, "jobs", 1, INT64_MAX, kMaxListedJobs);
  if (!jobs.ok()) return ErrorReply(400, jobs.status().message());
  auto from = IntListParam(query, "from", 0, INT64_MAX / 1'000'000'000, kMaxListedJobs);
  if (!from.ok()) return ErrorReply(400, from.status().message());
  if (jobs->size() != from->size()) {
    return ErrorReply(400, "jobs and from: expected as many buckets as jobs");
  }
  std::vector<std::pair<int64_t, int64_t>> wanted;
  for (size_t i = 0; i < jobs->size(); ++i) wanted.emplace_back((*jobs)[i], (*from)[i]);
  auto buckets = store.Curves(sweep, *width, wanted);
  if (!buckets.ok()) return FromStatus(buckets.status());
  // One entry per job: its buckets' indices and means as parallel arrays (compact to send).
  Json out = Json::array();
  int64_t current = -1;
  for (const CurveBucket& b : *buckets) {
    if (b.job_id != current) {
      out.push_back(Json{{"id", b.job_id},
                         {"bucket", Json::array()},
                         {"count", Json::array()},
                         {"reward", Json::array()},
                         {"steps", Json::array()},
                         {"eval", Json::array()}});
      current = b.job_id;
    }
    Json& job = out.back();
    job["bucket"].push_back(b.bucket);
    job["count"].push_back(b.count);
    job["reward"].push_back(Number(b.reward));
    job["steps"].push_back(Number(b.steps));
    job["eval"].push_back(Number(b.eval));
  }
  return JsonReply(Json{{"width", *width}, {"jobs", std::move(out)}});
}

HttpReply JobEpisodes(ResultsReader& store, int64_t job, const Query& query) {
  if (Status s = CheckQuery(query, {"after", "limit"}); !s.ok())
    return ErrorReply(400, s.message());
  auto after = IntParam(query, "after", -1, INT64_MAX - 1, -1);
  if (!after.ok()) return ErrorReply(400, after.status().message());
  auto limit = IntParam(query, "limit", 1, kMaxEpisodesPage, 1000);
  if (!limit.ok()) return ErrorReply(400, limit.status().message());
  auto rows = store.EpisodesPage(job, *after + 1, *limit);
  if (!rows.ok()) return FromStatus(rows.status());
  Json episodes = Json::array();
  for (const EpisodeResult& e : *rows) {
    episodes.push_back(Json{{"episode", e.episode},
                            {"total_reward", e.total_reward},
                            {"steps", e.steps},
                            {"reached_goal", e.reached_goal},
                            {"eval_reward", Number(e.eval_reward)}});
  }
  return JsonReply(Json{{"job", job}, {"episodes", std::move(episodes)}});
}

// The id in a path segment: digits only, a positive int64.
std::optional<int64_t> PathId(const std::string& text) {
  const std::optional<int64_t> v = ExactInt(text);
  if (!v || *v < 1) return std::nullopt;
  return v;
}

// Equal strings in time that does not depend on where they differ.
bool SameSecret(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  }
  return diff == 0;
}

// The job's stored agent driving one episode from `seed`'s start state, and its maps: the data
// of client/agent_view/agent_view.js. 404 with the reason when there is no agent to show.
HttpReply JobAgent(ResultsReader& store, int64_t job_id, const Query& query,
                   const ModelSizeFn& model_size) {
  uint64_t seed = 0;
  for (const auto& [key, value] : query) {
    if (key != "seed") continue;
    const std::optional<int64_t> v = ExactInt(value);
    if (!v || *v < 0) return ErrorReply(400, "seed: expected a non-negative integer");
    seed = static_cast<uint64_t>(*v);
  }
  auto job = LoadJobModel(store, job_id, model_size);
  if (!job.ok()) {
    // A program's job: no agent to drive, its file to download.
    if (auto artifact = LoadJobArtifact(store, job_id); artifact.ok()) {
      const ProgramArtifact& a = artifact->artifact;
      return JsonReply(Json{{"artifact",
                             {{"file", a.file_name},
                              {"bytes", a.bytes.size()},
                              {"episodes", a.episodes},
                              {"from_checkpoint", a.from_checkpoint},
                              {"download", "/api/jobs/" + std::to_string(job_id) + "/artifact"}}}});
    }
    return ErrorReply(job.status().code() == Status::Code::kIoError ? 500 : 404,
                      job.status().message());
  }
  AgentModel& model = *job->model;
  const std::vector<AgentStep> steps =
      PlayEpisode(model, StartOf(model, seed, 0), GymTimeLimit(model));
  const std::string title = "job " + std::to_string(job_id) + " (" +
                            std::string(model.algorithm()) + ", trained with seed " +
                            std::to_string(job->job.seed) + "): from seed " + std::to_string(seed) +
                            ", " + std::to_string(steps.size() - 1) + " steps";
  return {200, "application/json", AgentViewData(model, title, steps)};
}

// A program's job's agent, its file as the program wrote it, to download under its own name
// (letters, digits, '.', '_' and '-' kept, anything else '_').
HttpReply JobArtifactFile(ResultsReader& store, int64_t job_id) {
  auto artifact = LoadJobArtifact(store, job_id);
  if (!artifact.ok()) {
    return ErrorReply(artifact.status().code() == Status::Code::kIoError ? 500 : 404,
                      artifact.status().message());
  }
  std::string name = "job-" + std::to_string(job_id) + "-" + artifact->artifact.file_name;
  for (char& c : name) {
    const bool plain =
        std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
    if (!plain) c = '_';
  }
  HttpReply reply{200, "application/octet-stream", std::move(artifact->artifact.bytes), name};
  return reply;
}

// The page with its STATUS table filled in: every job status's name, as this binary spells it,
// in the order `status` shows them.
std::string WithStatusNames(std::string_view page) {
  std::string out(page);
  std::string table = "{";
  for (const JobStatus s : kJobStatusesShown) {
    const std::string name(JobStatusName(s));
    table += (table.size() > 1 ? ", " : "") + name + ": " + Json(name).dump();
  }
  table += "}";
  const std::string slot = "/*@STATUS@*/null";
  if (const size_t at = out.find(slot); at != std::string::npos)
    out.replace(at, slot.size(), table);
  return out;
}

}  // namespace

HttpReply HandleDashboardRequest(const std::string& db, const std::string& path, const Query& query,
                                 const ModelSizeFn& model_size) {
  if (path == "/" || path == "/index.html") {
    if (Status s = CheckQuery(query, {"sweep", "compare", "y", "best"}); !s.ok()) {
      return ErrorReply(400, s.message());
    }
    static const std::string kPage = WithStatusNames(DashboardPage());  // once: it never changes
    return {200, "text/html; charset=utf-8", kPage};
  }
  if (path == "/job") {
    if (Status s = CheckQuery(query, {"id", "seed"}); !s.ok()) return ErrorReply(400, s.message());
    return {200, "text/html; charset=utf-8", WithAgentViewJs(JobPage())};
  }
  // The embedded chart library: these three names only.
  if (path == "/static/uplot.js") {
    return {200, "application/javascript; charset=utf-8", std::string(UPlotJs())};
  }
  if (path == "/static/uplot.css") return {200, "text/css", std::string(UPlotCss())};
  if (path == "/static/uplot-LICENSE") {
    return {200, "text/plain; charset=utf-8", std::string(UPlotLicense())};
  }
  const std::vector<std::string> parts = Split(path, '/');  // "", "api", ...
  if (parts.size() < 3 || !parts[0].empty() || parts[1] != "api") {
    return ErrorReply(404, "no such page: " + path);
  }
  auto open = [&db]() { return ResultsReader::Open(db); };
  if (parts.size() == 3 && parts[2] == "sweeps") {
    if (Status s = CheckQuery(query, {}); !s.ok()) return ErrorReply(400, s.message());
    auto store = open();
    if (!store.ok()) return FromStatus(store.status());
    return Sweeps(**store);
  }
  if ((parts.size() == 4 || parts.size() == 5) && parts[2] == "sweeps") {
    const std::optional<int64_t> id = PathId(parts[3]);
    if (!id) return ErrorReply(404, "no sweep " + parts[3]);
    if (parts.size() == 4) {
      if (Status s = CheckQuery(query, {}); !s.ok()) return ErrorReply(400, s.message());
      auto store = open();
      if (!store.ok()) return FromStatus(store.status());
      return SweepJobs(**store, db, *id);
    }
    if (parts[4] == "jobs") {
      auto store = open();
      if (!store.ok()) return FromStatus(store.status());
      return SweepTable(**store, db, *id, query);
    }
    if (parts[4] == "curves") {
      auto store = open();
      if (!store.ok()) return FromStatus(store.status());
      return Curves(**store, *id, query);
    }
  }
  if (parts.size() == 5 && parts[2] == "jobs" && parts[4] == "agent") {
    const std::optional<int64_t> id = PathId(parts[3]);
    if (!id) return ErrorReply(404, "no job " + parts[3]);
    if (Status s = CheckQuery(query, {"seed"}); !s.ok()) return ErrorReply(400, s.message());
    auto store = open();
    if (!store.ok()) return FromStatus(store.status());
    return JobAgent(**store, *id, query, model_size);
  }
  if (parts.size() == 5 && parts[2] == "jobs" && parts[4] == "artifact") {
    const std::optional<int64_t> id = PathId(parts[3]);
    if (!id) return ErrorReply(404, "no job " + parts[3]);
    if (Status s = CheckQuery(query, {}); !s.ok()) return ErrorReply(400, s.message());
    auto store = open();
    if (!store.ok()) return FromStatus(store.status());
    return JobArtifactFile(**store, *id);
  }
  if (parts.size() == 5 && parts[2] == "jobs" && parts[4] == "episodes") {
    const std::optional<int64_t> id = PathId(parts[3]);
    if (!id) return ErrorReply(404, "no job " + parts[3]);
    auto store = open();
    if (!store.ok()) return FromStatus(store.status());
    return JobEpisodes(**store, *id, query);
  }
  return ErrorReply(404, "no such page: " + path);
}

bool IsLoopbackHost(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

StatusOr<std::pair<std::string, int>> ParseListenAddress(const std::string& listen,
                                                         const std::string& flag) {
  const Status bad = Status::InvalidArgument(
      flag + " " + listen + ": expected HOST:PORT, e.g. 127.0.0.1:8080 (port 0: any free one)");
  std::string host;
  std::string port_text;
  if (!listen.empty() && listen[0] == '[') {
    const size_t close = listen.find(']');
    if (close == std::string::npos || close + 1 >= listen.size() || listen[close + 1] != ':') {
      return bad;
    }
    host = listen.substr(1, close - 1);
    port_text = listen.substr(close + 2);
  } else {
    const size_t colon = listen.rfind(':');
    if (colon == std::string::npos) return bad;
    host = listen.substr(0, colon);
    port_text = listen.substr(colon + 1);
  }
  const std::optional<int64_t> port = ExactInt(port_text);
  if (host.empty() || host.size() > 255 || !port || *port < 0 || *port > 65535) return bad;
  return std::make_pair(host, static_cast<int>(*port));
}

struct DashboardServer::Impl {
  explicit Impl(const DashboardOptions& o) : options(o), server(o.limits) {}
  DashboardOptions options;
  std::string host;
  int port = 0;
  BoundedServer server;
  std::atomic<bool> stop_requested{false};
};

DashboardServer::DashboardServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DashboardServer::~DashboardServer() { Stop(); }

StatusOr<std::unique_ptr<DashboardServer>> DashboardServer::Create(
    const DashboardOptions& options) {
  auto address = ParseListenAddress(options.listen, options.listen_flag);
  if (!address.ok()) return address.status();
  if (!options.token.empty() && options.token.size() < 16) {
    return Status::InvalidArgument(options.token_flag +
                                   ": the token is shorter than 16 characters");
  }
  if (!IsLoopbackHost(address->first) && options.token.empty()) {
    return Status::InvalidArgument(options.listen_flag + " " + options.listen +
                                   " is reachable from other machines: give " + options.token_flag +
                                   " (every request must then carry the token)");
  }
  auto impl = std::make_unique<Impl>(options);
  impl->host = address->first;
  impl->port = address->second;
  httplib::Server& s = impl->server;
  s.set_payload_max_length(0);  // GET only: no request body is read
  s.set_read_timeout(5, 0);
  s.set_write_timeout(5, 0);
  const std::string token = options.token;
  s.set_pre_routing_handler([token](const httplib::Request& req, httplib::Response& res) {
    if (token.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const std::string header = req.get_header_value("Authorization");
    const bool by_header = header.rfind("Bearer ", 0) == 0 && SameSecret(header.substr(7), token);
    const bool by_query = req.has_param("token") && SameSecret(req.get_param_value("token"), token);
    if (by_header || by_query) return httplib::Server::HandlerResponse::Unhandled;
    res.status = 401;
    res.set_header("WWW-Authenticate", "Bearer");
    res.set_content("{\"error\":\"unauthorized\"}", kJsonType);
    return httplib::Server::HandlerResponse::Handled;
  });
  const std::string db = options.db;
  const ModelSizeFn model_size = options.model_size;
  auto handle = [db, model_size](const httplib::Request& req, httplib::Response& res) {
    Query query(req.params.begin(), req.params.end());
    const HttpReply reply = HandleDashboardRequest(db, req.path, query, model_size);
    res.status = reply.status;
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("Content-Security-Policy",
                   "default-src 'none'; script-src 'self' 'unsafe-inline'; style-src 'self' "
                   "'unsafe-inline'; img-src data:; connect-src 'self'");
    if (!reply.attachment.empty()) {
      res.set_header("Content-Disposition", "attachment; filename=\"" + reply.attachment + "\"");
    }
    res.set_content(reply.body, reply.content_type);
  };
  s.Get(R"(/.*)", handle);
  // Every other method: nothing changes anything here.
  auto refuse = [](const httplib::Request&, httplib::Response& res) {
    res.status = 405;
    res.set_content("{\"error\":\"read-only: GET only\"}", kJsonType);
  };
  s.Post(R"(/.*)", refuse);
  s.Put(R"(/.*)", refuse);
  s.Delete(R"(/.*)", refuse);
  s.Patch(R"(/.*)", refuse);
  return std::unique_ptr<DashboardServer>(new DashboardServer(std::move(impl)));
}

StatusOr<int> DashboardServer::Bind() {
  httplib::Server& s = impl_->server;
  if (impl_->port == 0) {
    const int port = s.bind_to_any_port(impl_->host);
    if (port <= 0) {
      return Status::Unavailable(impl_->options.listen_flag + " " + impl_->options.listen +
                                 ": cannot bind");
    }
    impl_->port = port;
    impl_->server.WidenBacklog();
    return port;
  }
  if (!s.bind_to_port(impl_->host, impl_->port)) {
    return Status::Unavailable(impl_->options.listen_flag + " " + impl_->options.listen +
                               ": cannot bind (in use, or not an address of this machine)");
  }
  impl_->server.WidenBacklog();
  return impl_->port;
}

Status DashboardServer::Serve(const std::atomic<bool>& stop) {
  std::atomic<bool> done{false};
  // Asks again until the server has stopped: a stop() before listening began does nothing.
  std::thread watcher([this, &stop, &done] {
    while (!done.load()) {
      if (stop.load() || impl_->stop_requested.load()) impl_->server.stop();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  const bool ok = impl_->server.listen_after_bind();
  done.store(true);
  watcher.join();
  impl_->server.StopGate();
  if (!ok && !stop.load()) return Status::Unavailable("the dashboard stopped serving");
  return Status::Ok();
}

void DashboardServer::Stop() {
  impl_->stop_requested.store(true);
  impl_->server.stop();
  impl_->server.StopGate();
}

}  // namespace mcsweep
