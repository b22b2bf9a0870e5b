#include "common/database/results_reader.h"

#include <fmt/format.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "common/database/database_file.h"
#include "common/database/episode_blocks.h"
#include "common/database/objective_sql.h"
#include "common/database/statement.h"
#include "common/program_params.h"
#include "common/text.h"

namespace mcsweep {
namespace {

// The mean reward of the last 100 stored episodes of the job `job` names (a column), summed
// newest first: the final_ma100 column, which the objective's formula (objective_sql.h) sums
// in the same order, so a reward objective over 100 episodes gives its bits.
constexpr int64_t kLastEpisodes = 100;

// Whether `o`'s values are what Results() reads anyway: final_ma100 (reward over 100 episodes)
// and the last evaluation are the formula's own values for those, summed in its order.
bool InHand(const Objective& o) {
  return o.kind == Objective::Kind::kEval ||
         (o.kind == Objective::Kind::kReward && o.window == kLastEpisodes);
}

// "WITH a, b " of the common table expressions `ctes` that are not empty; "" for none.
std::string With(const std::vector<std::string>& ctes) {
  std::string out;
  for (const std::string& c : ctes) {
    if (!c.empty()) out += (out.empty() ? "WITH " : ", ") + c;
  }
  return out.empty() ? out : out + " ";
}

}  // namespace

StatusOr<std::unique_ptr<ResultsReader>> ResultsReader::Open(const std::string& path) {
  auto file = OpenDatabaseFile(path, /*read_only=*/true);
  if (!file.ok()) return file.status();
  return std::unique_ptr<ResultsReader>(
      new ResultsReader(file->db, path, file->scheduler_columns, file->summary_columns));
}

ResultsReader::ResultsReader(sqlite3* db, std::string path, bool scheduler_columns,
                             bool summary_columns)
    : db_(db),
      path_(std::move(path)),
      scheduler_columns_(scheduler_columns),
      summary_columns_(summary_columns),
      layout_(HasTable("episode_blocks") ? EpisodeLayout::kBlocks : EpisodeLayout::kRows),
      statements_(std::make_unique<StatementCache>(db)) {}

ResultsReader::~ResultsReader() {
  statements_.reset();  // its statements before the connection
  sqlite3_close(db_);
}

Status ResultsReader::Error(const std::string& what) const {
  return Status::IoError(what + ": " + sqlite3_errmsg(db_));
}

StatusOr<std::vector<SweepCounts>> ResultsReader::Counts(int64_t sweep_id) {
  std::vector<SweepCounts> out;
  if (HasTable("job_counts")) {
    MCSWEEP_RETURN_IF_ERROR(CountsFromSummary(sweep_id, &out));
  } else {
    MCSWEEP_RETURN_IF_ERROR(CountsFromJobs(sweep_id, &out));
  }
  // The searches their budgets ended: few, read at once.
  if (!out.empty() && HasTable("search_ends")) {
    Stmt ends(db_, "SELECT sweep_id, reason FROM search_ends WHERE ? = 0 OR sweep_id = ?");
    if (!ends.ok()) return Error("search ends");
    ends.Int(1, sweep_id);
    ends.Int(2, sweep_id);
    std::map<int64_t, std::string> reasons;
    while (ends.Step() == SQLITE_ROW) reasons[ends.ColInt(0)] = ends.ColText(1);
    for (SweepCounts& c : out) {
      if (const auto it = reasons.find(c.sweep_id); it != reasons.end()) c.search_end = it->second;
    }
  }
  if (sweep_id != 0 && out.empty()) {
    return Status::NotFound("no sweep " + std::to_string(sweep_id));
  }
  return out;
}

Status ResultsReader::CountsFromSummary(int64_t sweep_id, std::vector<SweepCounts>* out) {
  using J = JobStatus;
  Stmt s(db_,
         "SELECT s.id, s.name, s.algorithm, s.created_at, s.status, s.jobs, s.episodes_per_job, "
         "c.status, c.jobs, c.episodes, c.started, c.unrun FROM sweeps s JOIN job_counts c ON "
         "c.sweep_id = s.id WHERE (?1 = 0 OR s.id = ?1) AND c.jobs > 0 ORDER BY s.id");
  if (!s.ok()) return Error("counts");
  s.Int(1, sweep_id);
  int64_t planned_jobs = 0, episodes_per_job = 0, jobs = 0;
  bool to_come = false;  // its plan's jobs not stored yet count (an active or cancelled sweep)
  bool active = false;
  // A sweep's rows are read in turn; each ends with what its jobs still to come add.
  const auto end_sweep = [&] {
    if (out->empty()) return;
    SweepCounts& c = out->back();
    const int64_t later = std::max<int64_t>(planned_jobs - jobs, 0);
    if (to_come) c.episodes_total += later * episodes_per_job;
    c.to_propose = active ? later : 0;
  };
  while (s.Step() == SQLITE_ROW) {
    const int64_t id = s.ColInt(0);
    if (out->empty() || out->back().sweep_id != id) {
      end_sweep();
      SweepCounts c;
      c.sweep_id = id;
      c.name = s.ColText(1);
      c.algorithm = s.ColText(2);
      c.created_at = s.ColReal(3);
      const SweepStatus status = s.ColSweepStatus(4);
      active = status == SweepStatus::kActive;
      to_come = active || status == SweepStatus::kCancelled;
      planned_jobs = s.ColInt(5);
      episodes_per_job = s.ColInt(6);
      jobs = 0;
      out->push_back(c);
    }
    SweepCounts& c = out->back();
    const J status = s.ColJobStatus(7);
    const int64_t n = s.ColInt(8), episodes = s.ColInt(9);
    jobs += n;
    c.episodes_stored += episodes;
    c.episodes_total +=
        status == J::kStopped || status == J::kFailed ? episodes : n * episodes_per_job;
    switch (status) {
      case J::kQueued:
        c.queued += n;
        c.interrupted += s.ColInt(10);
        break;
      case J::kRunning:
        c.running += n;
        break;
      case J::kPaused:
        c.paused += n;
        break;
      case J::kDone:
        c.done += n;
        break;
      case J::kFailed:
        c.failed += n;
        c.failed_unrun += s.ColInt(11);
        break;
      case J::kCancelled:
        c.cancelled += n;
        break;
      case J::kStopped:
        c.stopped += n;
        break;
    }
  }
  end_sweep();
  return Status::Ok();
}

Status ResultsReader::CountsFromJobs(int64_t sweep_id, std::vector<SweepCounts>* out) {
  using J = JobStatus;
  // The count of the sweep's jobs of a status.
  const auto sum = [](JobStatus st) { return "SUM(j.status = " + SqlName(st) + ")"; };
  static const std::string kSql =
      "SELECT s.id, s.name, s.algorithm, s.created_at, "
      // The planned episodes: a job's all, but what a scheduler stopped or a failure ended
      // (their run is over); a cancelled job's and a cancelled sweep's jobs still to come
      // count whole, so its progress is the share of the plan that ran, not 100%.
      "SUM(CASE WHEN j.status IN " +
      SqlNames({J::kStopped, J::kFailed}) +
      " THEN j.episodes "
      "ELSE s.episodes_per_job END) + "
      "(CASE WHEN s.status IN (" +
      SqlName(SweepStatus::kActive) + ", " + SqlName(SweepStatus::kCancelled) +
      ") THEN s.jobs - COUNT(j.id) ELSE 0 END) * "
      "s.episodes_per_job, " +
      sum(J::kQueued) + ", " + sum(J::kRunning) + ", " + sum(J::kDone) + ", " + sum(J::kFailed) +
      ", " + sum(J::kCancelled) + ", SUM(j.episodes), " + sum(J::kPaused) + ", " +
      sum(J::kStopped) + ", CASE WHEN s.status = " + SqlName(SweepStatus::kActive) +
      " THEN s.jobs - COUNT(j.id) ELSE 0 END, "
      "SUM(j.status = " +
      SqlName(J::kQueued) +
      " AND j.episodes > 0), SUM(CASE WHEN j.status = " + SqlName(J::kFailed) +
      " THEN MAX(0, s.episodes_per_job - j.episodes) ELSE 0 END) "
      "FROM sweeps s JOIN jobs j ON j.sweep_id = s.id WHERE ? = 0 OR s.id = ? "
      "GROUP BY s.id ORDER BY s.id";
  Stmt s(db_, kSql.c_str());
  if (!s.ok()) return Error("counts");
  s.Int(1, sweep_id);
  s.Int(2, sweep_id);
  while (s.Step() == SQLITE_ROW) {
    SweepCounts c;
    c.sweep_id = s.ColInt(0);
    c.name = s.ColText(1);
    c.algorithm = s.ColText(2);
    c.created_at = s.ColReal(3);
    c.episodes_total = s.ColInt(4);
    c.queued = s.ColInt(5);
    c.running = s.ColInt(6);
    c.done = s.ColInt(7);
    c.failed = s.ColInt(8);
    c.cancelled = s.ColInt(9);
    c.episodes_stored = s.ColInt(10);
    c.paused = s.ColInt(11);
    c.stopped = s.ColInt(12);
    c.to_propose = s.ColInt(13);
    c.interrupted = s.ColInt(14);
    c.failed_unrun = s.ColInt(15);
    out->push_back(c);
  }
  return Status::Ok();
}

StatusOr<std::vector<JobSteps>> ResultsReader::UnfinishedJobSteps(int64_t sweep_id) {
  const std::string sql =
      "SELECT (SELECT episodes_per_job FROM sweeps WHERE id = ?1), j.episodes, " +
      RecentStepsSql("j.id", layout_) + " FROM jobs j WHERE j.sweep_id = ?1 AND j.status IN " +
      SqlUnendedJobStatuses();
  Stmt s(db_, sql.c_str());
  if (!s.ok()) return Error("job steps");
  s.Int(1, sweep_id);
  std::vector<JobSteps> out;
  while (s.Step() == SQLITE_ROW) {
    JobSteps j;
    j.planned = s.ColInt(0);
    j.done = j.seen = s.ColInt(1);
    j.recent = s.ColReal(2);  // NaN: none stored yet
    j.steps = std::isnan(j.recent) ? 0 : static_cast<int64_t>(j.recent * j.done);
    out.push_back(j);
  }
  if (s.failed()) return Error("job steps");
  return out;
}

namespace {

// One read transaction over the queries of a call, when the connection is in none: every
// query sees the same snapshot, and the file's locks are taken once, not once a statement (a
// query a job for a million jobs spent most of its time in fcntl and fstat).
class ReadTransaction {
 public:
  explicit ReadTransaction(sqlite3* db) : db_(db) {
    began_ = sqlite3_get_autocommit(db_) != 0 &&
             sqlite3_exec(db_, "BEGIN", nullptr, nullptr, nullptr) == SQLITE_OK;
  }
  ~ReadTransaction() {
    if (began_) sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr);
  }
  ReadTransaction(const ReadTransaction&) = delete;
  ReadTransaction& operator=(const ReadTransaction&) = delete;

 private:
  sqlite3* db_;
  bool began_ = false;
};

}  // namespace

std::string ResultsReader::ResultColumns() const {
  // An ended job's are on its row (schema 7): a million jobs' results are one pass over the
  // jobs. The others' (and every job's in an older file) come from their episodes, by the same
  // text (JobResultsOf).
  const JobResultsSql live = JobResultsOf("j.id", layout_);
  if (!summary_columns_) {
    return live.last100_mean + ", " + live.best_reward + ", " + live.total_seconds + ", " +
           live.last_eval;
  }
  const auto kept = [&](const char* column, const std::string& otherwise) {
    return std::string("CASE WHEN j.total_seconds IS NOT NULL THEN j.") + column + " ELSE " +
           otherwise + " END";
  };
  return kept("last100_mean", live.last100_mean) + ", " + kept("best_reward", live.best_reward) +
         ", COALESCE(j.total_seconds, " + live.total_seconds + "), " +
         kept("last_eval", live.last_eval);
}

StatusOr<std::vector<JobResult>> ResultsReader::Results(
    int64_t sweep_id, const std::vector<std::pair<std::string, std::string>>& where,
    const std::optional<Objective>& ranked_by, JobIndices indices) {
  const ReadTransaction snapshot(db_);
  std::string filters;
  for (size_t i = 0; i < where.size(); ++i) {
    // json_extract of a number is a number, so a bound number compares numerically; a key that
    // is not a parameter extracts NULL and matches nothing.
    filters += " AND json_extract(j.params, '$.' || ?) = ?";
  }
  const std::string sql = "SELECT j.id, j.params, j.seed, j.status, j.episodes, " +
                          ResultColumns() + ", j.attempts, COALESCE(j.worker, ''), " +
                          std::string(scheduler_columns_ ? "COALESCE(j.error, j.reason, ''), "
                                                         : "COALESCE(j.error, ''), ") +
                          "j.idx FROM jobs j WHERE j.sweep_id = ?1 AND j.idx >= ?2 AND j.idx < ?3" +
                          filters + " ORDER BY j.idx";
  Stmt s(db_, sql.c_str());
  if (!s.ok()) return Error("results");
  s.Int(1, sweep_id);
  s.Int(2, indices.from);
  s.Int(3, indices.to);
  int index = 4;
  for (const auto& [key, value] : where) {
    s.Text(index++, key);
    if (const auto number = ParseDouble(value)) {
      s.Real(index++, *number);
    } else if (value == "true" || value == "false") {
      s.Int(index++, value == "true" ? 1 : 0);
    } else {
      s.Text(index++, value);
    }
  }
  std::vector<JobResult> out;
  {
    // Room for every row at once: a million results moved as the vector grew cost a tenth of
    // the read and half as much memory again.
    Stmt n(db_, "SELECT COUNT(*) FROM jobs WHERE sweep_id = ? AND idx >= ? AND idx < ?");
    n.Int(1, sweep_id);
    n.Int(2, indices.from);
    n.Int(3, indices.to);
    if (n.ok() && n.Step() == SQLITE_ROW) out.reserve(static_cast<size_t>(n.ColInt(0)));
  }
  while (s.Step() == SQLITE_ROW) {
    JobResult r;
    r.job_id = s.ColInt(0);
    // A configuration's seeds share the one copy of their parameters.
    const auto* params = reinterpret_cast<const char*>(sqlite3_column_text(s.get(), 1));
    r.params_json =
        ParamsAfter(out, std::string_view(params == nullptr ? "" : params,
                                          static_cast<size_t>(sqlite3_column_bytes(s.get(), 1))));
    r.seed = static_cast<uint64_t>(s.ColInt(2));
    r.status = s.ColJobStatus(3);
    r.episodes = s.ColInt(4);
    r.final_moving_average = s.ColReal(5);
    r.best_reward = s.ColReal(6);
    r.seconds = s.ColReal(7);
    r.last_eval = s.ColReal(8);
    r.attempts = s.ColInt(9);
    r.worker = s.ColText(10);
    r.error = s.ColText(11);
    r.index = s.ColInt(12);
    out.push_back(std::move(r));
  }
  if (s.failed()) return Error("results");  // not the rows before it as if they were all
  // No row: an unknown sweep, or every job filtered out by `where`.
  if (out.empty()) MCSWEEP_RETURN_IF_ERROR(CheckSweep(sweep_id));
  // Only a user's program names metrics: a built-in trainer's million jobs cost no query each.
  if (!out.empty() && HasTable("episode_metrics") && IsProgramSweep(sweep_id)) {
    MCSWEEP_RETURN_IF_ERROR(ReadFinalMetrics(&out));
  }
  if (!out.empty() && HasTable("job_devices")) MCSWEEP_RETURN_IF_ERROR(ReadDevices(sweep_id, &out));
  if (!out.empty()) MCSWEEP_RETURN_IF_ERROR(FillScores(sweep_id, ranked_by, &out, indices));
  return out;
}

Status ResultsReader::ReadDevices(int64_t sweep_id, std::vector<JobResult>* jobs) {
  // Where its jobs ran, those their workers pinned or gave GPUs: few rows, read at once.
  Stmt d(db_,
         "SELECT d.job_id, d.devices FROM job_devices d JOIN jobs j ON j.id = d.job_id "
         "WHERE j.sweep_id = ?");
  if (!d.ok()) return Error("devices");
  d.Int(1, sweep_id);
  std::map<int64_t, std::string> devices;
  while (d.Step() == SQLITE_ROW) devices[d.ColInt(0)] = d.ColText(1);
  for (JobResult& r : *jobs) {
    if (const auto it = devices.find(r.job_id); it != devices.end()) r.devices = it->second;
  }
  return Status::Ok();
}

StatusOr<std::optional<int64_t>> ResultsReader::IndexAt(int64_t sweep_id, int64_t k) {
  Stmt s(db_, "SELECT idx FROM jobs WHERE sweep_id = ? ORDER BY idx LIMIT 1 OFFSET ?");
  if (!s.ok()) return Error("index at");
  s.Int(1, sweep_id);
  s.Int(2, k);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return std::optional<int64_t>();
  if (rc != SQLITE_ROW) return Error("index at");
  return std::optional<int64_t>(s.ColInt(0));
}

StatusOr<int64_t> ResultsReader::LastIndex(int64_t sweep_id) {
  Stmt s(db_, "SELECT COALESCE(MAX(idx), -1) FROM jobs WHERE sweep_id = ?");
  if (!s.ok()) return Error("last index");
  s.Int(1, sweep_id);
  if (s.Step() != SQLITE_ROW) return Error("last index");
  return s.ColInt(0);
}

Status ResultsReader::FillScores(int64_t sweep_id, const std::optional<Objective>& ranked_by,
                                 std::vector<JobResult>* jobs, JobIndices indices) {
  // A sweep ranked by reward over 100 episodes or by eval has its scores in hand.
  std::vector<Objective> objectives;
  if (ranked_by) {
    objectives = {*ranked_by};
  } else {
    auto stored = Objectives(sweep_id);
    if (!stored.ok()) return stored.status();
    objectives = *std::move(stored);
  }
  if (!std::all_of(objectives.begin(), objectives.end(), InHand)) {
    return ReadScores(sweep_id, jobs, ranked_by, indices);
  }
  for (JobResult& j : *jobs) {
    for (const Objective& o : objectives) {
      j.scores.push_back(o.kind == Objective::Kind::kEval ? j.last_eval : j.final_moving_average);
    }
  }
  return Status::Ok();
}

StatusOr<std::vector<EpisodeResult>> ResultsReader::Episodes(int64_t job_id) {
  return EpisodesPage(job_id, 0, INT64_MAX);
}

StatusOr<std::vector<EpisodeResult>> ResultsReader::EpisodesPage(int64_t job_id, int64_t from,
                                                                 int64_t limit) {
  std::vector<EpisodeResult> out;
  if (layout_ == EpisodeLayout::kBlocks) {
    MCSWEEP_RETURN_IF_ERROR(PageOfBlocks(job_id, from, limit, &out));
  } else {
    MCSWEEP_RETURN_IF_ERROR(PageOfRows(job_id, from, limit, &out));
  }
  if (out.empty()) {
    Stmt exists(db_, "SELECT 1 FROM jobs WHERE id = ?");
    exists.Int(1, job_id);
    if (exists.Step() != SQLITE_ROW) return Status::NotFound("no job " + std::to_string(job_id));
  }
  return out;
}

namespace {

// The block at the statement's columns [first, first + 9): first_episode, episodes, then the
// fields in the table's order.
EpisodeBlockView BlockAt(Stmt& s, int first) {
  const auto text = [&s](int i) {
    const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(s.get(), i));
    return std::string_view(t == nullptr ? "" : t,
                            static_cast<size_t>(sqlite3_column_bytes(s.get(), i)));
  };
  const auto nullable = [&](int i) -> std::optional<std::string_view> {
    if (sqlite3_column_type(s.get(), i) == SQLITE_NULL) return std::nullopt;
    return text(i);
  };
  EpisodeBlockView b;
  b.first_episode = s.ColInt(first);
  b.episodes = s.ColInt(first + 1);
  b.total_reward = text(first + 2);
  b.steps = text(first + 3);
  b.reached_goal = text(first + 4);
  b.epsilon = nullable(first + 5);
  b.seconds = text(first + 6);
  b.eval_reward = nullable(first + 7);
  b.metrics = nullable(first + 8);
  return b;
}

constexpr const char* kBlockColumns =
    "b.first_episode, b.episodes, b.total_reward, b.steps, b.reached_goal, b.epsilon, "
    "b.seconds, b.eval_reward, b.metrics";

// The blocks b of job ?1 from the one holding episode ?2 (the last to start at or before it) on,
// in order: a seek.
constexpr const char* kBlocksFromEpisode =
    " FROM episode_blocks b WHERE b.job_id = ?1 AND b.first_episode >= COALESCE((SELECT "
    "MAX(first_episode) FROM episode_blocks WHERE job_id = ?1 AND first_episode <= ?2), 0) "
    "ORDER BY b.first_episode";

}  // namespace

Status ResultsReader::PageOfBlocks(int64_t job_id, int64_t from, int64_t limit,
                                   std::vector<EpisodeResult>* out) {
  Stmt s(db_, std::string("SELECT ") + kBlockColumns + kBlocksFromEpisode);
  if (!s.ok()) return Error("episodes");
  s.Int(1, job_id);
  s.Int(2, from);
  std::vector<EpisodeResult> block;
  while (static_cast<int64_t>(out->size()) < limit && s.Step() == SQLITE_ROW) {
    block.clear();
    if (const Status d = DecodeEpisodeBlock(BlockAt(s, 0), &block); !d.ok()) {
      return Status::IoError(fmt::format("job {}: {}", job_id, d.message()));
    }
    for (EpisodeResult& r : block) {
      if (r.episode < from) continue;
      if (static_cast<int64_t>(out->size()) == limit) break;
      out->push_back(std::move(r));
    }
  }
  return s.failed() ? Error("episodes") : Status::Ok();
}

Status ResultsReader::PageOfRows(int64_t job_id, int64_t from, int64_t limit,
                                 std::vector<EpisodeResult>* out) {
  Stmt s(db_,
         "SELECT episode, total_reward, steps, reached_goal, epsilon, seconds, eval_reward "
         "FROM episodes WHERE job_id = ? AND episode >= ? ORDER BY episode LIMIT ?");
  if (!s.ok()) return Error("episodes");
  s.Int(1, job_id);
  s.Int(2, from);
  s.Int(3, limit);
  while (s.Step() == SQLITE_ROW) {
    EpisodeResult r;
    r.episode = s.ColInt(0);
    r.total_reward = s.ColReal(1);
    r.steps = s.ColInt(2);
    r.reached_goal = s.ColInt(3) != 0;
    r.epsilon = s.ColReal(4);
    r.seconds = s.ColReal(5);
    r.eval_reward = s.ColReal(6);
    out->push_back(r);
  }
  if (s.failed()) return Error("episodes");
  if (!out->empty() && HasTable("episode_metrics")) {
    MCSWEEP_RETURN_IF_ERROR(ReadMetrics(job_id, out));
  }
  return Status::Ok();
}

Status ResultsReader::ReadFinalMetrics(std::vector<JobResult>* jobs) {
  // (Blocks: those that may hold one of the last 100, a range of the primary key.)
  Stmt s(db_, layout_ == EpisodeLayout::kRows
                  ? std::string("SELECT name, AVG(value) FROM episode_metrics WHERE job_id = ?1 "
                                "AND episode >= ?2 GROUP BY name ORDER BY name")
                  : fmt::format("SELECT m.key, AVG(v.value) FROM episode_blocks b, "
                                "json_each(b.metrics) m, json_each(m.value) v WHERE b.job_id = "
                                "?1 AND b.first_episode > ?2 - {} AND b.first_episode + v.key >= "
                                "?2 AND v.type <> 'null' GROUP BY m.key ORDER BY m.key",
                                kMaxBlockEpisodes));
  if (!s.ok()) return Error("final metrics");
  for (JobResult& j : *jobs) {
    if (j.episodes == 0) continue;
    s.Reset();
    s.Int(1, j.job_id);
    s.Int(2, j.episodes - std::min<int64_t>(j.episodes, 100));
    while (s.Step() == SQLITE_ROW) j.final_metrics.emplace_back(s.ColText(0), s.ColReal(1));
    if (s.failed()) return Error("final metrics");
  }
  return Status::Ok();
}

Status ResultsReader::ReadMetrics(int64_t job_id, std::vector<EpisodeResult>* episodes) {
  Stmt s(db_,
         "SELECT episode, name, value FROM episode_metrics WHERE job_id = ? AND episode >= ? "
         "AND episode <= ? ORDER BY episode, name");
  if (!s.ok()) return Error("episode metrics");
  s.Int(1, job_id);
  s.Int(2, episodes->front().episode);
  s.Int(3, episodes->back().episode);
  size_t at = 0;  // the page's episodes are in order, and so are the rows
  while (s.Step() == SQLITE_ROW) {
    const int64_t episode = s.ColInt(0);
    while (at < episodes->size() && (*episodes)[at].episode < episode) ++at;
    if (at == episodes->size()) break;
    if ((*episodes)[at].episode == episode) {
      (*episodes)[at].metrics.emplace_back(s.ColText(1), s.ColReal(2));
    }
  }
  return s.failed() ? Error("episode metrics") : Status::Ok();
}

namespace {

// Sums episodes into buckets of `width` as they pass, in (job, episode) order, each job's
// contiguous (a GROUP BY would sort a million rows first).
class CurveSums {
 public:
  CurveSums(int64_t width, std::vector<CurveBucket>* out) : width_(width), out_(out) {}
  void Add(int64_t job, int64_t episode, double reward, double steps, double eval) {
    const int64_t bucket = episode / width_;
    if (out_->empty() || out_->back().job_id != job || out_->back().bucket != bucket) {
      Close();
      out_->push_back(CurveBucket{job, bucket, 0, 0, 0, 0});
      reward_ = steps_ = eval_ = 0;
      evals_ = 0;
    }
    ++out_->back().count;
    reward_ += reward;
    steps_ += steps;
    if (!std::isnan(eval)) {
      eval_ += eval;
      ++evals_;
    }
  }
  // Episode rows: (job_id, episode, total_reward, steps, eval_reward).
  // (A step that fails ends both: the caller asks s.failed().)
  void AddRows(Stmt& s) {
    while (s.Step() == SQLITE_ROW) {
      Add(s.ColInt(0), s.ColInt(1), s.ColReal(2), static_cast<double>(s.ColInt(3)), s.ColReal(4));
    }
  }
  // Blocks: job_id, then the block's columns; the episodes from `from` on.
  Status AddBlocks(Stmt& s, int64_t from = 0) {
    std::vector<EpisodeResult> rows;
    while (s.Step() == SQLITE_ROW) {
      rows.clear();
      const int64_t job = s.ColInt(0);
      if (const Status d = DecodeEpisodeBlock(BlockAt(s, 1), &rows); !d.ok()) {
        return Status::IoError(fmt::format("job {}: {}", job, d.message()));
      }
      for (const EpisodeResult& r : rows) {
        if (r.episode < from) continue;
        Add(job, r.episode, r.total_reward, static_cast<double>(r.steps), r.eval_reward);
      }
    }
    return Status::Ok();
  }
  void Close() {
    if (out_->empty() || out_->back().count == 0) return;
    CurveBucket& b = out_->back();
    b.reward = reward_ / static_cast<double>(b.count);
    b.steps = steps_ / static_cast<double>(b.count);
    b.eval = evals_ > 0 ? eval_ / static_cast<double>(evals_) : std::nan("");
  }

 private:
  int64_t width_;
  std::vector<CurveBucket>* out_;
  double reward_ = 0, steps_ = 0, eval_ = 0;
  int64_t evals_ = 0;
};

}  // namespace

StatusOr<std::vector<CurveBucket>> ResultsReader::Curves(
    int64_t sweep_id, int64_t width, const std::vector<std::pair<int64_t, int64_t>>& from) {
  MCSWEEP_RETURN_IF_ERROR(CheckSweep(sweep_id));
  std::vector<CurveBucket> out;
  CurveSums sums(width, &out);
  const bool blocks = layout_ == EpisodeLayout::kBlocks;
  if (from.empty()) {
    Stmt s(db_, blocks ? std::string("SELECT b.job_id, ") + kBlockColumns +
                             " FROM jobs j JOIN episode_blocks b ON b.job_id = j.id WHERE "
                             "j.sweep_id = ? ORDER BY j.idx, b.first_episode"
                       : std::string("SELECT e.job_id, e.episode, e.total_reward, e.steps, "
                                     "e.eval_reward FROM jobs j JOIN episodes e ON e.job_id = "
                                     "j.id WHERE j.sweep_id = ? ORDER BY j.idx, e.episode"));
    if (!s.ok()) return Error("curves");
    s.Int(1, sweep_id);
    if (blocks) {
      MCSWEEP_RETURN_IF_ERROR(sums.AddBlocks(s));
    } else {
      sums.AddRows(s);
    }
    if (s.failed()) return Error("curves");
    sums.Close();
    return out;
  }
  Stmt owner(db_, "SELECT 1 FROM jobs WHERE id = ? AND sweep_id = ?");
  Stmt s(db_, blocks ? std::string("SELECT b.job_id, ") + kBlockColumns + kBlocksFromEpisode
                     : std::string("SELECT job_id, episode, total_reward, steps, eval_reward "
                                   "FROM episodes WHERE job_id = ?1 AND episode >= ?2 ORDER BY "
                                   "episode"));
  if (!owner.ok() || !s.ok()) return Error("curves");
  for (const auto& [job, bucket] : from) {
    owner.Reset();
    owner.Int(1, job);
    owner.Int(2, sweep_id);
    if (owner.Step() != SQLITE_ROW) {
      return Status::NotFound("no job " + std::to_string(job) + " in sweep " +
                              std::to_string(sweep_id));
    }
    const int64_t first = bucket > INT64_MAX / width ? INT64_MAX : bucket * width;
    s.Reset();
    s.Int(1, job);
    s.Int(2, first);
    if (blocks) {
      MCSWEEP_RETURN_IF_ERROR(sums.AddBlocks(s, first));
    } else {
      sums.AddRows(s);
    }
    if (s.failed()) return Error("curves");
  }
  sums.Close();
  return out;
}

bool ResultsReader::IsProgramSweep(int64_t sweep_id) {
  Stmt s(db_, "SELECT algorithm FROM sweeps WHERE id = ?");
  if (!s.ok()) return true;  // cannot tell: read the metrics
  s.Int(1, sweep_id);
  return s.Step() != SQLITE_ROW || s.ColText(0) == kProgramAlgorithm;
}

Status ResultsReader::CheckSweep(int64_t sweep_id) {
  Stmt s(db_, "SELECT 1 FROM sweeps WHERE id = ?");
  if (!s.ok()) return Error("find sweep");
  s.Int(1, sweep_id);
  const int rc = s.Step();
  if (rc == SQLITE_ROW) return Status::Ok();
  if (rc == SQLITE_DONE) return Status::NotFound("no sweep " + std::to_string(sweep_id));
  return Error("find sweep");
}

StatusOr<std::vector<SweepJob>> ResultsReader::SweepJobs(int64_t sweep_id) {
  Stmt s(db_, "SELECT id, idx, params, status, episodes FROM jobs WHERE sweep_id = ? ORDER BY idx");
  if (!s.ok()) return Error("sweep jobs");
  s.Int(1, sweep_id);
  std::vector<SweepJob> out;
  while (s.Step() == SQLITE_ROW) {
    out.push_back({s.ColInt(0), s.ColInt(1), s.ColText(2), s.ColJobStatus(3), s.ColInt(4)});
  }
  return out;
}

StatusOr<std::vector<SweepJob>> ResultsReader::SweepJobsOf(const std::vector<int64_t>& ids) {
  const ReadTransaction snapshot(db_);
  Stmt s(db_, "SELECT id, idx, params, status, episodes FROM jobs WHERE id = ?");
  if (!s.ok()) return Error("sweep jobs");
  std::vector<SweepJob> out;
  out.reserve(ids.size());
  for (const int64_t id : ids) {
    s.Reset();
    s.Int(1, id);
    if (s.Step() == SQLITE_ROW) {
      out.push_back({s.ColInt(0), s.ColInt(1), s.ColText(2), s.ColJobStatus(3), s.ColInt(4)});
    }
  }
  return out;
}

StatusOr<StoredSweep> ResultsReader::GetSweep(int64_t sweep_id) {
  Stmt s(db_,
         "SELECT name, spec, episodes_per_job, status, algorithm, created_at FROM sweeps WHERE "
         "id = ?");
  if (!s.ok()) return Error("get sweep");
  s.Int(1, sweep_id);
  if (s.Step() != SQLITE_ROW) return Status::NotFound("no sweep " + std::to_string(sweep_id));
  return StoredSweep{s.ColText(0),        s.ColText(1), s.ColInt(2),
                     s.ColSweepStatus(3), s.ColText(4), s.ColReal(5)};
}

StatusOr<std::optional<std::string>> ResultsReader::SearchEnd(int64_t sweep_id) {
  if (!HasTable("search_ends")) return std::optional<std::string>();
  Stmt s(db_, "SELECT reason FROM search_ends WHERE sweep_id = ?");
  if (!s.ok()) return Error("search end");
  s.Int(1, sweep_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return std::optional<std::string>();
  if (rc != SQLITE_ROW) return Error("search end");
  return std::optional<std::string>(s.ColText(0));
}

StatusOr<std::optional<double>> ResultsReader::Mean(Stmt& s, const char* what) {
  if (s.Step() != SQLITE_ROW) return Error(what);
  const double v = s.ColReal(0);  // AVG over no row is NULL, read as NaN
  return std::isnan(v) ? std::nullopt : std::optional<double>(v);
}

StatusOr<std::optional<double>> ResultsReader::ObjectiveValue(int64_t job_id, int64_t end,
                                                              const Objective& objective,
                                                              int64_t window) {
  const std::string sql =
      With({MetricsShim()}) + "SELECT " + ObjectiveValueSql("?1", "?2", "?3", "?4", "?5", layout_);
  Stmt s(db_, sql.c_str());
  if (!s.ok()) return Error("objective value");
  s.Int(1, job_id);
  s.Int(2, end);
  s.Text(3, std::string(KindName(objective.kind)));
  s.Text(4, objective.metric);
  s.Int(5, window);
  return Mean(s, "objective value");
}

std::string ResultsReader::MetricsShim() {
  // A file from before programs' metrics has none: an empty table of that name in its place.
  if (layout_ == EpisodeLayout::kBlocks || HasTable("episode_metrics")) return "";
  return "episode_metrics(job_id, episode, name, value) AS (SELECT 0, 0, '', 0.0 WHERE 0)";
}

std::string ResultsReader::ObjectivesOf(const std::string& sweep) {
  // A sweep stored before objectives were: the one its views ranked by then.
  const std::string legacy = "SELECT 0 AS position, " + LegacyObjectiveKindSql(sweep, layout_) +
                             " AS kind, NULL AS metric, 'max' AS mode, 100 AS last_episodes, "
                             "'mean' AS over_seeds";
  if (!HasTable("objectives")) return legacy;
  return "SELECT position, kind, metric, mode, last_episodes, over_seeds FROM objectives WHERE "
         "sweep_id = " +
         sweep + " UNION ALL " + legacy + " WHERE NOT EXISTS (SELECT 1 FROM objectives WHERE " +
         "sweep_id = " + sweep + ")";
}

StatusOr<std::vector<Objective>> ResultsReader::Objectives(int64_t sweep_id) {
  MCSWEEP_RETURN_IF_ERROR(CheckSweep(sweep_id));
  const std::string sql = ObjectivesOf("?1") + " ORDER BY position";
  Stmt s(db_, sql.c_str());
  if (!s.ok()) return Error("objectives");
  s.Int(1, sweep_id);
  std::vector<Objective> out;
  while (s.Step() == SQLITE_ROW) {
    Objective o;
    const std::optional<Objective::Kind> kind = KindFromName(s.ColText(1));
    std::optional<Objective> with = WithOverSeeds(o, s.ColText(5));
    if (!kind || !with || s.ColInt(4) < 1) {
      return Status::InvalidArgument(path_ + ": sweep " + std::to_string(sweep_id) +
                                     " has an objective this mcsweep does not know");
    }
    o = *with;
    o.kind = *kind;
    o.metric = s.ColText(2);
    o.minimize = s.ColText(3) == "min";
    o.window = s.ColInt(4);
    out.push_back(std::move(o));
  }
  return out;
}

Status ResultsReader::ReadScores(int64_t sweep_id, std::vector<JobResult>* jobs,
                                 const std::optional<Objective>& ranked_by, JobIndices indices) {
  // Each job's value of each objective from all its stored episodes: the job_scores view's
  // formula, for this sweep's jobs alone.
  const std::string objectives =
      ranked_by ? "SELECT 0 AS position, ?2 AS kind, ?3 AS metric, ?4 AS last_episodes"
                : ObjectivesOf("?1");
  const std::string sql =
      With({MetricsShim(), "o AS (" + objectives + ")",
            "j AS (SELECT id, " + StoredEndSql("jobs.id", layout_) +
                " AS stored_end FROM jobs WHERE sweep_id = ?1 AND idx >= ?5 AND idx < ?6)"}) +
      "SELECT j.id, o.position, " +
      ObjectiveValueSql("j.id", "j.stored_end", "o.kind", "o.metric", "o.last_episodes", layout_) +
      " FROM j CROSS JOIN o ORDER BY j.id, o.position";
  Stmt s(db_, sql.c_str());
  if (!s.ok()) return Error("scores");
  s.Int(1, sweep_id);
  if (ranked_by) {
    s.Text(2, std::string(KindName(ranked_by->kind)));
    s.Text(3, ranked_by->metric);
    s.Int(4, ranked_by->window);
  }
  s.Int(5, indices.from);
  s.Int(6, indices.to);
  std::map<int64_t, JobResult*> by_id;
  for (JobResult& j : *jobs) by_id[j.job_id] = &j;
  while (s.Step() == SQLITE_ROW) {
    const auto it = by_id.find(s.ColInt(0));
    if (it != by_id.end()) it->second->scores.push_back(s.ColReal(2));
  }
  return s.failed() ? Error("scores") : Status::Ok();
}

bool ResultsReader::HasTable(const char* name) {
  Stmt s(db_, "SELECT 1 FROM sqlite_master WHERE type IN ('table', 'view') AND name = ?");
  if (!s.ok()) return false;
  s.Text(1, name);
  return s.Step() == SQLITE_ROW;
}

StatusOr<std::vector<double>> ResultsReader::FinalScores(int64_t job_id,
                                                         const std::vector<Objective>& objectives) {
  if (std::all_of(objectives.begin(), objectives.end(), InHand)) {
    // Results()' own two figures for one job: the same rows, the same sums.
    const JobResultsSql r = JobResultsOf("?1", layout_);
    Stmt s(*statements_, "SELECT " + r.last100_mean + ", " + r.last_eval);
    if (!s.ok()) return Error("final scores");
    s.Int(1, job_id);
    if (s.Step() != SQLITE_ROW) return Error("final scores");
    std::vector<double> out;
    for (const Objective& o : objectives) {
      out.push_back(o.kind == Objective::Kind::kEval ? s.ColReal(1) : s.ColReal(0));
    }
    return out;
  }
  auto sweep = SweepOfJob(job_id);
  if (!sweep.ok()) return sweep.status();
  std::vector<JobResult> one(1);
  one[0].job_id = job_id;
  MCSWEEP_RETURN_IF_ERROR(ReadScores(*sweep, &one));
  return one[0].scores;
}

StatusOr<int64_t> ResultsReader::SweepOfJob(int64_t job_id) {
  Stmt s(db_, "SELECT sweep_id FROM jobs WHERE id = ?");
  if (!s.ok()) return Error("find job");
  s.Int(1, job_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return Status::NotFound("no job " + std::to_string(job_id));
  if (rc != SQLITE_ROW) return Error("find job");
  return s.ColInt(0);
}

StatusOr<std::optional<StoredModel>> ResultsReader::Model(int64_t job_id) {
  if (!HasTable("models")) return std::optional<StoredModel>();
  Stmt s(db_, "SELECT episodes, data FROM models WHERE job_id = ?");
  if (!s.ok()) return Error("read model");
  s.Int(1, job_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return std::optional<StoredModel>();
  if (rc != SQLITE_ROW) return Error("read model");
  return std::optional<StoredModel>(StoredModel{job_id, s.ColInt(0), s.ColBlob(1)});
}

StatusOr<std::vector<std::pair<int64_t, int64_t>>> ResultsReader::ModelSizes(int64_t sweep_id) {
  std::vector<std::pair<int64_t, int64_t>> sizes;
  if (!HasTable("models")) return sizes;
  Stmt s(db_,
         "SELECT m.job_id, length(m.data) FROM models m JOIN jobs j ON j.id = m.job_id "
         "WHERE j.sweep_id = ? ORDER BY m.job_id");
  if (!s.ok()) return Error("list models");
  s.Int(1, sweep_id);
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) sizes.emplace_back(s.ColInt(0), s.ColInt(1));
  if (rc != SQLITE_DONE) return Error("list models");
  return sizes;
}

StatusOr<std::vector<StoredEvaluation>> ResultsReader::Evaluations(int64_t job_id) {
  std::vector<StoredEvaluation> out;
  if (!HasTable("evaluations")) return out;
  Stmt rows(db_,
            "SELECT id, model_episodes, first_seed, last_seed, episodes, max_steps FROM "
            "evaluations WHERE job_id = ? ORDER BY id");
  Stmt episodes(db_,
                "SELECT seed, episode, total_reward, steps, reached_goal FROM evaluation_episodes "
                "WHERE evaluation_id = ? ORDER BY seed, episode");
  if (!rows.ok() || !episodes.ok()) return Error("read evaluations");
  rows.Int(1, job_id);
  while (rows.Step() == SQLITE_ROW) {
    StoredEvaluation e;
    e.job_id = job_id;
    e.model_episodes = rows.ColInt(1);
    e.first_seed = static_cast<uint64_t>(rows.ColInt(2));
    e.last_seed = static_cast<uint64_t>(rows.ColInt(3));
    e.episodes = rows.ColInt(4);
    e.max_steps = rows.ColInt(5);
    episodes.Reset();
    episodes.Int(1, rows.ColInt(0));
    while (episodes.Step() == SQLITE_ROW) {
      e.rows.push_back({static_cast<uint64_t>(episodes.ColInt(0)), episodes.ColInt(1),
                        episodes.ColReal(2), episodes.ColInt(3), episodes.ColInt(4) != 0});
    }
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace mcsweep
