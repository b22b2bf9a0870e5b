// ResultsReader: the read side of the results database (common/database/database_file.h), what
// every query asks of it: sweeps' counts, each job's results, episodes page by page, curves in
// buckets. The query commands, the report and the dashboard read through it alone; the
// coordinator's store (coordinator/store.h) is one with writes added. Any number of readers may
// read while the coordinator writes (SQLite in WAL mode). SQLite's errors become Status values
// here. A reader is used by one thread at a time.
#ifndef MCSWEEP_COMMON_DATABASE_RESULTS_READER_H_
#define MCSWEEP_COMMON_DATABASE_RESULTS_READER_H_

#include <climits>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/database/objective_sql.h"
#include "common/eta.h"
#include "common/job_status.h"
#include "common/records.h"
#include "common/status.h"

struct sqlite3;

namespace mcsweep {
class Stmt;
class StatementCache;
}  // namespace mcsweep

namespace mcsweep {

// A job as its sweep's scheduler and search see it.
struct SweepJob {
  int64_t id = 0;
  int64_t index = 0;
  std::string params_json;
  JobStatus status = JobStatus::kQueued;
  int64_t episodes = 0;
};

// A stored sweep's file, as submitted.
struct StoredSweep {
  std::string name;
  std::string spec_text;
  int64_t episodes_per_job = 0;
  SweepStatus status = SweepStatus::kActive;
  std::string algorithm;  // its trainer's name, or "program"
  double created_at = 0;  // seconds since the epoch
};

// A job's episodes averaged over fixed-width buckets of episodes: bucket k holds episodes
// [k * width, (k + 1) * width). What a chart of a given pixel width needs, read in one query.
struct CurveBucket {
  int64_t job_id = 0;
  int64_t bucket = 0;
  int64_t count = 0;  // episodes stored in it (the last one may still be filling)
  double reward = 0;  // mean total reward
  double steps = 0;   // mean steps
  double eval = 0;    // mean of its greedy evaluations; NaN without one
};

// A job's trained agent as the sweep kept it (worker/model.h's bytes).
struct StoredModel {
  int64_t job_id = 0;
  int64_t episodes = 0;  // the training episodes it follows
  std::string data;
};

// One `mcsweep evaluate` of a job's model, with every episode it drove.
struct StoredEvaluation {
  int64_t job_id = 0;
  int64_t model_episodes = 0;  // the training episodes of the model evaluated
  uint64_t first_seed = 0, last_seed = 0;
  int64_t episodes = 0;  // per seed
  int64_t max_steps = 0;
  std::vector<EvaluationEpisode> rows;  // by seed, then episode
};

// Expansion positions [from, to) of a sweep's jobs: a page of its results.
struct JobIndices {
  int64_t from = 0;
  int64_t to = INT64_MAX;
};

class ResultsReader {
 public:
  // Opens the database at `path` read-only: InvalidArgument naming it when it is not ours, is
  // empty or was written by a newer mcsweep; IoError when it cannot be read.
  static StatusOr<std::unique_ptr<ResultsReader>> Open(const std::string& path);
  virtual ~ResultsReader();
  ResultsReader(const ResultsReader&) = delete;
  ResultsReader& operator=(const ResultsReader&) = delete;

  // Per-sweep job counts; `sweep_id` 0 for all sweeps. NotFound for an unknown id.
  StatusOr<std::vector<SweepCounts>> Counts(int64_t sweep_id);
  // One row per job of the sweep, in expansion order, keeping only the jobs whose parameters
  // match every (key, value) of `where` (values that read as numbers compare as numbers). The
  // keys and values go to SQLite as bound parameters.
  // Each job's scores are its values of the sweep's objectives, or of `ranked_by` alone.
  // `indices`: only the jobs of those expansion positions (a page of a large sweep).
  StatusOr<std::vector<JobResult>> Results(
      int64_t sweep_id, const std::vector<std::pair<std::string, std::string>>& where = {},
      const std::optional<Objective>& ranked_by = std::nullopt, JobIndices indices = {});
  // The sweep's last expansion position (-1 when it has no job).
  StatusOr<int64_t> LastIndex(int64_t sweep_id);
  // Every job of the sweep, in expansion order.
  StatusOr<std::vector<SweepJob>> SweepJobs(int64_t sweep_id);
  // The expansion position (jobs.idx) of the sweep's `k`th job in expansion order (0-based);
  // nullopt past its last.
  StatusOr<std::optional<int64_t>> IndexAt(int64_t sweep_id, int64_t k);
  // The jobs of `ids`, in that order (those not stored left out).
  StatusOr<std::vector<SweepJob>> SweepJobsOf(const std::vector<int64_t>& ids);
  // The cost of each unfinished job of the sweep for its ETA (common/eta.h), as a file shows it:
  // its episodes, and its steps per episode lately (the mean of its last 10).
  StatusOr<std::vector<JobSteps>> UnfinishedJobSteps(int64_t sweep_id);
  // The sweep's file; NotFound for an unknown id.
  StatusOr<StoredSweep> GetSweep(int64_t sweep_id);
  // OK when the sweep exists; NotFound ("no sweep N") otherwise.
  Status CheckSweep(int64_t sweep_id);

  // Every episode of a job, in order.
  StatusOr<std::vector<EpisodeResult>> Episodes(int64_t job_id);
  // Up to `limit` episodes of a job from episode `from` on, in order. NotFound for an unknown
  // job.
  StatusOr<std::vector<EpisodeResult>> EpisodesPage(int64_t job_id, int64_t from, int64_t limit);
  // The sweep's episodes in buckets of `width` (>= 1), by job then bucket. With `from` given,
  // only those jobs (each a job of the sweep, or NotFound), from their bucket `from[job]` on:
  // what a chart that has the earlier buckets still lacks. NotFound for an unknown sweep.
  StatusOr<std::vector<CurveBucket>> Curves(int64_t sweep_id, int64_t width,
                                            const std::vector<std::pair<int64_t, int64_t>>& from);
  // The sweep's objectives, in order (at least one): as its file declared them, or for a sweep
  // stored before they were, the one its views ranked by then. NotFound for an unknown sweep.
  StatusOr<std::vector<Objective>> Objectives(int64_t sweep_id);
  // The job's value of `objective` from its episodes before `end`, over `window` of them (the
  // one formula, objective_sql.h); nullopt when it has none. What a scheduler ranks at a rung
  // and PBT at a generation.
  StatusOr<std::optional<double>> ObjectiveValue(int64_t job_id, int64_t end,
                                                 const Objective& objective, int64_t window);
  // The job's value of each of its sweep's objectives (`objectives`, as stored) from all its
  // episodes, as Results() gives them (NaN where it has none): one query where they are reward
  // over 100 episodes or eval. NotFound for an unknown job.
  StatusOr<std::vector<double>> FinalScores(int64_t job_id,
                                            const std::vector<Objective>& objectives);
  // The sweep of job `job_id`; NotFound ("no job N") for an unknown job.
  StatusOr<int64_t> SweepOfJob(int64_t job_id);
  // Why its budget ended the search (`budget:`); nullopt for a search it did not end (or a file
  // from before budgets).
  StatusOr<std::optional<std::string>> SearchEnd(int64_t sweep_id);
  // The job's stored model; nullopt when it has none (or the file predates models).
  StatusOr<std::optional<StoredModel>> Model(int64_t job_id);
  // The jobs of the sweep with a stored model, and each model's size in bytes, by job id.
  StatusOr<std::vector<std::pair<int64_t, int64_t>>> ModelSizes(int64_t sweep_id);
  // Every lineage step of the sweep, by generation then job; none for a sweep without PBT (or
  // a file that predates it). A page: `limit` steps (-1: all) from the `offset`th.
  StatusOr<std::vector<LineageStep>> Lineage(int64_t sweep_id, int64_t offset = 0,
                                             int64_t limit = -1);
  // The evaluations stored of `job_id` (client/agents/evaluation_store.h), the newest last,
  // with their episodes; none for a file that predates them.
  StatusOr<std::vector<StoredEvaluation>> Evaluations(int64_t job_id);

 protected:
  // Takes `db` (closed with the reader), opened on `path`.
  ResultsReader(sqlite3* db, std::string path, bool scheduler_columns, bool summary_columns = true);
  Status Error(const std::string& what) const;
  // The SELECT columns of Results() for job `j`: its last-100 mean, best reward, seconds and
  // last evaluation.
  std::string ResultColumns() const;
  // Whether the file has table `name` (a version-2 file read as it is has no models).
  bool HasTable(const char* name);
  // Whether the sweep runs a user's program (whose episodes may name metrics); true when the
  // sweep cannot be read.
  bool IsProgramSweep(int64_t sweep_id);
  // Each of `jobs` (of the sweep) gets where it ran, from job_devices.
  Status ReadDevices(int64_t sweep_id, std::vector<JobResult>* jobs);
  // Counts() from the job_counts table (a few rows a sweep), or from every job (a file made
  // before it, opened read-only); appended to `out`.
  Status CountsFromSummary(int64_t sweep_id, std::vector<SweepCounts>* out);
  Status CountsFromJobs(int64_t sweep_id, std::vector<SweepCounts>* out);
  // An SQL query of the objectives (position, kind, metric, mode, last_episodes, over_seeds) of
  // the sweep whose id is the SQL expression `sweep`.
  std::string ObjectivesOf(const std::string& sweep);
  // "episode_metrics(...) AS (...)": a common table expression standing for the table in a file
  // without it (from before programs' metrics); "" in a file with it.
  std::string MetricsShim();
  // Each of `jobs` (of the sweep) gets its scores: those Results() read already where they are
  // the objectives' (reward over 100 episodes, eval), else ReadScores'.
  Status FillScores(int64_t sweep_id, const std::optional<Objective>& ranked_by,
                    std::vector<JobResult>* jobs, JobIndices indices = {});
  // Each of `jobs` (of the sweep, within `indices`) gets its scores, by the objectives' formula.
  Status ReadScores(int64_t sweep_id, std::vector<JobResult>* jobs,
                    const std::optional<Objective>& ranked_by = std::nullopt,
                    JobIndices indices = {});
  // EpisodesPage's episodes appended to `out`, from schema 8's blocks, or from the rows of an
  // older file.
  Status PageOfBlocks(int64_t job_id, int64_t from, int64_t limit, std::vector<EpisodeResult>* out);
  Status PageOfRows(int64_t job_id, int64_t from, int64_t limit, std::vector<EpisodeResult>* out);
  // Fills in the metrics of `episodes` (one job's, in order, at least one) from episode_metrics.
  Status ReadMetrics(int64_t job_id, std::vector<EpisodeResult>* episodes);
  // The AVG a bound statement `s` gives: nullopt over no row; `what` names it in an error.
  StatusOr<std::optional<double>> Mean(Stmt& s, const char* what);
  // Fills in each job's final_metrics: every metric's mean over its last 100 stored episodes.
  Status ReadFinalMetrics(std::vector<JobResult>* jobs);

  sqlite3* db_;
  std::string path_;
  // The jobs table has rung and reason (written by this version, or upgraded; false only for an
  // older database opened read-only).
  bool scheduler_columns_ = true;
  // The jobs table keeps an ended job's results (schema 7; false only for an older database
  // opened read-only, whose results are all computed from the episodes).
  bool summary_columns_ = true;
  // How its episodes are stored (the store sets it again once it has upgraded a file).
  EpisodeLayout layout_ = EpisodeLayout::kBlocks;
  // The statements run for every job (its start and end, its scores), prepared once.
  std::unique_ptr<StatementCache> statements_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_DATABASE_RESULTS_READER_H_
