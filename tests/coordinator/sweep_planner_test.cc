// The sweep planner on its own, with no socket and no worker: an in-memory store, a JobTable and
// an injected clock, the jobs run by hand to their pauses. It submits, decides a scheduler's rung
// through the PausePolicy interface, applies a policy's outcome in order (the store first), waits
// when a read fails, and gives PBT's generations as its pauses.
#include "coordinator/sweep_planner.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common/model_retention.h"
#include "coordinator/pbt.h"
#include "tests/coordinator/test_algorithms.h"
#include "tests/testutil.h"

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

// Pruning a large sweep's models ranks the configurations that have a model kept, not every job
// of the sweep: 20,000 jobs, 3 of 20 configurations run, 3,000 jobs ranked; and it keeps what
// ranking every job keeps (the best 2 configurations' models).
TEST_F(SweepPlannerTest, PruningALargeSweepRanksOnlyTheConfigurationsWithModels) {
  auto submitted = planner_->Submit(R"(name: large
algorithm: qlearning
episodes: 1
repeats: 1000
models: {best: 2}
parameters:
  alpha: [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0]
)",
                                    "large.yaml", false, 100000);
  ASSERT_TRUE(submitted.ok()) << submitted.status().message();
  ASSERT_EQ(submitted->jobs, 20000);
  const int64_t sweep = submitted->sweep_id;
  std::vector<std::pair<std::string, std::string>> slots(3000, {"w", "w"});
  auto started = jobs_->Start(slots, now_);
  ASSERT_TRUE(started.ok());
  ASSERT_EQ(started->size(), 3000u);
  for (const Assignment& a : *started) {
    const int64_t job = a.message.job_id();
    std::vector<EpisodeResult> rows(1);
    rows[0].total_reward = static_cast<double>((job - 1) / 1000);  // configuration 2 best
    rows[0].steps = 10;
    ASSERT_TRUE(store_->Begin().ok());
    auto n = store_->InsertEpisodes(job, rows);
    ASSERT_TRUE(n.ok());
    ASSERT_TRUE(store_->Commit().ok());
    jobs_->EpisodesStored(job, *n);
    jobs_->Finished(job, 1, false, 0, "model of " + std::to_string(job));
  }
  ASSERT_TRUE(jobs_->Flush(now_).ok());
  for (int i = 0; i < 3000; ++i) planner_->ModelStored(sweep, 10);
  // What ranking every job of the sweep drops.
  auto all = store_->Results(sweep);
  ASSERT_TRUE(all.ok());
  const std::vector<int64_t> whole =
      ModelsToDrop(*all, planner_->PlanOf(sweep).models, planner_->PlanOf(sweep).objective);
  planner_->Round();
  EXPECT_EQ(planner_->last_ranked(), 3000) << "the 3 configurations with models, not 20,000";
  auto kept = store_->ModelSizes(sweep);
  ASSERT_TRUE(kept.ok());
  ASSERT_EQ(kept->size(), 2000u);
  EXPECT_EQ(kept->front().first, 1001) << "configuration 0's dropped";
  EXPECT_EQ(kept->back().first, 3000);
  ASSERT_EQ(whole.size(), 1000u);
  EXPECT_EQ(whole.front(), 1);
  EXPECT_EQ(whole.back(), 1000);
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

// ---- A search's extras: its budget, the sweep it starts from, its limits changed

// A TPE search of alpha, 6 configurations in batches of 2 (random for the first 2), with `extra`.
std::string Search(const std::string& extra) {
  return "name: search\nalgorithm: qlearning\nepisodes: 4\nmethod: tpe\ncount: 6\nseed: 3\n"
         "parameters:\n  alpha: {uniform: [0.1, 0.6]}\ntpe: {batch: 2, startup: 2}\nmodels: "
         "none\n" +
         extra;
}

TEST_F(SweepPlannerTest, ABudgetEndsTheSearchBeforeItsNextBatchAndSaysWhy) {
  // Not spent: the next batch comes.
  auto go_on = planner_->Submit(Search("budget: {target: 0}\n"), "s.yaml", false, 100);
  ASSERT_TRUE(go_on.ok()) << go_on.status().message();
  RunAllTo(4, 0, [](int64_t) { return -10.0; });
  planner_->Round();
  EXPECT_EQ(jobs_->queued(), 2u);
  ASSERT_TRUE((*store_->SweepJobs(go_on->sweep_id)).size() == 4);
  RunAllTo(4, 0, [](int64_t) { return -10.0; });
  planner_->Round();
  EXPECT_EQ(jobs_->queued(), 2u);  // the third batch

  // Reached: a configuration scores -3 against a target of -5. Nothing more is proposed, the
  // sweep plans what it has and is done, and says why.
  auto reached = planner_->Submit(Search("budget: {target: -5}\n"), "t.yaml", false, 100);
  ASSERT_TRUE(reached.ok());
  const auto ids = [&](int64_t sweep) { return (*store_->SweepJobs(sweep)).size(); };
  ASSERT_EQ(ids(reached->sweep_id), 2u);
  RunAllTo(4, 0, [](int64_t job) { return job % 2 == 0 ? -3.0 : -50.0; });  // every queued one
  planner_->Round();
  EXPECT_EQ(ids(reached->sweep_id), 2u);
  const SweepCounts c = (*store_->Counts(reached->sweep_id))[0];
  EXPECT_EQ(c.to_propose, 0);
  EXPECT_EQ(c.done, 2);
  EXPECT_EQ((*store_->GetSweep(reached->sweep_id)).status, SweepStatus::kDone);
  EXPECT_EQ(c.search_end, "a configuration scored -3, reaching the target (>= -5)");
  // The first search went on to its last batch meanwhile; it never had a search end.
  EXPECT_EQ((*store_->Counts(go_on->sweep_id))[0].search_end, "");
  auto extended = planner_->Extend(reached->sweep_id, 10, 100);
  ASSERT_FALSE(extended.ok());
  EXPECT_NE(extended.status().message().find("its budget ended the search"), std::string::npos);
}

TEST_F(SweepPlannerTest, TooManyFailedJobsEndTheSearch) {
  auto sweep = planner_->Submit(Search("budget: {max_failed: 2}\n"), "s.yaml", false, 100);
  ASSERT_TRUE(sweep.ok());
  const std::vector<std::pair<std::string, std::string>> slots(2, {"w", "w"});
  // One failure in the first batch: the second comes; two in all: no third.
  for (int batch = 0; batch < 2; ++batch) {
    auto started = jobs_->Start(slots, now_);
    ASSERT_TRUE(started.ok());
    ASSERT_EQ(started->size(), 2u);
    jobs_->Failed(started->at(0).message.job_id(), "diverged", /*may_retry=*/false);
    jobs_->Finished(started->at(1).message.job_id(), 0, false);
    ASSERT_TRUE(jobs_->Flush(now_).ok());
    planner_->Round();
    EXPECT_EQ(jobs_->queued(), batch == 0 ? 2u : 0u) << batch;
  }
  EXPECT_EQ((*store_->Counts(sweep->sweep_id))[0].search_end,
            "2 jobs failed (budget.max_failed: 2)");
}

TEST_F(SweepPlannerTest, ATimeBudgetIsSpentSecondsAfterTheSubmit) {
  auto sweep = planner_->Submit(Search("budget: {seconds: 30}\n"), "s.yaml", false, 100);
  ASSERT_TRUE(sweep.ok());
  now_ += 29;
  RunAllTo(4, 0, [](int64_t) { return -10.0; });
  planner_->Round();
  EXPECT_EQ(jobs_->queued(), 2u);  // 29 s in: the second batch
  now_ += 2;
  RunAllTo(4, 0, [](int64_t) { return -10.0; });
  planner_->Round();
  EXPECT_EQ(jobs_->queued(), 0u);
  EXPECT_EQ((*store_->Counts(sweep->sweep_id))[0].search_end,
            "31 s since its submit (budget.seconds: 30)");
}

TEST_F(SweepPlannerTest, ASearchStartsFromAnEarlierSweepKeptInItsOwnDatabase) {
  test::TempDir dir;
  const std::string old_db = (dir.path() / "old.db").string();
  {
    // The earlier sweep: alpha 0.2, 0.4, 0.9 (outside the new range) and 0.3 (never run).
    auto old = Store::Open(old_db);
    ASSERT_TRUE(old.ok());
    std::vector<JobSpec> jobs;
    for (const double alpha : {0.2, 0.4, 0.9, 0.3}) {
      ParamSet set = *ResolveParams("qlearning", algorithms_.at("qlearning"), {{"alpha", alpha}});
      jobs.push_back({set, 0});
    }
    NewSweep sweep;
    sweep.name = "old";
    sweep.algorithm = "qlearning";
    sweep.spec_text = "x";
    sweep.episodes_per_job = 4;
    QueuedJobs created;
    ASSERT_TRUE((*old)->CreateSweep(sweep, jobs, &created).ok());
    for (size_t i = 0; i < 3; ++i) {
      std::vector<EpisodeResult> rows(4);
      for (int e = 0; e < 4; ++e) {
        rows[e].episode = e;
        rows[e].total_reward = -10.0 * static_cast<double>(i + 1);
        rows[e].steps = 10;
      }
      ASSERT_TRUE((*old)->InsertEpisodes(created.ids[i], rows).ok());
      ASSERT_TRUE((*old)->MarkFinished(created.ids[i], JobStatus::kDone, "", 0).ok());
    }
  }
  const std::string file = Search("start_from: {db: " + old_db + ", sweep: 1}\n");
  auto sweep = planner_->Submit(file, "s.yaml", false, 100);
  ASSERT_TRUE(sweep.ok()) << sweep.status().message();
  EXPECT_EQ(sweep->warm_trials, 2);
  EXPECT_EQ(sweep->warm_skipped, 1);
  EXPECT_NE(sweep->skip_note.find("alpha 0.9 is outside"), std::string::npos) << sweep->skip_note;
  auto warm = store_->WarmTrials(sweep->sweep_id);
  ASSERT_TRUE(warm.ok());
  ASSERT_EQ(warm->size(), 2u);
  EXPECT_EQ(warm->at(0).scores, std::vector<double>{-10});
  EXPECT_EQ(warm->at(1).scores, std::vector<double>{-20});

  // Its first batch learns from them: with 2 scored and startup 2, from the model.
  auto spec = ParseSweepSpec(file, "s.yaml", algorithms_);
  ASSERT_TRUE(spec.ok());
  std::vector<TpeTrial> history;
  for (const WarmTrial& t : *warm)
    history.push_back(*TrialOf(*spec, algorithms_.at("qlearning"), t));
  const auto expected = [&](int64_t batch) {
    std::vector<std::string> out;
    for (const JobSpec& j : *ExpandTpeBatch(*spec, "s.yaml", algorithms_, history, batch)) {
      out.push_back(j.params.ToJson());
    }
    return out;
  };
  const auto stored = [&](size_t from) {
    std::vector<std::string> out;
    const auto jobs = *store_->SweepJobs(sweep->sweep_id);
    for (size_t i = from; i < jobs.size(); ++i) out.push_back(jobs[i].params_json);
    return out;
  };
  EXPECT_EQ(stored(0), expected(0));
  EXPECT_NE(expected(0), [&] {
    std::vector<std::string> out;
    for (const JobSpec& j : *ExpandTpeBatch(*spec, "s.yaml", algorithms_, {}, 0)) {
      out.push_back(j.params.ToJson());
    }
    return out;
  }());
  // The earlier database gone, and the planner restarted on its store: the next batch learns
  // from what was kept, then from its own.
  std::filesystem::remove(old_db);
  RunAllTo(4, 0, [](int64_t job) { return -1.0 * job; });
  planner_ = std::make_unique<SweepPlanner>(*store_, *jobs_, algorithms_,
                                            PlannerOptions{nullptr, 0}, [this] { return now_; });
  ASSERT_TRUE(planner_->Recover().ok());
  planner_->Round();
  for (const JobResult& r : *store_->Results(sweep->sweep_id)) {
    history.push_back(*TrialOf(*spec, algorithms_.at("qlearning"), {r.params_json, r.scores}));
  }
  EXPECT_EQ(stored(2), expected(1));
  // The same file submitted again is the same sweep: the missing database is not read.
  auto again = planner_->Submit(file, "s.yaml", false, 100);
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_TRUE(again->existing);
}

TEST_F(SweepPlannerTest, AStartFromThatCannotBeReadIsRefusedAndNothingIsStored) {
  test::TempDir dir;
  const std::string missing = (dir.path() / "none.db").string();
  auto bad = planner_->Submit(Search("start_from: {db: " + missing + ", sweep: 1}\n"), "s.yaml",
                              false, 100);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("s.yaml: start_from.db: cannot read it"), std::string::npos)
      << bad.status().message();
  {
    auto empty = Store::Open(missing);  // a database of ours, without that sweep
    ASSERT_TRUE(empty.ok());
  }
  bad = planner_->Submit(Search("start_from: {db: " + missing + ", sweep: 7}\n"), "s.yaml", false,
                         100);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("s.yaml: start_from.sweep: no sweep 7 in"),
            std::string::npos)
      << bad.status().message();
  EXPECT_TRUE((*store_->Counts(0)).empty());
  EXPECT_EQ(jobs_->queued(), 0u);
}

TEST_F(SweepPlannerTest, UpdateChangesTheLimitInItsFileAndTheNextDispatch) {
  const std::string file =
      "name: r\nalgorithm: qlearning\nepisodes: 4\nmethod: random\ncount: 5\nseed: 2\n"
      "parameters:\n  alpha: {uniform: [0.1, 0.6]}\n";
  auto sweep = planner_->Submit(file, "r.yaml", false, 100);
  ASSERT_TRUE(sweep.ok());
  const std::vector<std::pair<std::string, std::string>> slots(4, {"w", "w"});
  auto updated = planner_->Update(sweep->sweep_id, 1, std::nullopt, 100);
  ASSERT_TRUE(updated.ok()) << updated.status().message();
  EXPECT_EQ(updated->changes, std::vector<std::string>{"max_concurrent: none -> 1"});
  EXPECT_NE((*store_->GetSweep(sweep->sweep_id)).spec_text.find("max_concurrent: 1"),
            std::string::npos);
  EXPECT_EQ((*jobs_->Start(slots, now_)).size(), 1u);
  EXPECT_EQ((*jobs_->Start(slots, now_)).size(), 0u);  // one runs: none more
  EXPECT_EQ(jobs_->RunningIn(sweep->sweep_id), 1);
  // Its identity is the file's: submitted again, the same sweep.
  EXPECT_TRUE((*planner_->Submit(file, "r.yaml", false, 100)).existing);
  // A restart reads the limit back from its file, the running job leased and counted.
  JobTable restarted(*store_, 3);
  ASSERT_TRUE(restarted.Load(now_ + 60).ok());
  SweepPlanner again(*store_, restarted, algorithms_, PlannerOptions{nullptr, 0},
                     [this] { return now_; });
  ASSERT_TRUE(again.Recover().ok());
  EXPECT_EQ(restarted.RunningIn(sweep->sweep_id), 1);
  EXPECT_EQ((*restarted.Start(slots, now_)).size(), 0u);
  // Raised: three more start; the same value again changes nothing.
  updated = planner_->Update(sweep->sweep_id, 4, std::nullopt, 100);
  ASSERT_TRUE(updated.ok());
  EXPECT_EQ(updated->changes, std::vector<std::string>{"max_concurrent: 1 -> 4"});
  EXPECT_EQ((*jobs_->Start(slots, now_)).size(), 3u);
  EXPECT_TRUE((*planner_->Update(sweep->sweep_id, 4, std::nullopt, 100)).changes.empty());
  // Refused: a limit out of range, a count the sweep cannot take, an unknown sweep.
  EXPECT_EQ(planner_->Update(sweep->sweep_id, -1, std::nullopt, 100).status().code(),
            Status::Code::kInvalidArgument);
  EXPECT_NE(planner_->Update(sweep->sweep_id, std::nullopt, 3, 100)
                .status()
                .message()
                .find("expected at least its 5 configurations"),
            std::string::npos);
  EXPECT_EQ(planner_->Update(99, 2, std::nullopt, 100).status().code(), Status::Code::kNotFound);
}

}  // namespace
}  // namespace mcsweep
