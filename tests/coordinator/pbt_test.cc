// Population-based training's decisions on hand-made populations: who takes whose state, what
// its parameters become, that the same inputs decide the same, that a stored generation is not
// decided again, and that nothing is decided before every member waits. And the store's side:
// a generation's lineage, parameters and copied checkpoints in one transaction.
#include "coordinator/pbt.h"

#include <gtest/gtest.h>

#include <map>

#include "common/rng.h"
#include "coordinator/store.h"

namespace mcsweep {
namespace {

std::vector<ParamSpec> Params() {
  ParamSpec lr = DoubleParam("lr", 0.001, Interval::OpenClosed(0, 1), "");
  lr.can_change = true;
  ParamSpec gamma = DoubleParam("gamma", 0.99, Interval::Closed(0, 1), "");
  gamma.can_change = true;
  return {lr, gamma, IntParam("episodes", 100, 1, 1000, "")};
}

SweepSpec Spec(int64_t population, uint64_t seed = 3) {
  SweepSpec spec;
  spec.name = "p";
  spec.algorithm = "dqn";
  spec.method = SweepSpec::Method::kPbt;
  spec.seeds = {1, 2};
  spec.sampler_seed = seed;
  PbtSpec p;
  p.population = population;
  p.interval = 10;
  p.mutations = {{"lr", ParamDraw::kLogUniform, 1e-4, 1e-2, {}},
                 {"gamma", ParamDraw::kChoice, 0, 0, {0.9, 0.95, 0.99}}};
  spec.pbt = p;
  spec.count = population;
  return spec;
}

// `population` members x 2 seeds, each paused at episode 10 with state; member m scores
// scores[m] (both seeds).
struct Population {
  std::vector<Pbt::Job> jobs;
  std::map<int64_t, double> score;  // by job id
};
Population Paused(const std::vector<double>& scores, int64_t at = 10) {
  Population p;
  for (size_t m = 0; m < scores.size(); ++m) {
    for (int s = 0; s < 2; ++s) {
      Pbt::Job j;
      j.index = static_cast<int64_t>(m) * 2 + s;
      j.job_id = j.index + 1;
      j.params_json = R"({"episodes":100,"gamma":0.95,"lr":0.001})";
      j.status = JobStatus::kPaused;
      j.episodes = at;
      j.state_episodes = at;
      p.jobs.push_back(j);
      p.score[j.job_id] = scores[m];
    }
  }
  return p;
}

Pbt::Decision Decide(const Pbt& pbt, const Population& p,
                     const std::map<int64_t, int64_t>& stored = {}) {
  auto d = pbt.Decide(1, p.jobs, stored,
                      [&](int64_t job, int64_t) { return std::optional<double>(p.score.at(job)); });
  EXPECT_TRUE(d.ok()) << d.status().message();
  EXPECT_TRUE(d.ok() && d->has_value());
  return d.ok() && d->has_value() ? **d : Pbt::Decision{};
}

TEST(PbtTest, TheBottomQuarterTakesTheStateOfTheTopQuarterSeedBySeed) {
  const Pbt pbt(Spec(8), Params(), 100);
  // Members 6 and 7 are worst, 0 and 1 best; ties between 2 and 3 go to the lower.
  const Population p = Paused({-100, -110, -150, -150, -160, -170, -300, -400});
  const Pbt::Decision d = Decide(pbt, p);
  EXPECT_EQ(d.generation, 1);
  EXPECT_EQ(d.exploited, 2);
  EXPECT_EQ(d.resume.size(), 16u);
  std::map<int64_t, const LineageStep*> at1;
  int zeros = 0;
  for (const LineageStep& s : d.steps) {
    if (s.generation == 0) {
      ++zeros;
      EXPECT_EQ(s.parent_job_id, 0);
      continue;
    }
    at1[s.job_id] = &s;
  }
  EXPECT_EQ(zeros, 16);  // every job's start, with the first generation
  ASSERT_EQ(at1.size(), 16u);
  for (const auto& [job, s] : at1) {
    const int64_t member = (job - 1) / 2;
    EXPECT_EQ(s->member, member);
    EXPECT_EQ(s->episode, 10);
    if (member < 6) {
      EXPECT_FALSE(s->exploited()) << job;
      EXPECT_EQ(s->params_json, p.jobs[static_cast<size_t>(job - 1)].params_json);
      continue;
    }
    ASSERT_TRUE(s->exploited()) << job;
    EXPECT_TRUE(s->parent_member == 0 || s->parent_member == 1) << s->parent_member;
    // The donor's job of the same seed.
    EXPECT_EQ(s->parent_job_id, s->parent_member * 2 + (job - 1) % 2 + 1);
    EXPECT_NE(s->params_json, p.jobs[0].params_json);
  }
  // Both seeds of a member take the same donor and parameters, and its score is its mean.
  EXPECT_EQ(at1[13]->params_json, at1[14]->params_json);
  EXPECT_EQ(at1[13]->parent_member, at1[14]->parent_member);
  EXPECT_DOUBLE_EQ(at1[15]->score, -400);
}

TEST(PbtTest, TheSameScoresAndSeedDecideTheSameAndAnotherSeedDrawsAgain) {
  const Population p = Paused({-100, -110, -150, -150, -160, -170, -300, -400});
  const auto text = [&](uint64_t seed) {
    std::string out;
    for (const LineageStep& s : Decide(Pbt(Spec(8, seed), Params(), 100), p).steps) {
      out += std::to_string(s.job_id) + " " + std::to_string(s.parent_job_id) + " " +
             s.params_json + "\n";
    }
    return out;
  };
  EXPECT_EQ(text(3), text(3));
  std::set<std::string> seen;
  for (uint64_t seed = 0; seed < 8; ++seed) seen.insert(text(seed));
  EXPECT_GT(seen.size(), 4u);
}

TEST(PbtTest, NothingIsDecidedUntilEveryMemberWaitsAndAStoredGenerationOnlyResumes) {
  const Pbt pbt(Spec(4), Params(), 100);
  Population p = Paused({-1, -2, -3, -4});
  p.jobs[5].status = JobStatus::kRunning;
  auto waiting = pbt.Decide(1, p.jobs, {}, [](int64_t, int64_t) { return 1.0; });
  ASSERT_TRUE(waiting.ok());
  EXPECT_FALSE(waiting->has_value());
  p.jobs[5].status = JobStatus::kPaused;
  std::map<int64_t, int64_t> stored;
  for (const Pbt::Job& j : p.jobs) stored[j.job_id] = 1;
  const Pbt::Decision again = Decide(pbt, p, stored);
  EXPECT_TRUE(again.steps.empty());
  EXPECT_EQ(again.resume.size(), 8u);
}

TEST(PbtTest, AMemberWithAFailedJobIsLeftOutAndOneWithoutStateGivesNone) {
  const Pbt pbt(Spec(4), Params(), 100);
  Population p = Paused({-1, -2, -3, -4});
  p.jobs[0].state_episodes = -1;          // the best member's state never travelled
  p.jobs[7].status = JobStatus::kFailed;  // the worst member lost a seed
  const Pbt::Decision d = Decide(pbt, p);
  // Three whole members: one in the bottom quarter (member 2), whose donor would be member 0.
  EXPECT_EQ(d.exploited, 0);
  for (const LineageStep& s : d.steps) EXPECT_FALSE(s.exploited());
}

SweepSpec Asynchronous(int64_t population) {
  SweepSpec spec = Spec(population);
  spec.pbt->synchronous = false;
  return spec;
}

// Member `m`'s two jobs, as `Paused` numbers them.
Pbt::Job& JobOf(Population& p, int m, int seed) {
  return p.jobs[static_cast<size_t>(m * 2 + seed)];
}

TEST(PbtTest, AsOneArrivesTheFirstMemberGoesOnAndNoneWaitsForTheOthers) {
  const Pbt pbt(Asynchronous(4), Params(), 100);
  Population p = Paused({-1, -2, -3, -4});
  for (int m = 1; m < 4; ++m) {
    for (int s = 0; s < 2; ++s) {
      JobOf(p, m, s).status = JobStatus::kRunning;
      JobOf(p, m, s).episodes = 4;
    }
  }
  // Member 0 alone has reached episode 10: ranked alone, it goes on with its own state.
  const Pbt::Decision d = Decide(pbt, p);
  EXPECT_EQ(d.generation, 1);
  EXPECT_EQ(d.exploited, 0);
  EXPECT_EQ(d.resume, (std::vector<int64_t>{1, 2}));
  int at1 = 0;
  for (const LineageStep& s : d.steps) {
    if (s.generation == 0) continue;
    ++at1;
    EXPECT_EQ(s.member, 0);
    EXPECT_EQ(s.parent_job_id, s.job_id);
    EXPECT_DOUBLE_EQ(s.score, -1);
  }
  EXPECT_EQ(at1, 2);
  // Decided together, the same population waits.
  auto together = Pbt(Spec(4), Params(), 100).Decide(1, p.jobs, {}, [](int64_t, int64_t) {
    return std::optional<double>(1.0);
  });
  ASSERT_TRUE(together.ok());
  EXPECT_FALSE(together->has_value());
}

TEST(PbtTest, AsOneArrivesTheWorstTakesFromATopMemberThatStillHoldsItsStateThere) {
  const Pbt pbt(Asynchronous(4), Params(), 100);
  Population p = Paused({-1, -2, -3, -4});
  std::map<int64_t, int64_t> stored;
  // Members 0 to 2 were decided at generation 1 and run on; member 1 has checkpointed since,
  // member 0 not. Member 3, the worst, arrives last.
  for (int m = 0; m < 3; ++m) {
    for (int s = 0; s < 2; ++s) {
      Pbt::Job& j = JobOf(p, m, s);
      j.status = JobStatus::kRunning;
      j.episodes = 15;
      j.state_episodes = m == 1 ? 14 : 10;
      stored[j.job_id] = 1;
    }
  }
  Pbt::Decision d = Decide(pbt, p, stored);
  EXPECT_EQ(d.exploited, 1);
  EXPECT_EQ(d.resume, (std::vector<int64_t>{7, 8}));
  for (const LineageStep& s : d.steps) {
    if (s.generation == 0) continue;
    ASSERT_TRUE(s.exploited()) << s.job_id;
    EXPECT_EQ(s.parent_member, 0);  // the best, still holding episode 10
    EXPECT_EQ(s.parent_job_id, (s.job_id - 1) % 2 + 1);
    EXPECT_DOUBLE_EQ(s.score, -4);
  }
  // Had member 0 checkpointed since as well, no top member holds the episode: it goes on.
  JobOf(p, 0, 0).state_episodes = 12;
  d = Decide(pbt, p, stored);
  EXPECT_EQ(d.exploited, 0);
}

TEST(PbtTest, AsOneArrivesAMemberIsRankedAmongThoseThatHaveReachedItsEpisode) {
  const Pbt pbt(Asynchronous(4), Params(), 100);
  // Members 0 to 2 wait at episode 10; member 3, the worst, runs past it: it ranks last and
  // the three go on.
  Population p = Paused({-1, -2, -3, -4});
  for (int s = 0; s < 2; ++s) {
    JobOf(p, 3, s).status = JobStatus::kRunning;
    JobOf(p, 3, s).episodes = 12;
  }
  Pbt::Decision d = Decide(pbt, p);
  EXPECT_EQ(d.exploited, 0);
  EXPECT_EQ(d.resume.size(), 6u);
  // Not there yet, it is not ranked: member 2 is the bottom of three and takes member 0's state.
  for (int s = 0; s < 2; ++s) JobOf(p, 3, s).episodes = 8;
  d = Decide(pbt, p);
  EXPECT_EQ(d.exploited, 1);
  std::string line;
  for (const LineageStep& s : d.steps) {
    if (s.generation == 1 && s.exploited()) {
      EXPECT_EQ(s.member, 2);
      EXPECT_EQ(s.parent_member, 0);
      line += s.params_json;
    }
  }
  // The same arrivals draw the same.
  std::string again;
  for (const LineageStep& s : Decide(pbt, p).steps) {
    if (s.generation == 1 && s.exploited()) again += s.params_json;
  }
  EXPECT_EQ(line, again);
  EXPECT_FALSE(line.empty());
}

TEST(PbtTest, ExploreKeepsPerturbedValuesInRangeAndMovesAListToANeighbour) {
  SweepSpec spec = Spec(4);
  spec.pbt->resample_probability = 0;
  const Pbt pbt(spec, Params(), 100);
  Rng rng(9);
  for (int i = 0; i < 200; ++i) {
    auto next = pbt.Explore(R"({"episodes":100,"gamma":0.95,"lr":0.0099})", rng);
    ASSERT_TRUE(next.ok()) << next.status().message();
    auto set = ParamSetFromJson("dqn", Params(), *next);
    ASSERT_TRUE(set.ok());
    const double lr = set->Double("lr");
    EXPECT_TRUE(lr == 0.01 || lr == 0.0099 * 0.8) << lr;  // 0.0099 x 1.2 kept at the top
    const double gamma = set->Double("gamma");
    EXPECT_TRUE(gamma == 0.9 || gamma == 0.99) << gamma;
  }
}

// A store in memory with sweep 1 of two jobs (a and b), for the tests below.
class PbtStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto opened = Store::Open(":memory:");
    ASSERT_TRUE(opened.ok());
    store_ = std::move(opened).value();
    NewSweep sweep;
    sweep.name = "p";
    sweep.algorithm = "dqn";
    sweep.spec_text = "x";
    sweep.episodes_per_job = 100;
    std::vector<JobSpec> specs(2);
    for (JobSpec& j : specs) j.params = *ResolveParams("dqn", Params(), {});
    QueuedJobs created;
    ASSERT_TRUE(store_->CreateSweep(sweep, specs, &created).ok());
    jobs = *store_->JobRecords(created.ids);
  }
  std::unique_ptr<Store> store_;
  std::vector<JobRecord> jobs;
};

TEST_F(PbtStoreTest, AGenerationStoresItsLineageParametersAndCheckpointsInOneTransaction) {
  const int64_t a = jobs[0].job.id, b = jobs[1].job.id;
  ASSERT_TRUE(store_->PutCheckpoint(a, 10, "state of a", 1).ok());
  LineageStep take;
  take.sweep_id = 1;
  take.job_id = b;
  take.generation = 1;
  take.episode = 10;
  take.member = 1;
  take.parent_job_id = a;
  take.parent_member = 0;
  take.params_json = R"({"episodes":100,"gamma":0.9,"lr":0.002})";
  take.score = -5;
  // The parent has no checkpoint at episode 20: nothing is written.
  LineageStep late = take;
  late.episode = 20;
  EXPECT_FALSE(store_->PutPbtGeneration({late}, 2).ok());
  EXPECT_TRUE(store_->Lineage(1)->empty());
  ASSERT_TRUE(store_->PutPbtGeneration({take}, 2).ok());
  const auto copied = *store_->GetCheckpoint(b);
  ASSERT_TRUE(copied.has_value());
  EXPECT_EQ(copied->first, 10);
  EXPECT_EQ(copied->second, "state of a");
  EXPECT_EQ(store_->GetJob(b)->job.params_json, take.params_json);
  const std::vector<LineageStep> lineage = *store_->Lineage(1);
  ASSERT_EQ(lineage.size(), 1u);
  EXPECT_EQ(lineage[0].parent_job_id, a);
  EXPECT_EQ(lineage[0].score, -5);
  EXPECT_EQ((*store_->LineageReached(1))[b], 1);
}

// Asynchronous: a decided job's state at its generation is held after its checkpoint moves on,
// another job takes it from there, and held states go once no member needs them.
TEST_F(PbtStoreTest, AsOneArrivesADecidedJobsStateIsHeldForLaterMembersUntilNoneNeedsIt) {
  const int64_t a = jobs[0].job.id, b = jobs[1].job.id;
  // Job a is decided at generation 1 (its own parent), then runs on and checkpoints later.
  ASSERT_TRUE(store_->PutCheckpoint(a, 10, "a at 10", 1).ok());
  LineageStep own;
  own.sweep_id = 1;
  own.job_id = a;
  own.generation = 1;
  own.episode = 10;
  own.parent_job_id = a;
  own.params_json = jobs[0].job.params_json;
  own.score = -1;
  const Store::HeldStates held{1, 10};
  ASSERT_TRUE(store_->PutPbtGeneration({own}, 2, held).ok());
  ASSERT_TRUE(store_->PutCheckpoint(a, 14, "a at 14", 3).ok());
  EXPECT_EQ((*store_->HeldPbtStates(1))[a], std::vector<int64_t>{10});
  // Job b arrives at episode 10 and takes a's state there, from what was held.
  ASSERT_TRUE(store_->PutCheckpoint(b, 10, "b at 10", 4).ok());
  LineageStep take = own;
  take.job_id = b;
  take.member = 1;
  take.parent_member = 0;
  take.params_json = R"({"episodes":100,"gamma":0.9,"lr":0.002})";
  take.score = -5;
  ASSERT_TRUE(store_->PutPbtGeneration({take}, 5, Store::HeldStates{1, 20}).ok());
  const auto copied = *store_->GetCheckpoint(b);
  ASSERT_TRUE(copied.has_value());
  EXPECT_EQ(copied->first, 10);
  EXPECT_EQ(copied->second, "a at 10");
  EXPECT_EQ((*store_->PbtTakes(1))[b], std::vector<int64_t>{1});
  EXPECT_EQ(store_->PbtTakes(1)->count(a), 0u);
  // Every job past episode 10 now: nothing is held.
  EXPECT_TRUE(store_->HeldPbtStates(1)->empty());
}

}  // namespace
}  // namespace mcsweep
