// What a sweep's results are, as every view reads them: a job's row, a sweep's counts of jobs by
// status, a PBT member's lineage step. Their wire forms are common/wire_records.h's; an episode
// is common/episode.h's. Plain values and pure functions, safe from any thread.
#ifndef MCSWEEP_COMMON_RECORDS_H_
#define MCSWEEP_COMMON_RECORDS_H_

#include <cmath>
#include <cstdint>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/episode.h"
#include "common/job_status.h"
#include "common/objective.h"

namespace mcsweep {

// Text its copies share: a configuration's seeds hold one copy of their parameters between them,
// so a million jobs' results of a thousand configurations hold a thousand (480 MB of strings, and
// most of `results`' time at a million jobs, before). Read as a const std::string.
class SharedText {
 public:
  SharedText() = default;
  SharedText(std::string text)  // NOLINT: converts, as the string it holds
      : text_(std::make_shared<const std::string>(std::move(text))) {}
  SharedText(const char* text) : SharedText(std::string(text)) {}  // NOLINT: converts
  const std::string& str() const { return text_ ? *text_ : Empty(); }
  operator const std::string&() const { return str(); }  // NOLINT: reads as its string
  operator std::string_view() const { return str(); }    // NOLINT: reads as its string
  bool empty() const { return str().empty(); }
  size_t size() const { return str().size(); }
  const char* c_str() const { return str().c_str(); }
  const char* data() const { return str().data(); }
  size_t find(std::string_view what, size_t from = 0) const { return str().find(what, from); }
  // Whether the two share one copy (then they are equal without comparing).
  bool SameCopy(const SharedText& o) const { return text_ != nullptr && text_ == o.text_; }

  friend bool operator==(const SharedText& a, const SharedText& b) {
    return a.SameCopy(b) || a.str() == b.str();
  }
  friend bool operator==(const SharedText& a, std::string_view b) { return a.str() == b; }
  friend bool operator==(const SharedText& a, const std::string& b) { return a.str() == b; }
  friend bool operator==(const SharedText& a, const char* b) { return a.str() == b; }
  friend bool operator<(const SharedText& a, const SharedText& b) { return a.str() < b.str(); }
  friend std::ostream& operator<<(std::ostream& out, const SharedText& t) { return out << t.str(); }

 private:
  static const std::string& Empty() {
    static const std::string empty;
    return empty;
  }
  std::shared_ptr<const std::string> text_;
};

// One step of a member of a population-based training sweep (the pbt_lineage table): from
// `episode` on (its generation x the interval), job `job_id` trains with `params_json`, from the
// state job `parent_job_id` had there (itself when it kept its own; 0 at generation 0). `score`
// is its member's at the decision (the mean over its seeds; NaN at generation 0 and for a
// member left out of the ranking).
struct LineageStep {
  int64_t sweep_id = 0;
  int64_t job_id = 0;
  int64_t generation = 0;
  int64_t episode = 0;
  int64_t member = 0;
  int64_t parent_job_id = 0;
  int64_t parent_member = -1;
  std::string params_json;
  double score = 0;

  bool exploited() const { return parent_job_id != 0 && parent_job_id != job_id; }
};

// One job of a sweep as `results` shows it.
struct JobResult {
  int64_t job_id = 0;
  int64_t index = -1;  // its expansion position (jobs.idx); -1 where not read (from a coordinator)
  SharedText params_json;  // shared with the other seeds of its configuration where read so
  uint64_t seed = 0;
  JobStatus status = JobStatus::kQueued;
  int64_t episodes = 0;
  double final_moving_average = 0;  // mean of the last 100 episodes; NaN without episodes
  double best_reward = 0;           // NaN without episodes
  double last_eval = NAN;           // the last greedy evaluation stored; NaN without one
  double seconds = 0;
  int64_t attempts = 0;
  std::string worker;
  // Where it ran (or runs), when its worker pinned it or gave it GPUs: "cores 0,1, GPU 2"; "".
  std::string devices;
  std::string error;  // failed: why; stopped: the scheduler's reason
  // A user's program's metrics: the mean of each over the job's last 100 episodes, by name.
  std::vector<std::pair<std::string, double>> final_metrics;
  // Its value of each of its sweep's objectives, in their order (common/score.h reads them):
  // what the one formula (common/database/objective_sql.h) computes from its episodes; NaN where
  // it has none.
  std::vector<double> scores;
};

// The parameters of the result that follows `before`: a configuration's seeds come in a row, so
// the last one's copy when `text` is the same, else a copy of its own.
inline SharedText ParamsAfter(const std::vector<JobResult>& before, std::string_view text) {
  if (!before.empty() && before.back().params_json == text) return before.back().params_json;
  return SharedText(std::string(text));
}

// A sweep's jobs by state and its episodes, as `status` shows them.
struct SweepCounts {
  int64_t sweep_id = 0;
  std::string name;
  std::string algorithm;
  double created_at = 0;
  int64_t queued = 0, running = 0, done = 0, failed = 0, cancelled = 0;
  int64_t paused = 0, stopped = 0;
  int64_t to_propose = 0;  // a search's jobs not created yet (TPE: its later batches)
  int64_t episodes_stored = 0;
  // The planned episodes: a stopped or failed job counts what it ran (its run is over); a
  // cancelled job, and a cancelled sweep's jobs still to come, count whole.
  int64_t episodes_total = 0;
  int64_t failed_unrun = 0;  // the planned episodes its failed jobs did not run
  int64_t interrupted = 0;   // queued jobs with episodes stored: interrupted part-way, to resume
  // From a coordinator: seconds until it ends, estimated from environment steps (common/eta.h);
  // -1 when it cannot be estimated yet (or from a database file).
  double eta_seconds = -1;
  // A sweep of a user's program (from a coordinator): the program, whether its queued jobs wait
  // for a worker that declared it, and its jobs started again from episode 0 with episodes stored.
  std::string program;
  bool waiting_for_program = false;
  int64_t replayed = 0;
  std::string search_end;  // why its budget ended its search (`budget:`); "" when it did not
  // From a coordinator: its queued jobs that ask more than any live worker offers, in words.
  std::string waiting_for;

  // The jobs in `status`.
  int64_t Of(JobStatus status) const;
};

// A population-based training lineage by member, as its views show it (a member's seeds share
// its parameters, parent and score at each generation): the first step stored of each
// (generation, member), by generation then member.
std::vector<const LineageStep*> MemberSteps(const std::vector<LineageStep>& steps);
// The parameters whose values differ between `jobs` (the swept ones), in first-seen order.
// Every parameter any of `jobs` has, in name order (a conditional one that some lack too).
std::vector<std::string> ParameterNames(const std::vector<JobResult>& jobs);
std::vector<std::string> SweptParameters(const std::vector<JobResult>& jobs);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_RECORDS_H_
