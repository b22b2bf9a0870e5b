#include "coordinator/store.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <linux/fs.h>
#include <sqlite3.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "tests/testutil.h"

namespace mcsweep {
namespace {

std::vector<JobSpec> Jobs(int n) {
  std::vector<JobSpec> jobs;
  const std::vector<ParamSpec> specs = {DoubleParam("alpha", 0.5, Interval::OpenClosed(0, 1), ""),
                                        IntParam("episodes", 10, 1, 1000, "")};
  for (int i = 0; i < n; ++i) {
    auto p = ResolveParams("t", specs, {{"alpha", 0.1 * (i + 1)}});
    jobs.push_back({*p, static_cast<uint64_t>(i)});
  }
  return jobs;
}

NewSweep Sweep(const std::string& text = "name: t") {
  return NewSweep{"t", "qlearning", text, 10, 1000.0};
}

std::vector<EpisodeResult> Rows(int from, int to) {
  std::vector<EpisodeResult> rows;
  for (int e = from; e < to; ++e) {
    EpisodeResult r;
    r.episode = e;
    r.total_reward = -100.0 - e;
    r.steps = 100 + e;
    r.reached_goal = e % 2 == 0;
    r.epsilon = e == 0 ? std::nan("") : 0.5;
    r.seconds = 0.001;
    r.eval_reward = std::nan("");
    rows.push_back(r);
  }
  return rows;
}

// The first column of the first row of `sql` on the database at `path`, read by a connection of
// its own.
std::string QueryText(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::string out;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) == SQLITE_OK &&
        sqlite3_step(stmt) == SQLITE_ROW) {
      out = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
    }
    sqlite3_finalize(stmt);
  }
  sqlite3_close(db);
  return out;
}

TEST(StoreTest, CreatesASweepWithQueuedJobsInOrder) {
  auto store = Store::Open(":memory:");
  ASSERT_TRUE(store.ok()) << store.status().message();
  std::vector<JobRecord> created;
  auto id = (*store)->CreateSweep(Sweep(), Jobs(3), &created);
  ASSERT_TRUE(id.ok()) << id.status().message();
  auto jobs = (*store)->UnfinishedJobs();
  ASSERT_TRUE(jobs.ok());
  ASSERT_EQ(jobs->size(), 3u);
  ASSERT_EQ(created.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(created[i].job.id, (*jobs)[i].job.id);
    EXPECT_EQ(created[i].job.params_json, (*jobs)[i].job.params_json);
    EXPECT_EQ(created[i].job.seed, (*jobs)[i].job.seed);
    EXPECT_EQ(created[i].job.episodes, (*jobs)[i].job.episodes);
  }
  EXPECT_EQ((*jobs)[0].status, "queued");
  EXPECT_EQ((*jobs)[0].job.algorithm, "qlearning");
  EXPECT_EQ((*jobs)[2].job.seed, 2u);
  EXPECT_EQ((*jobs)[0].job.params_json, "{\"alpha\":0.1,\"episodes\":10}");
  auto counts = (*store)->Counts(*id);
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ((*counts)[0].queued, 3);
  EXPECT_EQ((*counts)[0].episodes_total, 30);
  EXPECT_EQ((*store)->Counts(99).status().code(), Status::Code::kNotFound);
}

TEST(StoreTest, EpisodesAreStoredOnceAndResendsAreIgnored) {
  auto store = Store::Open(":memory:");
  auto id = (*store)->CreateSweep(Sweep(), Jobs(1));
  const int64_t job = (*(*store)->UnfinishedJobs())[0].job.id;
  ASSERT_TRUE((*store)->Begin().ok());
  auto n = (*store)->InsertEpisodes(job, Rows(0, 6));
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 6);
  ASSERT_TRUE((*store)->Commit().ok());
  ASSERT_TRUE((*store)->Begin().ok());
  auto again = (*store)->InsertEpisodes(job, Rows(4, 10));  // 4 and 5 are resent
  ASSERT_TRUE((*store)->Commit().ok());
  EXPECT_EQ(*again, 4);
  auto rows = (*store)->Episodes(job);
  ASSERT_EQ(rows->size(), 10u);
  EXPECT_EQ((*rows)[9].total_reward, -109.0);
  EXPECT_TRUE(std::isnan((*rows)[0].epsilon));  // NaN travels as NULL
  EXPECT_TRUE(std::isnan((*rows)[3].eval_reward));
  EXPECT_EQ((*(*store)->GetJob(job)).episodes_stored, 10);
  auto results = (*store)->Results(*id);
  ASSERT_EQ(results->size(), 1u);
  EXPECT_DOUBLE_EQ((*results)[0].final_moving_average, -104.5);
  EXPECT_EQ((*results)[0].best_reward, -100.0);
}

TEST(StoreTest, RolledBackEpisodesAreNotStored) {
  auto store = Store::Open(":memory:");
  (*store)->CreateSweep(Sweep(), Jobs(1));
  const int64_t job = (*(*store)->UnfinishedJobs())[0].job.id;
  ASSERT_TRUE((*store)->Begin().ok());
  (*store)->InsertEpisodes(job, Rows(0, 5));
  (*store)->Rollback();
  EXPECT_EQ((*store)->Episodes(job)->size(), 0u);
  EXPECT_EQ((*(*store)->GetJob(job)).episodes_stored, 0);
}

TEST(StoreTest, ReadersSeeCommittedRowsWhileTheWriterHoldsATransaction) {
  test::TempDir dir;
  const std::string path = (dir.path() / "r.db").string();
  auto writer = Store::Open(path);
  ASSERT_TRUE(writer.ok());
  const int64_t sweep = *(*writer)->CreateSweep(Sweep(), Jobs(1));
  const int64_t job = (*(*writer)->UnfinishedJobs())[0].job.id;
  ASSERT_TRUE((*writer)->Begin().ok());
  (*writer)->InsertEpisodes(job, Rows(0, 3));
  ASSERT_TRUE((*writer)->Commit().ok());

  auto reader = Store::Open(path, /*read_only=*/true);
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  ASSERT_TRUE((*writer)->Begin().ok());
  (*writer)->InsertEpisodes(job, Rows(3, 8));
  // Mid-transaction the reader reads without blocking and sees the committed three.
  auto during = (*reader)->Results(sweep);
  ASSERT_TRUE(during.ok()) << during.status().message();
  EXPECT_EQ((*during)[0].episodes, 3);
  ASSERT_TRUE((*writer)->Commit().ok());
  EXPECT_EQ((*(*reader)->Results(sweep))[0].episodes, 8);
}

TEST(StoreTest, SweepIsDoneWhenItsLastJobEnds) {
  auto store = Store::Open(":memory:");
  const int64_t sweep = *(*store)->CreateSweep(Sweep(), Jobs(2));
  auto jobs = *(*store)->UnfinishedJobs();
  ASSERT_TRUE((*store)->MarkRunning(jobs[0].job.id, "w", 1, 5.0).ok());
  EXPECT_EQ((*(*store)->GetJob(jobs[0].job.id)).status, "running");
  EXPECT_EQ((*(*store)->GetJob(jobs[0].job.id)).attempts, 1);
  ASSERT_TRUE((*store)->MarkFinished(jobs[0].job.id, "done", "", 6.0).ok());
  ASSERT_TRUE((*store)->MarkFinished(jobs[1].job.id, "failed", "boom", 7.0).ok());
  auto c = (*(*store)->Counts(sweep))[0];
  EXPECT_EQ(c.done, 1);
  EXPECT_EQ(c.failed, 1);
  EXPECT_EQ((*(*store)->Results(sweep))[1].error, "boom");
  EXPECT_TRUE((*store)->UnfinishedJobs()->empty());
}

// The sweep's own status: cancelled once marked, and not turned into done by its last job.
TEST(StoreTest, ACancelledSweepStaysCancelledWhenItsLastJobEnds) {
  test::TempDir dir;
  const std::string path = (dir.path() / "s.db").string();
  auto store = Store::Open(path);
  const int64_t sweep = *(*store)->CreateSweep(Sweep(), Jobs(2));
  const int64_t other = *(*store)->CreateSweep(Sweep("name: other"), Jobs(1));
  auto jobs = *(*store)->UnfinishedJobs();
  ASSERT_TRUE((*store)->MarkSweepCancelled(sweep).ok());
  ASSERT_TRUE((*store)->MarkFinished(jobs[0].job.id, "cancelled", "", 1.0).ok());
  ASSERT_TRUE((*store)->MarkFinished(jobs[1].job.id, "cancelled", "", 1.0).ok());
  ASSERT_TRUE((*store)->MarkFinished(jobs[2].job.id, "done", "", 1.0).ok());
  EXPECT_EQ(QueryText(path, "SELECT status FROM sweeps WHERE id = " +
                                         std::to_string(sweep)),
            "cancelled");
  EXPECT_EQ(QueryText(path, "SELECT status FROM sweeps WHERE id = " +
                                         std::to_string(other)),
            "done");
}

TEST(StoreTest, FindsASweepByItsExactSpecText) {
  auto store = Store::Open(":memory:");
  const int64_t a = *(*store)->CreateSweep(Sweep("name: a"), Jobs(1));
  EXPECT_EQ(*(*store)->FindSweepBySpec("name: a"), a);
  EXPECT_EQ(*(*store)->FindSweepBySpec("name: b"), 0);
  // FNV-1a's published 64-bit values.
  EXPECT_EQ(SpecHash(""), "cbf29ce484222325");
  EXPECT_EQ(SpecHash("a"), "af63dc4c8601ec8c");
}

TEST(StoreTest, ReadOnlyOpenOfAMissingOrForeignFileFails) {
  test::TempDir dir;
  EXPECT_FALSE(Store::Open((dir.path() / "none.db").string(), true).ok());
  std::ofstream((dir.path() / "junk.db").string()) << "not a database";
  EXPECT_FALSE(Store::Open((dir.path() / "junk.db").string(), true).ok());
}

std::string Bytes(const std::string& path) { return test::ReadFile(path); }

// Another program's SQLite file is refused and left as it was, byte for byte: no table added.
TEST(StoreTest, AnotherProgramsDatabaseIsRefusedUntouched) {
  test::TempDir dir;
  const std::string path = (dir.path() / "theirs.db").string();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE users (id INTEGER); INSERT INTO users VALUES (1)",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  const std::string before = Bytes(path);
  for (const bool read_only : {false, true}) {
    auto store = Store::Open(path, read_only);
    ASSERT_FALSE(store.ok());
    EXPECT_EQ(store.status().code(), Status::Code::kInvalidArgument);
    EXPECT_EQ(store.status().message(),
              "'" + path + "' is not an mcsweep database (its tables: users); mcsweep reads and "
              "writes only its own");
  }
  EXPECT_EQ(Bytes(path), before);
  EXPECT_EQ(QueryText(path, "SELECT COUNT(*) FROM sqlite_master WHERE name = 'sweeps'"), "0");
}

TEST(StoreTest, AFileThatIsNotSqliteOrNoPathIsNamed) {
  test::TempDir dir;
  const std::string path = (dir.path() / "junk.db").string();
  std::ofstream(path) << "not a database, but long enough to have a header of sorts............";
  auto store = Store::Open(path);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().message(), "'" + path + "' is not an SQLite database (nor an mcsweep one)");
  EXPECT_EQ(Store::Open("").status().message(), "the database path is empty");
}

// Ours are marked; one written before the mark (our three tables, application_id 0) is ours too,
// and gets the mark.
TEST(StoreTest, OurDatabasesAreMarkedAndUnmarkedOnesOfOursAreAdopted) {
  test::TempDir dir;
  const std::string fresh = (dir.path() / "new.db").string();
  ASSERT_TRUE(Store::Open(fresh).ok());
  EXPECT_EQ(QueryText(fresh, "PRAGMA application_id"), std::to_string(0x6D637377));
  EXPECT_EQ(QueryText(fresh, "PRAGMA user_version"), "1");
  // As an earlier mcsweep left it: our schema, no mark.
  const std::string old = (dir.path() / "old.db").string();
  ASSERT_TRUE(Store::Open(old).ok());
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(old.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "PRAGMA application_id = 0; PRAGMA user_version = 0", nullptr,
                         nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  ASSERT_EQ(QueryText(old, "PRAGMA application_id"), "0");
  ASSERT_TRUE(Store::Open(old, /*read_only=*/true).ok());
  ASSERT_TRUE(Store::Open(old).ok());
  EXPECT_EQ(QueryText(old, "PRAGMA application_id"), std::to_string(0x6D637377));
}

// A file the coordinator cannot write is refused when it opens it, naming the file, not at the
// first submit. (Immutable, which holds for root too; skipped where the file system has no such
// flag.)
TEST(StoreTest, AFileThatCannotBeWrittenIsRefusedAtOpen) {
  test::TempDir dir;
  const std::string path = (dir.path() / "frozen.db").string();
  ASSERT_TRUE(Store::Open(path).ok());
  const int fd = open(path.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  int flags = 0;
  const bool immutable = ioctl(fd, FS_IOC_GETFLAGS, &flags) == 0 &&
                         (flags |= FS_IMMUTABLE_FL, ioctl(fd, FS_IOC_SETFLAGS, &flags) == 0);
  if (!immutable) {
    close(fd);
    GTEST_SKIP() << "this file system cannot make a file immutable";
  }
  auto store = Store::Open(path);
  flags &= ~FS_IMMUTABLE_FL;
  ioctl(fd, FS_IOC_SETFLAGS, &flags);
  close(fd);
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.status().message().find("cannot write the database '" + path + "'"),
            std::string::npos)
      << store.status().message();
}

TEST(StoreTest, ADeletedFileIsNoticed) {
  test::TempDir dir;
  const std::string path = (dir.path() / "gone.db").string();
  auto store = Store::Open(path);
  ASSERT_TRUE(store.ok());
  EXPECT_TRUE((*store)->CheckFileStillThere().ok());
  std::filesystem::remove(path);
  const Status s = (*store)->CheckFileStillThere();
  EXPECT_EQ(s.code(), Status::Code::kIoError);
  EXPECT_NE(s.message().find("'" + path + "' was deleted or moved"), std::string::npos);
}

}  // namespace
}  // namespace mcsweep
