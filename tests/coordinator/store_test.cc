#include "coordinator/store.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <linux/fs.h>
#include <sqlite3.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "common/database/database_file.h"
#include "common/sweep_expansion.h"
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
  return NewSweep{"t", "qlearning", text, 10, 1000.0, 0, "", {}, {}};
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
  QueuedJobs created;
  auto id = (*store)->CreateSweep(Sweep(), Jobs(3), &created);
  ASSERT_TRUE(id.ok()) << id.status().message();
  auto jobs = (*store)->UnfinishedJobs();
  ASSERT_TRUE(jobs.ok());
  ASSERT_EQ(jobs->size(), 3u);
  ASSERT_EQ(created.ids.size(), 3u);
  EXPECT_EQ(created.sweep_id, *id);
  EXPECT_EQ(created.episodes, (*jobs)[0].job.episodes);
  auto read = (*store)->JobRecords(created.ids);
  ASSERT_TRUE(read.ok()) << read.status().message();
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(created.ids[i], (*jobs)[i].job.id);
    EXPECT_EQ((*read)[i].job.id, (*jobs)[i].job.id);
    EXPECT_EQ((*read)[i].job.params_json, (*jobs)[i].job.params_json);
    EXPECT_EQ((*read)[i].job.seed, (*jobs)[i].job.seed);
    EXPECT_EQ((*read)[i].job.episodes, (*jobs)[i].job.episodes);
  }
  EXPECT_EQ((*store)->JobRecords({created.ids[0], 999}).status().code(), Status::Code::kNotFound);
  EXPECT_EQ((*jobs)[0].status, JobStatus::kQueued);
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
  EXPECT_TRUE(std::isnan((*results)[0].last_eval));  // no evaluation stored
}

// Large batches go in statements of several rows: a batch sent again in part stores each new
// row once, with its metrics, and counts only those.
TEST(StoreTest, ALargeBatchSentAgainInPartStoresEachRowAndMetricOnce) {
  test::TempDir dir;
  const std::string path = (dir.path() / "chunks.db").string();
  auto store = Store::Open(path);
  ASSERT_TRUE(store.ok());
  ASSERT_TRUE((*store)->CreateSweep(Sweep(), Jobs(1)).ok());
  const auto with_metrics = [](int from, int to) {
    std::vector<EpisodeResult> rows = Rows(from, to);
    for (EpisodeResult& r : rows) {
      r.metrics = {{"distance", 0.5 * r.episode}, {"energy", -1.0 * r.episode}};
    }
    return rows;
  };
  ASSERT_TRUE((*store)->Begin().ok());
  auto first = (*store)->InsertEpisodes(1, with_metrics(0, 37));
  ASSERT_TRUE((*store)->Commit().ok());
  ASSERT_TRUE(first.ok()) << first.status().message();
  EXPECT_EQ(*first, 37);
  ASSERT_TRUE((*store)->Begin().ok());
  auto again = (*store)->InsertEpisodes(1, with_metrics(20, 70));  // 20-36 stored before
  ASSERT_TRUE((*store)->Commit().ok());
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(*again, 70 - 37);
  EXPECT_EQ((*(*store)->GetJob(1)).episodes_stored, 70);
  EXPECT_EQ(QueryText(path, "SELECT COUNT(*) || ' ' || COUNT(DISTINCT episode) FROM episodes"),
            "70 70");
  EXPECT_EQ(QueryText(path, "SELECT COUNT(*) FROM episode_metrics"), "140");
  EXPECT_EQ(QueryText(path,
                      "SELECT group_concat(value) FROM (SELECT value FROM episode_metrics "
                      "WHERE episode = 69 ORDER BY name)"),
            "34.5,-69.0");
  auto rows = (*store)->Episodes(1);
  ASSERT_EQ(rows->size(), 70u);
  for (int e = 0; e < 70; ++e) EXPECT_EQ((*rows)[static_cast<size_t>(e)].episode, e);
  EXPECT_EQ((*rows)[69].total_reward, -169.0);
}

// Schema 8 keeps a job's episodes in blocks: however batches overlap, leave gaps or come again,
// each episode is stored once, no two blocks overlap and no block is longer than its bound.
TEST(StoreTest, BatchesThatOverlapOrLeaveGapsStoreEachEpisodeInOneBlockOnly) {
  test::TempDir dir;
  const std::string path = (dir.path() / "blocks.db").string();
  auto store = Store::Open(path);
  ASSERT_TRUE(store.ok());
  ASSERT_TRUE((*store)->CreateSweep(Sweep(), Jobs(2)).ok());
  const auto insert = [&store](int64_t job, int from, int to) {
    EXPECT_TRUE((*store)->Begin().ok());
    auto n = (*store)->InsertEpisodes(job, Rows(from, to));
    EXPECT_TRUE((*store)->Commit().ok());
    EXPECT_TRUE(n.ok()) << n.status().message();
    return n.ok() ? *n : -1;
  };
  EXPECT_EQ(insert(1, 0, 100), 100);
  EXPECT_EQ(insert(1, 300, 400), 100);  // a gap: a batch lost in a crash comes later
  EXPECT_EQ(insert(2, 0, 50), 50);      // another job's, between
  EXPECT_EQ(insert(1, 50, 350), 200);   // across both: 100-299 are new
  EXPECT_EQ(insert(1, 0, 401), 1);      // everything again, and one more
  EXPECT_EQ(insert(1, 0, 401), 0);
  EXPECT_EQ(insert(1, 1000, 1300), 300);  // longer than a block: cut in three
  EXPECT_EQ((*(*store)->GetJob(1)).episodes_stored, 701);
  EXPECT_EQ(QueryText(path,
                      "SELECT COUNT(*) || ' ' || COUNT(DISTINCT episode) || ' ' || MIN(episode) || "
                      "' ' || MAX(episode) FROM episodes WHERE job_id = 1"),
            "701 701 0 1299");
  EXPECT_EQ(QueryText(path,
                      "SELECT COUNT(*) FROM episode_blocks a JOIN episode_blocks b ON a.job_id = "
                      "b.job_id AND a.first_episode < b.first_episode AND a.first_episode + "
                      "a.episodes > b.first_episode"),
            "0");
  EXPECT_EQ(QueryText(path, "SELECT MAX(episodes) FROM episode_blocks"),
            std::to_string(kMaxBlockEpisodes));
  // Each stored episode is the one sent, through the view and the reader alike.
  EXPECT_EQ(QueryText(path,
                      "SELECT COUNT(*) FROM episodes WHERE job_id = 1 AND (total_reward <> "
                      "-100.0 - episode OR steps <> 100 + episode OR reached_goal <> (episode % 2 "
                      "= 0) OR (epsilon IS NULL) <> (episode = 0))"),
            "0");
  auto page = (*store)->EpisodesPage(1, 95, 10);
  ASSERT_TRUE(page.ok());
  ASSERT_EQ(page->size(), 10u);
  EXPECT_EQ(page->front().episode, 95);
  EXPECT_EQ(page->back().episode, 104);
  EXPECT_EQ(page->back().total_reward, -204.0);
  auto after_gap = (*store)->EpisodesPage(1, 401, 5);
  ASSERT_EQ(after_gap->size(), 5u);
  EXPECT_EQ(after_gap->front().episode, 1000);
  // A run that goes back is refused, with nothing of it stored.
  std::vector<EpisodeResult> back = Rows(2000, 2003);
  back[2].episode = 1999;
  ASSERT_TRUE((*store)->Begin().ok());
  EXPECT_EQ((*store)->InsertEpisodes(2, back).status().code(), Status::Code::kInvalidArgument);
  (*store)->Rollback();
  EXPECT_EQ(QueryText(path, "SELECT COUNT(*) FROM episodes WHERE job_id = 2"), "50");
}

// The WAL is copied into the database file by the store's checkpointer thread, not by the
// writer's commits (which would do it only past 16,384 pages): the file grows while the writer
// only appends.
TEST(StoreTest, TheWalIsCheckpointedBesideTheWriter) {
  test::TempDir dir;
  const std::string path = (dir.path() / "wal.db").string();
  auto store = Store::Open(path);
  ASSERT_TRUE(store.ok());
  ASSERT_TRUE((*store)->CreateSweep(Sweep(), Jobs(1)).ok());
  const auto file_bytes = [&path] { return std::filesystem::file_size(path); };
  const auto before = file_bytes();
  for (int b = 0; b < 40; ++b) {  // about 40 pages of blocks, a commit each
    ASSERT_TRUE((*store)->Begin().ok());
    ASSERT_TRUE((*store)->InsertEpisodes(1, Rows(b * 400, b * 400 + 400)).ok());
    ASSERT_TRUE((*store)->Commit().ok());
  }
  for (int i = 0; i < 250 && file_bytes() == before; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_GT(file_bytes(), before) << "no checkpoint copied the WAL into the file within 5 s";
  // What it copied is what was committed: a second connection reads the file as the writer does.
  EXPECT_EQ(QueryText(path, "SELECT COUNT(*) FROM episodes"), "16000");
}

// A configuration's seeds share one copy of their parameters in Results (a million jobs of a
// thousand configurations hold a thousand copies); another configuration's is its own.
TEST(StoreTest, ResultsShareAConfigurationsParametersBetweenItsSeeds) {
  auto store = Store::Open(":memory:");
  const std::vector<ParamSpec> specs = {DoubleParam("alpha", 0.5, Interval::OpenClosed(0, 1), "")};
  std::vector<JobSpec> jobs;
  for (double alpha : {0.1, 0.2}) {
    auto p = ResolveParams("t", specs, {{"alpha", alpha}});
    for (uint64_t seed = 0; seed < 3; ++seed) jobs.push_back({*p, seed});
  }
  auto id = (*store)->CreateSweep(Sweep(), jobs);
  ASSERT_TRUE(id.ok());
  auto results = (*store)->Results(*id);
  ASSERT_TRUE(results.ok());
  ASSERT_EQ(results->size(), 6u);
  const auto& r = *results;
  EXPECT_EQ(r[0].params_json, "{\"alpha\":0.1}");
  EXPECT_TRUE(r[1].params_json.SameCopy(r[0].params_json));
  EXPECT_TRUE(r[2].params_json.SameCopy(r[0].params_json));
  EXPECT_FALSE(r[3].params_json.SameCopy(r[2].params_json));
  EXPECT_EQ(r[3].params_json, "{\"alpha\":0.2}");
  EXPECT_TRUE(r[5].params_json.SameCopy(r[3].params_json));
  EXPECT_NE(r[3].params_json, r[0].params_json);
}

// A block that is not JSON (a file edited by hand, a disk's fault) makes every read of it an
// error naming the failure, never a shorter list given as if it were whole.
TEST(StoreTest, ABlockThatIsNotJsonIsAnErrorNotAShorterList) {
  test::TempDir dir;
  const std::string path = (dir.path() / "bad.db").string();
  {
    auto store = Store::Open(path);
    ASSERT_TRUE(store.ok());
    ASSERT_TRUE((*store)->CreateSweep(Sweep(), Jobs(3)).ok());
    for (int64_t job = 1; job <= 3; ++job) {
      ASSERT_TRUE((*store)->Begin().ok());
      ASSERT_TRUE((*store)->InsertEpisodes(job, Rows(0, 10)).ok());
      ASSERT_TRUE((*store)->Commit().ok());
    }
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(
        sqlite3_exec(db, "UPDATE episode_blocks SET total_reward = '[1.0,2.0' WHERE job_id = 2",
                     nullptr, nullptr, nullptr),
        SQLITE_OK);
    sqlite3_close(db);
  }
  auto reader = ResultsReader::Open(path);
  ASSERT_TRUE(reader.ok());
  EXPECT_FALSE((*reader)->Results(1).ok());
  EXPECT_FALSE((*reader)->Episodes(2).ok());
  EXPECT_TRUE((*reader)->Episodes(1).ok());
  EXPECT_FALSE((*reader)->Curves(1, 5, {}).ok());
}

TEST(StoreTest, ResultsCarryTheLastEvaluationStored) {
  auto store = Store::Open(":memory:");
  auto id = (*store)->CreateSweep(Sweep(), Jobs(1));
  const int64_t job = (*(*store)->UnfinishedJobs())[0].job.id;
  std::vector<EpisodeResult> rows = Rows(0, 10);
  rows[3].eval_reward = -150;
  rows[7].eval_reward = -120;
  ASSERT_TRUE((*store)->Begin().ok());
  ASSERT_TRUE((*store)->InsertEpisodes(job, rows).ok());
  ASSERT_TRUE((*store)->Commit().ok());
  EXPECT_EQ((*(*store)->Results(*id))[0].last_eval, -120);
}

TEST(StoreTest, CurvesAverageEpisodesInBucketsAndReadOnlyWhatIsAskedFor) {
  auto store = Store::Open(":memory:");
  auto id = (*store)->CreateSweep(Sweep(), Jobs(2));
  const auto jobs = *(*store)->UnfinishedJobs();
  const int64_t a = jobs[0].job.id, b = jobs[1].job.id;
  std::vector<EpisodeResult> rows = Rows(0, 10);  // rewards -100 to -109, steps 100 to 109
  rows[5].eval_reward = -90;
  ASSERT_TRUE((*store)->Begin().ok());
  ASSERT_TRUE((*store)->InsertEpisodes(a, rows).ok());
  ASSERT_TRUE((*store)->InsertEpisodes(b, Rows(0, 3)).ok());
  ASSERT_TRUE((*store)->Commit().ok());

  auto all = (*store)->Curves(*id, 4, {});
  ASSERT_TRUE(all.ok()) << all.status().message();
  ASSERT_EQ(all->size(), 4u);  // a: 0-3, 4-7, 8-9; b: 0-2
  EXPECT_EQ((*all)[0].job_id, a);
  EXPECT_EQ((*all)[0].count, 4);
  EXPECT_DOUBLE_EQ((*all)[0].reward, -101.5);
  EXPECT_DOUBLE_EQ((*all)[1].steps, 105.5);
  EXPECT_EQ((*all)[1].eval, -90);
  EXPECT_TRUE(std::isnan((*all)[0].eval));
  EXPECT_EQ((*all)[2].bucket, 2);
  EXPECT_EQ((*all)[2].count, 2);
  EXPECT_EQ((*all)[3].job_id, b);
  EXPECT_DOUBLE_EQ((*all)[3].reward, -101);

  // From a's last bucket only: b is not asked for.
  auto tail = (*store)->Curves(*id, 4, {{a, 2}});
  ASSERT_TRUE(tail.ok());
  ASSERT_EQ(tail->size(), 1u);
  EXPECT_EQ((*tail)[0].bucket, 2);
  EXPECT_DOUBLE_EQ((*tail)[0].reward, -108.5);

  EXPECT_EQ((*store)->Curves(*id, 4, {{a + 100, 0}}).status().code(), Status::Code::kNotFound);
  EXPECT_EQ((*store)->Curves(*id + 1, 4, {}).status().code(), Status::Code::kNotFound);
}

TEST(StoreTest, RolledBackEpisodesAreNotStored) {
  auto store = Store::Open(":memory:");
  ASSERT_TRUE((*store)->CreateSweep(Sweep(), Jobs(1)).ok());
  const int64_t job = (*(*store)->UnfinishedJobs())[0].job.id;
  ASSERT_TRUE((*store)->Begin().ok());
  ASSERT_TRUE((*store)->InsertEpisodes(job, Rows(0, 5)).ok());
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
  ASSERT_TRUE((*writer)->InsertEpisodes(job, Rows(0, 3)).ok());
  ASSERT_TRUE((*writer)->Commit().ok());

  auto reader = ResultsReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  ASSERT_TRUE((*writer)->Begin().ok());
  ASSERT_TRUE((*writer)->InsertEpisodes(job, Rows(3, 8)).ok());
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
  EXPECT_EQ((*(*store)->GetJob(jobs[0].job.id)).status, JobStatus::kRunning);
  EXPECT_EQ((*(*store)->GetJob(jobs[0].job.id)).attempts, 1);
  ASSERT_TRUE((*store)->MarkFinished(jobs[0].job.id, JobStatus::kDone, "", 6.0).ok());
  ASSERT_TRUE((*store)->MarkFinished(jobs[1].job.id, JobStatus::kFailed, "boom", 7.0).ok());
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
  ASSERT_TRUE((*store)->MarkFinished(jobs[0].job.id, JobStatus::kCancelled, "", 1.0).ok());
  ASSERT_TRUE((*store)->MarkFinished(jobs[1].job.id, JobStatus::kCancelled, "", 1.0).ok());
  ASSERT_TRUE((*store)->MarkFinished(jobs[2].job.id, JobStatus::kDone, "", 1.0).ok());
  EXPECT_EQ(QueryText(path, "SELECT status FROM sweeps WHERE id = " + std::to_string(sweep)),
            "cancelled");
  EXPECT_EQ(QueryText(path, "SELECT status FROM sweeps WHERE id = " + std::to_string(other)),
            "done");
}

TEST(StoreTest, FindsASweepByItsTextOrItsIdentity) {
  auto store = Store::Open(":memory:");
  NewSweep with_identity = Sweep("name: a");
  with_identity.identity = "identity of a";
  const int64_t a = *(*store)->CreateSweep(with_identity, Jobs(1));
  const auto identity_of = [](const std::string& text) {
    return text == "name: a" ? std::string("identity of a") : std::string();
  };
  EXPECT_EQ(*(*store)->FindSweep("name: a", "identity of a", identity_of), a);
  // Other words, the same meaning: found by the identity's hash, checked on the stored text.
  EXPECT_EQ(*(*store)->FindSweep("# a comment\nname:   a", "identity of a", identity_of), a);
  EXPECT_EQ(*(*store)->FindSweep("name: b", "identity of b", identity_of), 0);
  // A sweep stored before identities (its hash is its text's) is found by its text.
  const int64_t old = *(*store)->CreateSweep(Sweep("name: old"), Jobs(1));
  EXPECT_EQ(*(*store)->FindSweep("name: old", "identity of old", identity_of), old);
  // FNV-1a's published 64-bit values.
  EXPECT_EQ(SpecHash(""), "cbf29ce484222325");
  EXPECT_EQ(SpecHash("a"), "af63dc4c8601ec8c");
}

TEST(StoreTest, ACancelledSweepResumesWithItsCancelledJobsQueuedAndItsEpisodesKept) {
  auto store = Store::Open(":memory:");
  Store& s = **store;
  const int64_t id = *s.CreateSweep(Sweep(), Jobs(3));
  ASSERT_TRUE(s.Begin().ok());
  ASSERT_TRUE(s.InsertEpisodes(2, Rows(0, 4)).ok());
  ASSERT_TRUE(s.Commit().ok());
  ASSERT_TRUE(s.MarkFinished(1, JobStatus::kDone, "", 1.0).ok());
  ASSERT_TRUE(s.MarkSweepCancelled(id).ok());
  ASSERT_TRUE(s.MarkFinished(2, JobStatus::kCancelled, "", 1.0).ok());
  ASSERT_TRUE(s.MarkFinished(3, JobStatus::kCancelled, "", 1.0).ok());
  ASSERT_EQ(s.GetSweep(id)->status, SweepStatus::kCancelled);
  auto resumed = s.ResumeCancelled(id);
  ASSERT_TRUE(resumed.ok()) << resumed.status().message();
  ASSERT_EQ(resumed->size(), 2u);
  EXPECT_EQ((*resumed)[0].job.id, 2);
  EXPECT_EQ((*resumed)[0].status, JobStatus::kQueued);
  EXPECT_EQ((*resumed)[0].episodes_stored, 4);
  const SweepCounts c = s.Counts(id)->front();
  EXPECT_EQ(c.queued, 2);
  EXPECT_EQ(c.done, 1);
  EXPECT_EQ(c.cancelled, 0);
  EXPECT_EQ(s.GetSweep(id)->status, SweepStatus::kActive);
  // Nothing cancelled: nothing to resume.
  EXPECT_TRUE(s.ResumeCancelled(id)->empty());
}

TEST(StoreTest, ARetriedJobIsQueuedFromEpisodeZeroWithItsFailedRunKeptAndItsAttemptsRenewed) {
  auto store = Store::Open(":memory:");
  Store& s = **store;
  const int64_t id = *s.CreateSweep(Sweep(), Jobs(3));
  const int64_t other = *s.CreateSweep(Sweep("name: other"), Jobs(1));
  ASSERT_TRUE(s.MarkRunning(2, "w", 3, 1.0).ok());
  ASSERT_TRUE(s.Begin().ok());
  ASSERT_TRUE(s.InsertEpisodes(2, Rows(0, 4)).ok());
  ASSERT_TRUE(s.Commit().ok());
  ASSERT_TRUE(s.PutCheckpoint(2, 4, "state", 1.5).ok());
  ASSERT_TRUE(s.MarkFinished(1, JobStatus::kDone, "", 2.0).ok());
  ASSERT_TRUE(s.MarkFinished(2, JobStatus::kFailed, "it broke", 2.0).ok());
  ASSERT_TRUE(s.MarkFinished(3, JobStatus::kFailed, "it broke too", 2.0).ok());
  // Refused, nothing changed: a job done, another sweep's, one that does not exist.
  for (const std::vector<int64_t>& asked : std::vector<std::vector<int64_t>>{{1}, {2, 4}, {99}}) {
    auto refused = s.RetryFailed(id, asked, 3.0);
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.status().code(), Status::Code::kInvalidArgument);
  }
  EXPECT_NE(s.RetryFailed(id, {1}, 3.0).status().message().find("job 1 is done, not failed"),
            std::string::npos);
  EXPECT_EQ(s.Counts(id)->front().failed, 2);
  EXPECT_EQ(s.Counts(id)->front().failed_unrun, 10 - 4 + 10);
  EXPECT_EQ(s.Counts(id)->front().episodes_stored, 4);
  // Job 2 alone: queued from 0, its run's attempts, episodes and error kept.
  auto retried = s.RetryFailed(id, {2}, 3.0);
  ASSERT_TRUE(retried.ok()) << retried.status().message();
  ASSERT_EQ(retried->size(), 1u);
  EXPECT_EQ((*retried)[0].job.id, 2);
  EXPECT_EQ((*retried)[0].status, JobStatus::kQueued);
  EXPECT_EQ((*retried)[0].episodes_stored, 0);
  EXPECT_EQ((*retried)[0].attempts, 3);
  EXPECT_EQ((*retried)[0].retry_base, 3);
  const SweepCounts c = s.Counts(id)->front();
  EXPECT_EQ(c.queued, 1);
  EXPECT_EQ(c.failed, 1);
  EXPECT_EQ(c.episodes_stored, 0);
  auto checkpoint = s.GetCheckpoint(2);
  ASSERT_TRUE(checkpoint.ok());
  EXPECT_FALSE(checkpoint->has_value());
  // Read back after a restart: the unfinished job keeps its renewed attempts.
  auto unfinished = s.UnfinishedJobs();
  ASSERT_TRUE(unfinished.ok());
  ASSERT_EQ(unfinished->size(), 2u);  // job 2, and the other sweep's queued job
  EXPECT_EQ((*unfinished)[0].job.id, 2);
  EXPECT_EQ((*unfinished)[0].retry_base, 3);
  // The rest: all its failed jobs when none is named; the other sweep is untouched.
  auto rest = s.RetryFailed(id, {}, 4.0);
  ASSERT_TRUE(rest.ok());
  ASSERT_EQ(rest->size(), 1u);
  EXPECT_EQ((*rest)[0].job.id, 3);
  EXPECT_TRUE(s.RetryFailed(id, {}, 5.0)->empty());
  EXPECT_EQ(s.Counts(other)->front().queued, 1);
}

TEST(StoreTest, ReadOnlyOpenOfAMissingOrForeignFileFails) {
  test::TempDir dir;
  EXPECT_FALSE(ResultsReader::Open((dir.path() / "none.db").string()).ok());
  std::ofstream((dir.path() / "junk.db").string()) << "not a database";
  EXPECT_FALSE(ResultsReader::Open((dir.path() / "junk.db").string()).ok());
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
    const Status status =
        read_only ? ResultsReader::Open(path).status() : Store::Open(path).status();
    ASSERT_FALSE(status.ok());
    EXPECT_EQ(status.code(), Status::Code::kInvalidArgument);
    EXPECT_EQ(status.message(),
              "'" + path +
                  "' is not an mcsweep database (its tables: users); mcsweep reads and "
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
  EXPECT_EQ(store.status().message(),
            "'" + path + "' is not an SQLite database (nor an mcsweep one)");
  EXPECT_EQ(Store::Open("").status().message(), "the database path is empty");
}

// Ours are marked; one written before the mark (our three tables, application_id 0) is ours too,
// and gets the mark.
TEST(StoreTest, OurDatabasesAreMarkedAndUnmarkedOnesOfOursAreAdopted) {
  test::TempDir dir;
  const std::string fresh = (dir.path() / "new.db").string();
  ASSERT_TRUE(Store::Open(fresh).ok());
  EXPECT_EQ(QueryText(fresh, "PRAGMA application_id"), std::to_string(0x6D637377));
  EXPECT_EQ(QueryText(fresh, "PRAGMA user_version"), std::to_string(kSchemaVersion));
  // As an earlier mcsweep left it: our schema, no mark.
  const std::string old = (dir.path() / "old.db").string();
  ASSERT_TRUE(Store::Open(old).ok());
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(old.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "PRAGMA application_id = 0; PRAGMA user_version = 0", nullptr, nullptr,
                         nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  ASSERT_EQ(QueryText(old, "PRAGMA application_id"), "0");
  ASSERT_TRUE(ResultsReader::Open(old).ok());
  ASSERT_TRUE(Store::Open(old).ok());
  EXPECT_EQ(QueryText(old, "PRAGMA application_id"), std::to_string(0x6D637377));
}

// The schema version 1 wrote (before schedulers), as a database of then holds it.
constexpr const char* kVersion1 = R"sql(
CREATE TABLE sweeps (id INTEGER PRIMARY KEY, name TEXT NOT NULL, algorithm TEXT NOT NULL,
  spec TEXT NOT NULL, spec_hash TEXT NOT NULL, jobs INTEGER NOT NULL,
  episodes_per_job INTEGER NOT NULL, created_at REAL NOT NULL,
  status TEXT NOT NULL DEFAULT 'active');
CREATE INDEX sweeps_by_hash ON sweeps(spec_hash);
CREATE TABLE jobs (id INTEGER PRIMARY KEY, sweep_id INTEGER NOT NULL REFERENCES sweeps(id),
  idx INTEGER NOT NULL, params TEXT NOT NULL, seed INTEGER NOT NULL,
  status TEXT NOT NULL DEFAULT 'queued'
    CHECK (status IN ('queued', 'running', 'done', 'failed', 'cancelled')),
  attempts INTEGER NOT NULL DEFAULT 0, worker TEXT, started_at REAL, finished_at REAL,
  episodes INTEGER NOT NULL DEFAULT 0, error TEXT, UNIQUE (sweep_id, idx));
CREATE INDEX jobs_by_status ON jobs(status, id);
CREATE TABLE episodes (job_id INTEGER NOT NULL REFERENCES jobs(id), episode INTEGER NOT NULL,
  total_reward REAL NOT NULL, steps INTEGER NOT NULL, reached_goal INTEGER NOT NULL,
  epsilon REAL, seconds REAL NOT NULL, eval_reward REAL, PRIMARY KEY (job_id, episode))
  WITHOUT ROWID;
CREATE TABLE checkpoints (job_id INTEGER PRIMARY KEY REFERENCES jobs(id),
  episodes INTEGER NOT NULL, data BLOB NOT NULL, saved_at REAL NOT NULL);
INSERT INTO sweeps VALUES (1, 'old', 'qlearning', 'name: old', 'x', 2, 10, 1000, 'active');
INSERT INTO jobs (id, sweep_id, idx, params, seed, status, episodes, error) VALUES
  (1, 1, 0, '{"alpha":0.1}', 0, 'done', 1, NULL), (2, 1, 1, '{"alpha":0.2}', 1, 'queued', 0, NULL);
INSERT INTO episodes VALUES (1, 0, -5.0, 5, 1, NULL, 0.1, NULL);
PRAGMA application_id = 1835234167;
PRAGMA user_version = 1;
)sql";

TEST(StoreTest, AVersionOneDatabaseIsReadAsItIsAndUpgradedWhenWritten) {
  test::TempDir dir;
  const std::string path = (dir.path() / "v1.db").string();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, kVersion1, nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  {  // Read-only: untouched, and its results read.
    auto store = ResultsReader::Open(path);
    ASSERT_TRUE(store.ok()) << store.status().message();
    auto results = (*store)->Results(1);
    ASSERT_TRUE(results.ok()) << results.status().message();
    EXPECT_EQ(results->size(), 2u);
    // Ranked as its views ranked it then (reward: no job evaluates), by the one formula even
    // without the objectives and episode_metrics tables of later versions.
    EXPECT_EQ((*store)->Objectives(1)->front(), Objective());
    EXPECT_EQ((*results)[0].scores, std::vector<double>{-5.0});
    const Objective steps = ObjectiveOf(Objective::Kind::kSteps, "", true);
    EXPECT_EQ((*(*store)->Results(1, {}, steps))[0].scores, std::vector<double>{5.0});
    const Objective loss = ObjectiveOf(Objective::Kind::kMetric, "loss", true);
    EXPECT_FALSE((*store)->ObjectiveValue(1, 1, loss, 100)->has_value());
    EXPECT_EQ(QueryText(path, "PRAGMA user_version"), "1");
  }
  auto store = Store::Open(path);
  ASSERT_TRUE(store.ok()) << store.status().message();
  EXPECT_EQ(QueryText(path, "PRAGMA user_version"), std::to_string(kSchemaVersion));
  // Its sweep keeps the objective its views ranked by; version 3's tables came with it.
  EXPECT_EQ(QueryText(path, "SELECT kind || ' ' || mode || ' ' || last_episodes FROM objectives"),
            "reward max 100");
  EXPECT_EQ(QueryText(path,
                      "SELECT COUNT(*) FROM sqlite_master WHERE name IN ('models', "
                      "'evaluations', 'evaluation_episodes')"),
            "3");
  EXPECT_EQ(QueryText(path,
                      "SELECT group_concat(id || ':' || status || ':' || episodes, ' ') "
                      "FROM jobs"),
            "1:done:1 2:queued:0");
  EXPECT_EQ(QueryText(path, "SELECT COUNT(*) FROM episodes"), "1");
  // The other tables still refer to jobs, not to a table of the upgrade.
  EXPECT_EQ(QueryText(path, "SELECT COUNT(*) FROM sqlite_master WHERE sql LIKE '%jobs_v%'"), "0");
  EXPECT_EQ(QueryText(path, "SELECT COUNT(*) FROM sqlite_master WHERE name = 'jobs_by_status'"),
            "1");
  // The new states are there.
  ASSERT_TRUE((*store)->MarkPaused(2, 1).ok());
  EXPECT_EQ(QueryText(path, "SELECT status || ' ' || rung FROM jobs WHERE id = 2"), "paused 1");
  // A newer version than ours is refused, untouched.
  store->reset();
  db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  const std::string newer_version = std::to_string(kSchemaVersion + 1);
  ASSERT_EQ(sqlite3_exec(db, ("PRAGMA user_version = " + newer_version).c_str(), nullptr, nullptr,
                         nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  auto newer = Store::Open(path);
  ASSERT_FALSE(newer.ok());
  EXPECT_EQ(newer.status().message(),
            "'" + path + "' was written by a newer mcsweep (schema version " + newer_version +
                "; this one reads up to " + std::to_string(kSchemaVersion) + ")");
  EXPECT_EQ(QueryText(path, "PRAGMA user_version"), newer_version);
}

// A job's model is kept past its end (unlike its checkpoint), replaced by a later one (a job
// paused at a second rung), read back byte for byte (NULs too), listed with its size by sweep,
// and dropped on request; a read-only reader sees it.
TEST(StoreTest, ModelsOutliveTheirJobsAndAreReplacedListedAndDropped) {
  test::TempDir dir;
  const std::string path = (dir.path() / "m.db").string();
  auto store = Store::Open(path);
  ASSERT_TRUE(store.ok());
  Store& s = **store;
  auto id = s.CreateSweep(Sweep(), Jobs(3));
  ASSERT_TRUE(id.ok());
  EXPECT_FALSE(s.Model(1)->has_value());
  const std::string bytes("mo\0del", 6);
  ASSERT_TRUE(s.PutModel(1, 4, "early", 1.0).ok());
  ASSERT_TRUE(s.PutModel(1, 8, bytes, 2.0).ok());
  ASSERT_TRUE(s.PutModel(3, 10, "third", 2.0).ok());
  ASSERT_TRUE(s.PutCheckpoint(1, 8, "state", 2.0).ok());
  ASSERT_TRUE(s.MarkFinished(1, JobStatus::kDone, "", 3.0).ok());
  EXPECT_FALSE(s.GetCheckpoint(1)->has_value());
  auto model = s.Model(1);
  ASSERT_TRUE(model.ok() && model->has_value());
  EXPECT_EQ((*model)->data, bytes);
  EXPECT_EQ((*model)->episodes, 8);
  auto reader = ResultsReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  EXPECT_EQ((*reader)->ModelSizes(*id).value(),
            (std::vector<std::pair<int64_t, int64_t>>{{1, 6}, {3, 5}}));
  ASSERT_TRUE(s.DropModels({3, 2}).ok());
  EXPECT_EQ((*reader)->ModelSizes(*id).value(), (std::vector<std::pair<int64_t, int64_t>>{{1, 6}}));
  s.SetWriteFaultsForTesting([](std::string_view op) { return op == "put model"; });
  EXPECT_FALSE(s.PutModel(2, 10, "x", 4.0).ok());
  EXPECT_FALSE(s.Model(2)->has_value());
}

// The one formula of a job's score: a reward objective over 100 episodes is Results()'
// final_ma100 to the bit (summed in its order), and what the coordinator reads alone
// (FinalScores, ObjectiveValue) is what Results() gives; steps, a window and a program's
// metric average what they say; eval is the last evaluation.
TEST(StoreTest, TheObjectivesFormulaGivesResultsScoresToTheBit) {
  auto store = Store::Open(":memory:");
  ASSERT_TRUE(store.ok());
  Store& s = **store;
  NewSweep sweep = Sweep();
  Objective steps = ObjectiveOf(Objective::Kind::kSteps, "", true);
  steps.window = 10;
  Objective eval = ObjectiveOf(Objective::Kind::kEval);
  Objective distance = ObjectiveOf(Objective::Kind::kMetric, "distance", true);
  distance.window = 3;
  sweep.objectives = {Objective(), steps, eval, distance};
  ASSERT_TRUE(s.CreateSweep(sweep, Jobs(2)).ok());
  std::vector<EpisodeResult> rows = Rows(0, 150);
  for (EpisodeResult& r : rows) {
    r.total_reward = -100.0 - 0.1 * r.episode - 1e-9 * (r.episode % 7);
    r.steps = 100 + r.episode;
    r.metrics = {{"distance", 0.5 * static_cast<double>(r.episode)}};
  }
  rows[120].eval_reward = -130.25;
  rows[60].eval_reward = -150.5;
  ASSERT_TRUE(s.Begin().ok());
  ASSERT_TRUE(s.InsertEpisodes(1, rows).ok());
  ASSERT_TRUE(s.Commit().ok());
  const std::vector<JobResult> results = *s.Results(1);
  ASSERT_EQ(results[0].scores.size(), 4u);
  EXPECT_EQ(results[0].scores[0], results[0].final_moving_average);  // bit for bit
  EXPECT_EQ(results[0].scores[1], (240.0 + 249.0) / 2);              // steps of the last 10
  EXPECT_EQ(results[0].scores[2], -130.25);
  EXPECT_EQ(results[0].scores[3], 0.5 * 148);  // 147, 148, 149
  EXPECT_EQ(*s.FinalScores(1, sweep.objectives), results[0].scores);
  // Reward over 100 and eval alone: read as Results() reads them, to the same bits.
  EXPECT_EQ(*s.FinalScores(1, {Objective(), eval}),
            (std::vector<double>{results[0].final_moving_average, results[0].last_eval}));
  ASSERT_EQ(results[1].scores.size(), 4u);  // no episodes: no score
  for (const double v : results[1].scores) EXPECT_TRUE(std::isnan(v));
  EXPECT_EQ(s.Objectives(1)->at(1), steps);
  EXPECT_EQ(s.Objectives(1)->at(3), distance);
  // Before episode 100, over 50: what a rung at 100 ranks.
  EXPECT_EQ(**s.ObjectiveValue(1, 100, steps, 50), (150.0 + 199.0) / 2);
  EXPECT_EQ(**s.ObjectiveValue(1, 100, eval, 1), -150.5);
  EXPECT_FALSE(s.ObjectiveValue(1, 60, eval, 1)->has_value());
  EXPECT_FALSE(s.ObjectiveValue(2, 100, Objective(), 100)->has_value());
  // `results --metric`: another objective instead, by the same formula.
  const std::vector<JobResult> by_steps = *s.Results(1, {}, steps);
  ASSERT_EQ(by_steps[0].scores.size(), 1u);
  EXPECT_EQ(by_steps[0].scores[0], results[0].scores[1]);
}

TEST(StoreTest, PausedAndStoppedJobsAreCountedAndStoppedOnesCountOnlyWhatTheyRan) {
  auto store = Store::Open(":memory:");
  ASSERT_TRUE(store.ok());
  Store& s = **store;
  auto id = s.CreateSweep(Sweep(), Jobs(3));
  ASSERT_TRUE(id.ok());
  ASSERT_TRUE(s.Begin().ok());
  ASSERT_TRUE(s.InsertEpisodes(1, Rows(0, 4)).ok());
  ASSERT_TRUE(s.InsertEpisodes(2, Rows(0, 4)).ok());
  ASSERT_TRUE(s.Commit().ok());
  ASSERT_TRUE(s.PutCheckpoint(1, 4, "state", 1.0).ok());
  ASSERT_TRUE(s.PutCheckpoint(2, 4, "state", 1.0).ok());
  ASSERT_TRUE(s.MarkPaused(1, 1).ok());
  ASSERT_TRUE(s.MarkStopped(2, 1, "ranked 2 of 2", 2.0).ok());
  auto counts = s.Counts(*id);
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ(counts->front().paused, 1);
  EXPECT_EQ(counts->front().stopped, 1);
  EXPECT_EQ(counts->front().queued, 1);
  EXPECT_EQ(counts->front().episodes_total, 10 + 4 + 10);  // job 2 stopped after 4
  // A cancelled job counts whole: the plan was its every episode, and progress is the share of
  // it that ran (a cancelled sweep is not 100% done); its checkpoint stays, to resume from.
  ASSERT_TRUE(s.PutCheckpoint(3, 2, "state", 3.0).ok());
  ASSERT_TRUE(s.MarkFinished(3, JobStatus::kCancelled, "", 3.0).ok());
  EXPECT_EQ(s.Counts(*id)->front().episodes_total, 10 + 4 + 10);
  EXPECT_TRUE(s.GetCheckpoint(3)->has_value());
  ASSERT_TRUE(s.MarkQueued(3, 1).ok());
  // A paused job keeps its checkpoint and is still to run; a stopped one does not.
  EXPECT_TRUE(s.GetCheckpoint(1)->has_value());
  EXPECT_FALSE(s.GetCheckpoint(2)->has_value());
  auto unfinished = s.UnfinishedJobs();
  ASSERT_EQ(unfinished->size(), 2u);
  EXPECT_EQ((*unfinished)[0].status, JobStatus::kPaused);
  auto results = s.Results(*id);
  EXPECT_EQ((*results)[1].status, JobStatus::kStopped);
  EXPECT_EQ((*results)[1].error, "ranked 2 of 2");
  auto jobs = s.SweepJobs(*id);
  ASSERT_EQ(jobs->size(), 3u);
  EXPECT_EQ((*jobs)[1].status, JobStatus::kStopped);
  EXPECT_EQ((*jobs)[1].episodes, 4);
  // Rows(0, 4): rewards -100 .. -103.
  EXPECT_EQ(*s.ObjectiveValue(1, 4, Objective(), 2).value(), -102.5);
  EXPECT_FALSE(s.ObjectiveValue(1, 8, Objective(), 4)->has_value());
  const Objective eval = ObjectiveOf(Objective::Kind::kEval);
  EXPECT_FALSE(s.ObjectiveValue(1, 4, eval, 1)->has_value());
  // Evaluations at episodes 1 and 3 of job 3: the last before each episode.
  std::vector<EpisodeResult> evaluated = Rows(0, 4);
  evaluated[1].eval_reward = -150;
  evaluated[3].eval_reward = -120;
  ASSERT_TRUE(s.Begin().ok());
  ASSERT_TRUE(s.InsertEpisodes(3, evaluated).ok());
  ASSERT_TRUE(s.Commit().ok());
  EXPECT_FALSE(s.ObjectiveValue(3, 1, eval, 1)->has_value());
  EXPECT_EQ(*s.ObjectiveValue(3, 3, eval, 1).value(), -150);
  EXPECT_EQ(*s.ObjectiveValue(3, 4, eval, 1).value(), -120);
  // The sweep is done only once no job is paused either.
  ASSERT_TRUE(s.MarkFinished(3, JobStatus::kDone, "", 3.0).ok());
  EXPECT_EQ(s.SweepJobs(*id)->size(), 3u);
  ASSERT_TRUE(s.MarkStopped(1, 1, "late", 4.0).ok());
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

// Status reads each sweep's counts from job_counts, which triggers keep in step with every job
// write. After every kind of write, they are what counting the jobs themselves gives: the
// same file with the table taken away, read-only (the path a file made before it takes), and
// that file opened for writing again (its jobs counted into a new table).
TEST(StoreTest, TheJobCountsTableCountsWhatTheJobsSay) {
  test::TempDir dir;
  const std::string path = (dir.path() / "c.db").string();
  std::vector<SweepCounts> fast;
  {
    auto store = Store::Open(path);
    ASSERT_TRUE(store.ok()) << store.status().message();
    Store& s = **store;
    NewSweep search = Sweep("name: search");
    search.planned_jobs = 9;  // 3 stored, 6 still to come
    const int64_t a = *s.CreateSweep(Sweep(), Jobs(6));
    const int64_t b = *s.CreateSweep(search, Jobs(3));
    const int64_t c = *s.CreateSweep(Sweep("name: cancelled"), Jobs(4));
    ASSERT_TRUE(s.MarkRunning(1, "w", 1, 1).ok());
    ASSERT_TRUE(s.InsertEpisodes(1, Rows(0, 10)).ok());
    ASSERT_TRUE(s.MarkFinished(1, JobStatus::kDone, "", 2).ok());
    ASSERT_TRUE(s.MarkRunning(2, "w", 1, 1).ok());
    ASSERT_TRUE(s.InsertEpisodes(2, Rows(0, 3)).ok());
    ASSERT_TRUE(s.MarkFinished(2, JobStatus::kFailed, "boom", 2).ok());
    ASSERT_TRUE(s.MarkRunning(3, "w", 1, 1).ok());
    ASSERT_TRUE(s.InsertEpisodes(3, Rows(0, 4)).ok());
    ASSERT_TRUE(s.MarkQueued(3, 1).ok());  // interrupted, to resume
    ASSERT_TRUE(s.MarkRunning(4, "w", 1, 1).ok());
    ASSERT_TRUE(s.InsertEpisodes(4, Rows(0, 5)).ok());
    ASSERT_TRUE(s.MarkStopped(4, 1, "rung", 3).ok());
    ASSERT_TRUE(s.MarkRunning(5, "w", 1, 1).ok());
    ASSERT_TRUE(s.InsertEpisodes(5, Rows(0, 2)).ok());
    ASSERT_TRUE(s.MarkPaused(5, 1).ok());
    ASSERT_TRUE(s.MarkRunning(7, "w", 1, 1).ok());  // sweep b's first: running
    ASSERT_TRUE(s.InsertEpisodes(7, Rows(0, 6)).ok());
    ASSERT_TRUE(s.MarkRunning(10, "w", 1, 1).ok());
    ASSERT_TRUE(s.InsertEpisodes(10, Rows(0, 1)).ok());
    ASSERT_TRUE(s.MarkFinished(10, JobStatus::kCancelled, "", 3).ok());
    ASSERT_TRUE(s.Begin().ok());
    ASSERT_TRUE(s.MarkSweepCancelled(c).ok());
    ASSERT_TRUE(s.CancelQueued(c, 4).ok());
    ASSERT_TRUE(s.Commit().ok());
    ASSERT_TRUE(s.RetryFailed(a, {}, 5).ok());  // job 2 queued again from episode 0
    ASSERT_TRUE(s.MarkRunning(2, "w", 2, 6).ok());
    ASSERT_TRUE(s.InsertEpisodes(2, Rows(0, 7)).ok());
    ASSERT_TRUE(s.MarkFinished(2, JobStatus::kFailed, "boom again", 7).ok());
    auto counts = s.Counts(0);
    ASSERT_TRUE(counts.ok()) << counts.status().message();
    fast = *counts;
    ASSERT_EQ(fast.size(), 3u);
    EXPECT_EQ(fast[0].sweep_id, a);
    EXPECT_EQ(fast[0].done, 1);
    EXPECT_EQ(fast[0].failed, 1);
    EXPECT_EQ(fast[0].failed_unrun, 3);
    EXPECT_EQ(fast[0].interrupted, 1);
    EXPECT_EQ(fast[0].queued, 2);  // job 3, interrupted, and job 6
    EXPECT_EQ(fast[0].stopped, 1);
    EXPECT_EQ(fast[0].paused, 1);
    EXPECT_EQ(fast[0].episodes_stored, 10 + 7 + 4 + 5 + 2);
    EXPECT_EQ(fast[1].sweep_id, b);
    EXPECT_EQ(fast[1].to_propose, 6);
    EXPECT_EQ(fast[1].running, 1);
    EXPECT_EQ(fast[2].cancelled, 4);
  }
  const std::string old = (dir.path() / "old.db").string();
  std::filesystem::copy_file(path, old);
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(old.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "DROP TRIGGER job_counts_update; DROP TRIGGER job_counts_delete; "
                           "DROP TABLE job_counts; PRAGMA user_version = 5;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  const auto same = [&fast](const std::vector<SweepCounts>& slow, const std::string& how) {
    ASSERT_EQ(slow.size(), fast.size()) << how;
    for (size_t i = 0; i < slow.size(); ++i) {
      const SweepCounts &f = fast[i], &c = slow[i];
      EXPECT_EQ(c.sweep_id, f.sweep_id) << how;
      EXPECT_EQ(c.name, f.name) << how;
      EXPECT_EQ(std::vector<int64_t>({c.queued, c.running, c.done, c.failed, c.cancelled, c.paused,
                                      c.stopped, c.to_propose, c.episodes_stored, c.episodes_total,
                                      c.failed_unrun, c.interrupted}),
                std::vector<int64_t>({f.queued, f.running, f.done, f.failed, f.cancelled, f.paused,
                                      f.stopped, f.to_propose, f.episodes_stored, f.episodes_total,
                                      f.failed_unrun, f.interrupted}))
          << how << ", sweep " << c.sweep_id;
    }
  };
  {
    auto reader = ResultsReader::Open(old);
    ASSERT_TRUE(reader.ok()) << reader.status().message();
    same(*(*reader)->Counts(0), "counted from the jobs");
  }
  auto reopened = Store::Open(old);
  ASSERT_TRUE(reopened.ok()) << reopened.status().message();
  same(*(*reopened)->Counts(0), "counted into a new table");
}

// Rows with rewards that do not sum exactly in any order, and evaluations now and then.
std::vector<EpisodeResult> OddRows(int from, int to) {
  std::vector<EpisodeResult> rows = Rows(from, to);
  for (EpisodeResult& r : rows) {
    r.total_reward = -100.0 - 0.1 * r.episode - 1.0 / (3.0 + r.episode);
    r.seconds = 0.001 + 1e-7 * r.episode;
    if (r.episode % 7 == 3) r.eval_reward = -90.0 - 0.01 * r.episode;
  }
  return rows;
}

// Results' figures of every job of sweep `sweep` in the file at `path`, as numbers to compare
// exactly (NaN as a marker).
std::vector<std::vector<double>> Figures(const std::string& path, int64_t sweep) {
  auto reader = ResultsReader::Open(path);
  EXPECT_TRUE(reader.ok()) << reader.status().message();
  std::vector<std::vector<double>> out;
  if (!reader.ok()) return out;
  auto results = (*reader)->Results(sweep);
  EXPECT_TRUE(results.ok()) << results.status().message();
  const auto exact = [](double x) { return std::isnan(x) ? -1e300 : x; };
  for (const JobResult& r : *results) {
    out.push_back({static_cast<double>(r.job_id), exact(r.final_moving_average),
                   exact(r.best_reward), exact(r.seconds), exact(r.last_eval),
                   static_cast<double>(r.episodes)});
  }
  return out;
}

TEST(StoreTest, AnEndedJobsResultsAreKeptOnItsRowAndAreWhatItsEpisodesGive) {
  test::TempDir dir;
  const std::string path = (dir.path() / "kept.db").string();
  {
    auto store = Store::Open(path);
    ASSERT_TRUE(store.ok()) << store.status().message();
    Store& s = **store;
    ASSERT_EQ(*s.CreateSweep(Sweep(), Jobs(6)), 1);
    const auto run = [&s](int64_t job, int episodes) {
      ASSERT_TRUE(s.MarkRunning(job, "w", 1, 1).ok());
      ASSERT_TRUE(s.InsertEpisodes(job, OddRows(0, episodes)).ok());
    };
    run(1, 250);  // done: more than 100 episodes, evaluations among them
    ASSERT_TRUE(s.MarkFinished(1, JobStatus::kDone, "", 2).ok());
    run(2, 40);
    ASSERT_TRUE(s.MarkPaused(2, 1).ok());
    run(3, 30);
    ASSERT_TRUE(s.MarkStopped(3, 1, "rung", 3).ok());
    run(4, 17);  // still running: nothing kept
    ASSERT_TRUE(s.MarkRunning(5, "w", 1, 1).ok());
    ASSERT_TRUE(s.MarkFinished(5, JobStatus::kFailed, "at once", 2).ok());  // no episode
    run(6, 120);
    ASSERT_TRUE(s.MarkFinished(6, JobStatus::kDone, "", 2).ok());
    ASSERT_TRUE(s.InsertEpisodes(6, OddRows(120, 130)).ok());  // stored after its end
  }
  EXPECT_EQ(QueryText(path, "SELECT group_concat(id) FROM jobs WHERE total_seconds IS NOT NULL"),
            "1,2,3,5");
  const auto kept = Figures(path, 1);
  ASSERT_EQ(kept.size(), 6u);
  EXPECT_EQ(kept[5][5], 130) << "job 6's late episodes are read";
  // The same file with nothing kept, as a version-6 file is: every figure from the episodes.
  const std::string old = (dir.path() / "old.db").string();
  std::filesystem::copy_file(path, old);
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(old.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "ALTER TABLE jobs DROP COLUMN last100_mean; ALTER TABLE jobs DROP "
                           "COLUMN best_reward; ALTER TABLE jobs DROP COLUMN total_seconds; "
                           "ALTER TABLE jobs DROP COLUMN last_eval; PRAGMA user_version = 6;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  EXPECT_EQ(Figures(old, 1), kept) << "kept figures differ from the episodes' (to the bit)";
  EXPECT_NE(kept[0][1], kept[0][2]);  // (the figures are not all one number)
  // A writer upgrades it: the columns come back, empty, and the figures stay.
  ASSERT_TRUE(Store::Open(old).ok());
  EXPECT_EQ(QueryText(old,
                      "SELECT COUNT(*) FROM pragma_table_info('jobs') WHERE name IN "
                      "('last100_mean', 'best_reward', 'total_seconds', 'last_eval')"),
            "4");
  EXPECT_EQ(QueryText(old, "SELECT COUNT(*) FROM jobs WHERE total_seconds IS NOT NULL"), "0");
  EXPECT_EQ(Figures(old, 1), kept);
}

// Every episode and metric of `path`, through the reader, as text to the bit.
std::string AllEpisodes(const std::string& path, int64_t jobs) {
  auto reader = ResultsReader::Open(path);
  EXPECT_TRUE(reader.ok()) << reader.status().message();
  if (!reader.ok()) return "";
  std::string out;
  for (int64_t job = 1; job <= jobs; ++job) {
    auto rows = (*reader)->Episodes(job);
    EXPECT_TRUE(rows.ok()) << rows.status().message();
    if (!rows.ok()) return "";
    for (const EpisodeResult& r : *rows) {
      out += fmt::format("{} {} {:a} {} {} {:a} {:a} {:a}", job, r.episode, r.total_reward, r.steps,
                         r.reached_goal, r.epsilon, r.seconds, r.eval_reward);
      auto metrics = r.metrics;  // a version-7 file gives them by name
      std::sort(metrics.begin(), metrics.end());
      for (const auto& [name, value] : metrics) out += fmt::format(" {}={:a}", name, value);
      out += "\n";
    }
  }
  return out;
}

// A version-7 file (episodes and their metrics a row each) is read as it is, and rewritten as
// blocks, in one transaction, by the first writer to open it: the same episodes, to the bit.
TEST(StoreTest, AVersionSevenFilesEpisodeRowsBecomeBlocksWithEveryValueAsItWas) {
  test::TempDir dir;
  const std::string path = (dir.path() / "v7.db").string();
  {
    auto store = Store::Open(path);
    ASSERT_TRUE(store.ok());
    Store& s = **store;
    ASSERT_TRUE(s.CreateSweep(Sweep(), Jobs(3)).ok());
    std::vector<EpisodeResult> rows = OddRows(0, 300);
    for (EpisodeResult& r : rows) {
      if (r.episode % 3 == 0)
        r.metrics = {{"loss", 1.0 / (r.episode + 1)}, {"kl", -0.1 * r.episode - 1}};
    }
    ASSERT_TRUE(s.Begin().ok());
    ASSERT_TRUE(s.InsertEpisodes(1, rows).ok());
    ASSERT_TRUE(
        s.InsertEpisodes(2, std::vector<EpisodeResult>(rows.begin(), rows.begin() + 40)).ok());
    ASSERT_TRUE(
        s.InsertEpisodes(2, std::vector<EpisodeResult>(rows.begin() + 200, rows.end())).ok());
    ASSERT_TRUE(s.Commit().ok());
    ASSERT_TRUE(s.MarkFinished(1, JobStatus::kDone, "", 2).ok());
  }
  const std::string expected = AllEpisodes(path, 3);
  const auto figures = Figures(path, 1);
  ASSERT_EQ(std::count(expected.begin(), expected.end(), '\n'), 300 + 40 + 100);
  // The tables of version 7, filled from the views, in place of the blocks.
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    char* err = nullptr;
    ASSERT_EQ(sqlite3_exec(db, R"sql(
PRAGMA legacy_alter_table = ON;
CREATE TABLE e7 (job_id INTEGER NOT NULL REFERENCES jobs(id), episode INTEGER NOT NULL,
  total_reward REAL NOT NULL, steps INTEGER NOT NULL, reached_goal INTEGER NOT NULL,
  epsilon REAL, seconds REAL NOT NULL, eval_reward REAL, PRIMARY KEY (job_id, episode))
  WITHOUT ROWID;
INSERT INTO e7 SELECT * FROM episodes;
CREATE TABLE m7 (job_id INTEGER NOT NULL, episode INTEGER NOT NULL, name TEXT NOT NULL,
  value REAL NOT NULL, PRIMARY KEY (job_id, episode, name)) WITHOUT ROWID;
INSERT INTO m7 SELECT * FROM episode_metrics;
DROP VIEW episodes; DROP VIEW episode_metrics; DROP TABLE episode_blocks;
ALTER TABLE e7 RENAME TO episodes; ALTER TABLE m7 RENAME TO episode_metrics;
PRAGMA user_version = 7;
)sql",
                           nullptr, nullptr, &err),
              SQLITE_OK)
        << err;
    sqlite3_close(db);
  }
  EXPECT_EQ(QueryText(path, "SELECT type FROM sqlite_master WHERE name = 'episodes'"), "table");
  EXPECT_EQ(AllEpisodes(path, 3), expected) << "read as it is";
  EXPECT_EQ(Figures(path, 1), figures);
  EXPECT_EQ(QueryText(path, "PRAGMA user_version"), "7");
  {
    auto upgraded = Store::Open(path);
    ASSERT_TRUE(upgraded.ok()) << upgraded.status().message();
  }
  EXPECT_EQ(QueryText(path, "PRAGMA user_version"), std::to_string(kSchemaVersion));
  EXPECT_EQ(QueryText(path,
                      "SELECT group_concat(type || ' ' || name, ', ') FROM (SELECT type, name FROM "
                      "sqlite_master WHERE name LIKE 'episode%' ORDER BY name)"),
            "table episode_blocks, view episode_metrics, view episodes");
  // Job 2's gap stays a gap: two runs, in blocks of at most the bound.
  EXPECT_EQ(QueryText(path,
                      "SELECT group_concat(first_episode || '+' || episodes) FROM episode_blocks "
                      "WHERE job_id = 2"),
            "0+40,200+100");
  EXPECT_EQ(AllEpisodes(path, 3), expected) << "rewritten as blocks";
  EXPECT_EQ(Figures(path, 1), figures);
}

}  // namespace
}  // namespace mcsweep
