// The sweep planner on its own, with no socket and no worker: an in-memory store, a JobTable and
// an injected clock, the jobs run by hand to their pauses. It submits, decides a scheduler's rung
// through the PausePolicy interface, applies a policy's outcome in order (the store first), waits
// when a read fails, and gives PBT's generations as its pauses.
#include "coordinator/sweep_planner.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "coordinator/pbt.h"
#include "tests/coordinator/test_algorithms.h"

namespace mcsweep {
namespace {

constexpr const char* kHalving = R"(name: halving
algorithm: qlearning
episodes: 9
parameters:
  alpha: [0.1, 0.2, 0.3]
scheduler:
  type: successive_halving
  eta: 3
  min_episodes: 3
models: none
)";

class SweepPlannerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = std::move(Store::Open(":memory:")).value();
    jobs_ = std::make_unique<JobTable>(*store_, 3);
    planner_ = std::make_unique<SweepPlanner>(*store_, *jobs_, algorithms_,
                                              PlannerOptions{nullptr, 0}, [this] { return now_; });
  }
  // Every queued job started, run to `episodes` with reward `reward(job)` each episode, and
  // reported paused at `rung`; the transitions written.
  void RunAllTo(int64_t episodes, int rung, const std::function<double(int64_t)>& reward) {
    auto started = jobs_->Start({{"w", "w"}, {"w", "w"}, {"w", "w"}, {"w", "w"}}, now_);
    ASSERT_TRUE(started.ok());
    for (const Assignment& a : *started) {
      const int64_t job = a.message.job_id();
      std::vector<EpisodeResult> rows(static_cast<size_t>(episodes));
      for (int64_t e = 0; e < episodes; ++e) {
        rows[e].episode = e;
        rows[e].total_reward = reward(job);
        rows[e].steps = 10;
      }
      ASSERT_TRUE(store_->Begin().ok());
      auto n = store_->InsertEpisodes(job, rows);
      ASSERT_TRUE(n.ok());
      ASSERT_TRUE(store_->Commit().ok());
      jobs_->EpisodesStored(job, *n);
      jobs_->Finished(job, episodes, false, rung);
    }
    ASSERT_TRUE(jobs_->Flush(now_).ok());
  }
  JobState StateOf(int64_t job) const { return jobs_->Find(job)->state; }

  AlgorithmParams algorithms_ = test::TestAlgorithms();
  std::unique_ptr<Store> store_;
  std::unique_ptr<JobTable> jobs_;
  std::unique_ptr<SweepPlanner> planner_;
  double now_ = 1000;
};

TEST_F(SweepPlannerTest, SubmitsOnceAndTheSameFileInOtherWordsIsTheSameSweep) {
  auto first = planner_->Submit(kHalving, "h.yaml", false, 100);
  ASSERT_TRUE(first.ok()) << first.status().message();
  EXPECT_FALSE(first->existing);
  EXPECT_EQ(first->jobs, 3);
  EXPECT_EQ(jobs_->queued(), 3u);
  auto again = planner_->Submit(std::string("# a comment\n") + kHalving, "h.yaml", false, 100);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->existing);
  EXPECT_EQ(again->sweep_id, first->sweep_id);
  EXPECT_EQ(jobs_->queued(), 3u);  // nothing new queued
  auto bad =
      planner_->Submit("name: x\nalgorithm: qlearning\nepisodes: -1\n", "bad.yaml", false, 100);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("bad.yaml"), std::string::npos);
}

TEST_F(SweepPlannerTest, DecidesAFullRungThroughTheSweepsPausePolicy) {
  auto sweep = planner_->Submit(kHalving, "h.yaml", false, 100);
  ASSERT_TRUE(sweep.ok());
  const PausePolicy* pauses = planner_->PausesOf(sweep->sweep_id);
  ASSERT_NE(pauses, nullptr);
  EXPECT_EQ(pauses->NextPause("{}", 0), 3);
  // Job 2 scores best: -5 against -20 and -30.
  RunAllTo(3, 1, [](int64_t job) { return job == 2 ? -5.0 : -10.0 * job; });
  for (int64_t id = 1; id <= 3; ++id) ASSERT_EQ(StateOf(id), JobState::kPaused);
  planner_->Round();
  EXPECT_EQ(StateOf(2), JobState::kQueued);  // the top third goes on
  EXPECT_EQ(StateOf(1), JobState::kStopped);
  EXPECT_EQ(StateOf(3), JobState::kStopped);
  EXPECT_FALSE(jobs_->Find(1)->reason.empty());
}

// A policy of the test's: what it is asked, and what it answers.
class ScriptedPolicy : public PausePolicy {
 public:
  int RungOf(const std::string&, int64_t episodes) const override { return episodes == 3; }
  int64_t NextPause(const std::string&, int64_t done) const override { return done < 3 ? 3 : 0; }
  size_t objectives() const override { return 1; }
  const Objective& objective(size_t) const override { return objective_; }
  int64_t window() const override { return 3; }
  std::string Name() const override { return "scripted"; }
  StatusOr<PauseOutcome> DecidePaused(int64_t, const std::vector<SweepJob>& jobs,
                                      PauseReads& reads) override {
    ++calls;
    if (fail_reads > 0) {
      --fail_reads;
      return Status::Unavailable("the store is busy");
    }
    // It reads each paused job's metric through the planner.
    for (const SweepJob& j : jobs) {
      auto v = reads.Metric(j.id, j.episodes, 0);
      if (!v.ok()) return Status::Unavailable(v.status().message());
      seen.push_back(v->value_or(0));
    }
    return outcome;
  }

  Objective objective_;
  PauseOutcome outcome;
  int fail_reads = 0;
  int calls = 0;
  std::vector<double> seen;
};

TEST_F(SweepPlannerTest, AppliesAPolicysOutcomeAndDecidesAgainAfterAFailedRead) {
  auto sweep = planner_->Submit(kHalving, "h.yaml", false, 100);
  ASSERT_TRUE(sweep.ok());
  auto policy = std::make_unique<ScriptedPolicy>();
  ScriptedPolicy& scripted = *policy;
  planner_->PlanOf(sweep->sweep_id).pauses = std::move(policy);
  scripted.outcome.promote = {1};
  scripted.outcome.stop = {{2, 1, "scripted out"}};
  scripted.outcome.rerun = {{3, "lost its state"}};
  scripted.fail_reads = 1;
  RunAllTo(3, 1, [](int64_t job) { return -1.0 * job; });

  planner_->Round();  // the read fails: nothing decided, the sweep kept for later
  EXPECT_EQ(scripted.calls, 1);
  EXPECT_EQ(StateOf(1), JobState::kPaused);
  planner_->Round();
  EXPECT_EQ(scripted.calls, 2);
  // The metric it read: the mean reward over the window, oriented (reward is maximised).
  EXPECT_EQ(scripted.seen, (std::vector<double>{-1, -2, -3}));
  EXPECT_EQ(StateOf(1), JobState::kQueued);
  EXPECT_EQ(StateOf(2), JobState::kStopped);
  EXPECT_EQ(jobs_->Find(2)->reason, "scripted out");
  EXPECT_EQ(StateOf(3), JobState::kQueued);
  EXPECT_EQ(jobs_->queued(), 2u);
}

TEST(PbtPausesTest, ItsJobsPauseAtEveryGenerationBelowTheirEpisodes) {
  SweepSpec spec;
  spec.name = "p";
  spec.algorithm = "qlearning";
  spec.method = SweepSpec::Method::kPbt;
  spec.seeds = {1};
  PbtSpec p;
  p.population = 2;
  p.interval = 10;
  p.window = 4;
  spec.pbt = p;
  Pbt pbt(spec, test::TestAlgorithms().at("qlearning"), 35);
  const PausePolicy& pauses = pbt;
  EXPECT_EQ(pauses.RungOf("{}", 10), 1);
  EXPECT_EQ(pauses.RungOf("{}", 30), 3);
  EXPECT_EQ(pauses.RungOf("{}", 15), 0);
  EXPECT_EQ(pauses.RungOf("{}", 0), 0);
  EXPECT_EQ(pauses.RungOf("{}", 40), 0);  // past its episodes
  EXPECT_EQ(pauses.NextPause("{}", 0), 10);
  EXPECT_EQ(pauses.NextPause("{}", 10), 20);
  EXPECT_EQ(pauses.NextPause("{}", 29), 30);
  EXPECT_EQ(pauses.NextPause("{}", 30), 0);  // runs to the end
  EXPECT_EQ(pauses.window(), 4);
  EXPECT_EQ(pbt.Generations(), 3);
}

}  // namespace
}  // namespace mcsweep
