#include "coordinator/store.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/testutil.h"

namespace mcsweep {
namespace {

std::vector<JobSpec> Jobs(int n) {
  std::vector<JobSpec> jobs;
  const std::vector<ParamSpec> specs = {DoubleParam("alpha", 0.5, 0, 1, true, false, ""),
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

std::vector<EpisodeRow> Rows(int from, int to) {
  std::vector<EpisodeRow> rows;
  for (int e = from; e < to; ++e) {
    EpisodeRow r;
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

TEST(StoreTest, CreatesASweepWithQueuedJobsInOrder) {
  auto store = Store::Open(":memory:");
  ASSERT_TRUE(store.ok()) << store.status().message();
  std::vector<int64_t> ids;
  auto id = (*store)->CreateSweep(Sweep(), Jobs(3), &ids);
  ASSERT_TRUE(id.ok()) << id.status().message();
  auto jobs = (*store)->UnfinishedJobs();
  ASSERT_TRUE(jobs.ok());
  ASSERT_EQ(jobs->size(), 3u);
  EXPECT_EQ(ids, (std::vector<int64_t>{(*jobs)[0].id, (*jobs)[1].id, (*jobs)[2].id}));
  EXPECT_EQ((*jobs)[0].status, "queued");
  EXPECT_EQ((*jobs)[0].algorithm, "qlearning");
  EXPECT_EQ((*jobs)[2].seed, 2u);
  EXPECT_EQ((*jobs)[0].params_json, "{\"alpha\":0.1,\"episodes\":10}");
  auto counts = (*store)->Counts(*id);
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ((*counts)[0].queued, 3);
  EXPECT_EQ((*counts)[0].episodes_total, 30);
  EXPECT_EQ((*store)->Counts(99).status().code(), Status::Code::kNotFound);
}

TEST(StoreTest, EpisodesAreStoredOnceAndResendsAreIgnored) {
  auto store = Store::Open(":memory:");
  auto id = (*store)->CreateSweep(Sweep(), Jobs(1));
  const int64_t job = (*(*store)->UnfinishedJobs())[0].id;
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
  EXPECT_EQ((*(*store)->GetJob(job)).episodes, 10);
  auto results = (*store)->Results(*id);
  ASSERT_EQ(results->size(), 1u);
  EXPECT_DOUBLE_EQ((*results)[0].final_moving_average, -104.5);
  EXPECT_EQ((*results)[0].best_reward, -100.0);
}

TEST(StoreTest, RolledBackEpisodesAreNotStored) {
  auto store = Store::Open(":memory:");
  (*store)->CreateSweep(Sweep(), Jobs(1));
  const int64_t job = (*(*store)->UnfinishedJobs())[0].id;
  ASSERT_TRUE((*store)->Begin().ok());
  (*store)->InsertEpisodes(job, Rows(0, 5));
  (*store)->Rollback();
  EXPECT_EQ((*store)->Episodes(job)->size(), 0u);
  EXPECT_EQ((*(*store)->GetJob(job)).episodes, 0);
}

TEST(StoreTest, ReadersSeeCommittedRowsWhileTheWriterHoldsATransaction) {
  testing::TempDir dir;
  const std::string path = (dir.path() / "r.db").string();
  auto writer = Store::Open(path);
  ASSERT_TRUE(writer.ok());
  const int64_t sweep = *(*writer)->CreateSweep(Sweep(), Jobs(1));
  const int64_t job = (*(*writer)->UnfinishedJobs())[0].id;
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
  ASSERT_TRUE((*store)->MarkRunning(jobs[0].id, "w", 1, 5.0).ok());
  EXPECT_EQ((*(*store)->GetJob(jobs[0].id)).status, "running");
  EXPECT_EQ((*(*store)->GetJob(jobs[0].id)).attempts, 1);
  ASSERT_TRUE((*store)->MarkFinished(jobs[0].id, "done", "", 6.0).ok());
  ASSERT_TRUE((*store)->MarkFinished(jobs[1].id, "failed", "boom", 7.0).ok());
  auto c = (*(*store)->Counts(sweep))[0];
  EXPECT_EQ(c.done, 1);
  EXPECT_EQ(c.failed, 1);
  EXPECT_EQ((*(*store)->Results(sweep))[1].error, "boom");
  EXPECT_TRUE((*store)->UnfinishedJobs()->empty());
}

TEST(StoreTest, CancelQueuedLeavesRunningJobsToTheCaller) {
  auto store = Store::Open(":memory:");
  const int64_t sweep = *(*store)->CreateSweep(Sweep(), Jobs(3));
  auto jobs = *(*store)->UnfinishedJobs();
  (*store)->MarkRunning(jobs[0].id, "w", 1, 1.0);
  auto cancelled = (*store)->CancelQueued(sweep);
  ASSERT_TRUE(cancelled.ok());
  EXPECT_EQ(*cancelled, (std::vector<int64_t>{jobs[1].id, jobs[2].id}));
  EXPECT_EQ(*(*store)->RunningJobs(sweep), (std::vector<int64_t>{jobs[0].id}));
}

TEST(StoreTest, FindsASweepByItsExactSpecText) {
  auto store = Store::Open(":memory:");
  const int64_t a = *(*store)->CreateSweep(Sweep("name: a"), Jobs(1));
  EXPECT_EQ(*(*store)->FindSweepBySpec("name: a"), a);
  EXPECT_EQ(*(*store)->FindSweepBySpec("name: b"), 0);
  EXPECT_EQ(SpecHash("name: a"), SpecHash("name: a"));
  EXPECT_NE(SpecHash("name: a"), SpecHash("name: b"));
}

TEST(StoreTest, ReadOnlyOpenOfAMissingOrForeignFileFails) {
  testing::TempDir dir;
  EXPECT_FALSE(Store::Open((dir.path() / "none.db").string(), true).ok());
  std::ofstream((dir.path() / "junk.db").string()) << "not a database";
  EXPECT_FALSE(Store::Open((dir.path() / "junk.db").string(), true).ok());
}

}  // namespace
}  // namespace mcsweep
