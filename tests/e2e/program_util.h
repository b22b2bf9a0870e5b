// What the end-to-end tests of users' programs share: the test programs' commands as a worker's
// operator declares them, and a sweep's jobs and episodes as the database holds them.
#ifndef MCSWEEP_TESTS_E2E_PROGRAM_UTIL_H_
#define MCSWEEP_TESTS_E2E_PROGRAM_UTIL_H_

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <map>
#include <string>
#include <vector>

#include "common/database/results_reader.h"
#include "common/job_status.h"

namespace mcsweep::test::programs {

// The toy trainer (tests/worker/toy_program.py) under Debian's Python, with the helper on its
// path.
inline std::string ToyCommand() {
  return std::string("toy=MCSWEEP_PYTHON=") + MCSWEEP_SOURCE_DIR +
         "/client/python /usr/bin/python3 " + MCSWEEP_SOURCE_DIR + "/tests/worker/toy_program.py";
}

// `tag`, an argument it ignores, marks its processes (and the fork bomb's) for pgrep.
inline std::string HostileCommand(const std::string& tag = "") {
  return std::string("hostile=/usr/bin/python3 ") + MCSWEEP_SOURCE_DIR +
         "/tests/e2e/hostile_program.py " + tag;
}

// What the toy's episode `i` of `seed` at `scale` is stored as: its reward (Python's Random is
// not ours to recompute here, so the reward's integer part), its steps, and its running total's
// presence as a metric.
struct Stored {
  std::vector<EpisodeResult> episodes;
  JobResult job;
};

inline std::map<int64_t, Stored> ReadSweep(const std::string& db, int64_t sweep) {
  std::map<int64_t, Stored> out;
  auto store = ResultsReader::Open(db);
  EXPECT_TRUE(store.ok()) << store.status().message();
  if (!store.ok()) return out;
  auto jobs = (*store)->Results(sweep);
  EXPECT_TRUE(jobs.ok());
  if (!jobs.ok()) return out;
  for (const JobResult& j : *jobs) {
    auto episodes = (*store)->Episodes(j.job_id);
    EXPECT_TRUE(episodes.ok());
    out[j.job_id] = {episodes.ok() ? *episodes : std::vector<EpisodeResult>{}, j};
  }
  return out;
}

// Everything a program's run decides (all but the wall times), job by job.
inline std::string Digest(const std::map<int64_t, Stored>& sweep) {
  std::string out;
  for (const auto& [id, s] : sweep) {
    out += fmt::format("job {} {} {} {}\n", id, s.job.params_json, s.job.seed,
                       JobStatusName(s.job.status));
    for (const EpisodeResult& e : s.episodes) {
      out += fmt::format("{} {} {}", e.episode, e.total_reward, e.steps);
      for (const auto& [name, value] : e.metrics) out += fmt::format(" {}={}", name, value);
      out += "\n";
    }
  }
  return out;
}

// The first column of the first row `sql` gives on `db`, as text.
inline std::string RunSql(const std::string& db, const std::string& sql) {
  sqlite3* handle = nullptr;
  std::string out;
  if (sqlite3_open_v2(db.c_str(), &handle, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(handle, sql.c_str(), -1, &s, nullptr) == SQLITE_OK &&
        sqlite3_step(s) == SQLITE_ROW) {
      out = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
    }
    sqlite3_finalize(s);
  }
  sqlite3_close(handle);
  return out;
}

}  // namespace mcsweep::test::programs

#endif  // MCSWEEP_TESTS_E2E_PROGRAM_UTIL_H_
