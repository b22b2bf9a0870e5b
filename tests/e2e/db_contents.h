// A database's contents as the end-to-end tests compare them: every table's rows, the wall
// times left out, and where two of them first differ.
#ifndef MCSWEEP_TESTS_E2E_DB_CONTENTS_H_
#define MCSWEEP_TESTS_E2E_DB_CONTENTS_H_

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <sstream>
#include <string>
#include <thread>

namespace mcsweep::test {

// Every row of every table of `db` (read through SQLite's backup, so a coordinator's WAL is in
// it), wall times (and the worker that ran each job, and its attempts: a worker lost under load
// runs it again, equal) left out: what "the same database" means. Episodes are compared one by
// one, through the views: how a job's are cut into blocks follows when its worker's batches went.
inline std::string Contents(const std::string& db) {
  sqlite3* from = nullptr;
  sqlite3* s = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db.c_str(), &from, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  EXPECT_EQ(sqlite3_open(":memory:", &s), SQLITE_OK);
  sqlite3_backup* copy = sqlite3_backup_init(s, "main", from, "main");
  EXPECT_NE(copy, nullptr);
  if (copy != nullptr) {
    EXPECT_EQ(sqlite3_backup_step(copy, -1), SQLITE_DONE);
    sqlite3_backup_finish(copy);
  }
  sqlite3_close(from);
  EXPECT_EQ(
      sqlite3_exec(
          s,
          // (total_seconds is the sum of its episodes' seconds: 0 once they are, where kept.)
          "UPDATE jobs SET worker = NULL, started_at = NULL, finished_at = NULL, attempts = 0, "
          "total_seconds = 0 * total_seconds;"
          "UPDATE sweeps SET created_at = 0;"
          "UPDATE models SET saved_at = 0; UPDATE checkpoints SET saved_at = 0;"
          "UPDATE search_ends SET at = 0; UPDATE job_retries SET retried_at = 0;",
          nullptr, nullptr, nullptr),
      SQLITE_OK)
      << sqlite3_errmsg(s);
  std::string out;
  sqlite3_stmt* tables = nullptr;
  sqlite3_prepare_v2(s,
                     "SELECT name, CASE name WHEN 'episodes' THEN 'SELECT job_id, episode, "
                     "total_reward, steps, reached_goal, epsilon, 0, eval_reward FROM episodes' "
                     "ELSE 'SELECT * FROM ' || name END FROM sqlite_master WHERE (type = 'table' "
                     "AND name <> 'episode_blocks') OR (type = 'view' AND name IN ('episodes', "
                     "'episode_metrics')) ORDER BY name",
                     -1, &tables, nullptr);
  while (sqlite3_step(tables) == SQLITE_ROW) {
    const std::string name = reinterpret_cast<const char*>(sqlite3_column_text(tables, 0));
    const std::string select = reinterpret_cast<const char*>(sqlite3_column_text(tables, 1));
    out += "## " + name + "\n";
    sqlite3_stmt* rows = nullptr;
    sqlite3_prepare_v2(
        s, (select + (name == "episode_metrics" ? " ORDER BY 1, 2, 3" : " ORDER BY 1, 2")).c_str(),
        -1, &rows, nullptr);
    while (sqlite3_step(rows) == SQLITE_ROW) {
      for (int c = 0; c < sqlite3_column_count(rows); ++c) {
        const unsigned char* v = sqlite3_column_text(rows, c);
        out += (c ? "|" : "") + std::string(v ? reinterpret_cast<const char*>(v) : "NULL");
      }
      out += "\n";
    }
    sqlite3_finalize(rows);
  }
  sqlite3_finalize(tables);
  sqlite3_close(s);
  return out;
}

// Where `a` and `b` first differ, line by line ("" when they do not): what a failure shows.
inline std::string FirstDifference(const std::string& a, const std::string& b) {
  if (a == b) return "";
  std::istringstream x(a), y(b);
  std::string p, q;
  for (int line = 1;; ++line) {
    const bool more_a = static_cast<bool>(std::getline(x, p));
    const bool more_b = static_cast<bool>(std::getline(y, q));
    if (!more_a && !more_b) return "equal lines, different bytes";
    if (p != q || more_a != more_b) {
      return "line " + std::to_string(line) + ": " + p.substr(0, 300) +
             "\n  against: " + q.substr(0, 300);
    }
  }
}

// Contents(db) once it is `expected`, read again every 50 ms for at most 10 s: a running
// coordinator marks a sweep done as its last job's end is written, and drops the models its rule
// no longer keeps in the same round a moment later, so a read just then can catch both.
inline std::string SettledContents(const std::string& db, const std::string& expected) {
  std::string now = Contents(db);
  for (int i = 0; i < 200 && now != expected; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    now = Contents(db);
  }
  return now;
}

}  // namespace mcsweep::test

#endif  // MCSWEEP_TESTS_E2E_DB_CONTENTS_H_
