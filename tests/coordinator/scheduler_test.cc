// The schedulers' decisions on hand-made curves: each job's metric at a rung is given directly.
#include "coordinator/scheduler.h"

#include <gtest/gtest.h>

#include <map>

namespace mcsweep {
namespace {


SchedulerSpec Spec(SchedulerSpec::Kind kind) {
  SchedulerSpec s;
  s.kind = kind;
  return s;
}

std::string Config(int i) { return "{\"alpha\":" + std::to_string(i) + "}"; }

// A sweep of `configs` configurations x `seeds` seeds, job ids 1.., in expansion order.
struct Sweep {
  std::vector<Scheduler::Member> members;
  std::map<std::pair<int64_t, int64_t>, double> metric;  // (job, rung) -> value

  Sweep(int configs, int seeds) {
    for (int c = 0; c < configs; ++c) {
      for (int s = 0; s < seeds; ++s) {
        Scheduler::Member m;
        m.job_id = static_cast<int64_t>(members.size()) + 1;
        m.index = m.job_id - 1;
        m.params_json = Config(c);
        members.push_back(m);
      }
    }
  }
  Scheduler::Member& job(int64_t id) { return members[static_cast<size_t>(id - 1)]; }
  void Pause(int64_t id, int64_t rung, double value) {
    job(id).status = JobStatus::kPaused;
    job(id).episodes = rung;
    metric[{id, rung}] = value;
  }
  Scheduler::MetricFn Fn() const {
    return [this](int64_t id, int64_t rung) -> std::optional<double> {
      const auto it = metric.find({id, rung});
      if (it == metric.end()) return std::nullopt;
      return it->second;
    };
  }
  // job id -> promoted?
  std::map<int64_t, bool> Decide(const Scheduler& s) const {
    std::map<int64_t, bool> out;
    for (const Scheduler::Decision& d : s.Decide(members, Fn())) {
      EXPECT_TRUE(out.emplace(d.job_id, d.promote).second) << "job " << d.job_id << " twice";
      EXPECT_EQ(d.promote, d.reason.empty()) << d.reason;
    }
    return out;
  }
};

TEST(SchedulerTest, HalvingRungsAreEpisodesOverPowersOfEtaFromMinEpisodesOn) {
  SchedulerSpec spec = Spec(SchedulerSpec::Kind::kSuccessiveHalving);
  spec.min_episodes = 5000 / 27;
  EXPECT_EQ(Scheduler(spec, Objective(), "s", 5000).Rungs(Config(0)),
            (std::vector<int64_t>{185, 555, 1666}));
  spec.min_episodes = 200;  // 185 is too early: two rungs
  EXPECT_EQ(Scheduler(spec, Objective(), "s", 5000).Rungs(Config(0)),
            (std::vector<int64_t>{555, 1666}));
  spec.eta = 4;
  spec.min_episodes = 1;
  EXPECT_EQ(Scheduler(spec, Objective(), "s", 64).Rungs(Config(0)),
            (std::vector<int64_t>{1, 4, 16}));
  const Scheduler s(spec, Objective(), "s", 64);
  EXPECT_EQ(s.NextPause(Config(0), 0), 1);
  EXPECT_EQ(s.NextPause(Config(0), 1), 4);
  EXPECT_EQ(s.NextPause(Config(0), 10), 16);  // resumed mid-rung: the same next rung
  EXPECT_EQ(s.NextPause(Config(0), 16), 0);   // then to the end
  EXPECT_EQ(s.RungOf(Config(0), 4), 2);
  EXPECT_EQ(s.RungOf(Config(0), 5), 0);  // no rung
}

TEST(SchedulerTest, MedianRungsStartAfterTheGracePeriodAndRepeatEveryInterval) {
  SchedulerSpec spec = Spec(SchedulerSpec::Kind::kMedian);
  spec.grace_episodes = 300;
  spec.interval = 250;
  EXPECT_EQ(Scheduler(spec, Objective(), "s", 1000).Rungs(Config(3)),
            (std::vector<int64_t>{300, 550, 800}));
}

TEST(SchedulerTest, HyperbandBracketsComeFromAHashInLiEtAlsProportions) {
  SchedulerSpec spec = Spec(SchedulerSpec::Kind::kHyperband);
  spec.min_episodes = 1;
  const Scheduler s(spec, Objective(), "sweep", 81);  // s_max 4: brackets of 0 .. 4 rungs
  std::map<int, int> count;
  for (int c = 0; c < 4000; ++c) {
    const int b = s.Bracket(Config(c));
    ASSERT_GE(b, 0);
    ASSERT_LE(b, 4);
    EXPECT_EQ(s.Rungs(Config(c)).size(), static_cast<size_t>(b));
    EXPECT_EQ(b,
              Scheduler(spec, Objective(), "sweep", 81).Bracket(Config(c)));  // the same every time
    ++count[b];
  }
  // n_s = ceil(5 / (s + 1) * 3^s): 5, 8, 15, 34, 81 of 143.
  const double n[] = {5, 8, 15, 34, 81};
  for (int b = 0; b <= 4; ++b) EXPECT_NEAR(count[b] / 4000.0, n[b] / 143, 0.02) << b;
  EXPECT_EQ(s.Rungs(Config(0)).empty(), s.Bracket(Config(0)) == 0);
  // Another sweep's name draws other brackets.
  int differ = 0;
  for (int c = 0; c < 100; ++c)
    differ += Scheduler(spec, Objective(), "other", 81).Bracket(Config(c)) != s.Bracket(Config(c));
  EXPECT_GT(differ, 20);
}

TEST(SchedulerTest, SuccessiveHalvingDecidesOnlyAFullRungAndKeepsTheTopThird) {
  SchedulerSpec spec = Spec(SchedulerSpec::Kind::kSuccessiveHalving);
  spec.min_episodes = 10;
  const Scheduler s(spec, Objective(), "s", 90);  // rungs 10, 30
  Sweep sweep(6, 1);
  const double values[] = {-50, -10, -30, -20, -60, -40};
  for (int64_t id = 1; id <= 5; ++id) sweep.Pause(id, 10, values[id - 1]);
  EXPECT_TRUE(sweep.Decide(s).empty()) << "job 6 still runs";
  sweep.Pause(6, 10, values[5]);
  // The top 6 / 3 = 2: jobs 2 (-10) and 4 (-20).
  EXPECT_EQ(sweep.Decide(s),
            (std::map<int64_t, bool>{
                {1, false}, {2, true}, {3, false}, {4, true}, {5, false}, {6, false}}));
  for (const Scheduler::Decision& d : s.Decide(sweep.members, sweep.Fn())) {
    EXPECT_EQ(d.rung, 1);
    if (d.job_id == 3) {
      EXPECT_EQ(d.reason,
                "successive_halving: rung 1 (episode 10): ranked 3 of 6 by the mean reward of "
                "the last 100 episodes (-30.0); the top 2 went on");
    }
  }
}

TEST(SchedulerTest, NextRungCountsOnlyTheGroupsStillInAndTiesGoToTheLowerIndex) {
  SchedulerSpec spec = Spec(SchedulerSpec::Kind::kSuccessiveHalving);
  spec.eta = 2;
  spec.min_episodes = 10;
  const Scheduler s(spec, Objective(), "s", 40);  // rungs 10, 20
  Sweep sweep(4, 1);
  for (int64_t id : {1, 2}) sweep.job(id).status = JobStatus::kDone, sweep.job(id).episodes = 10;
  sweep.Pause(3, 20, -5);
  sweep.Pause(4, 20, -5);
  EXPECT_EQ(sweep.Decide(s), (std::map<int64_t, bool>{{3, true}, {4, false}}));
}

TEST(SchedulerTest, SeedsOfAConfigurationAreRankedByTheirMeanAndGoTogether) {
  SchedulerSpec spec = Spec(SchedulerSpec::Kind::kSuccessiveHalving);
  spec.eta = 2;
  spec.min_episodes = 10;
  const Scheduler s(spec, Objective(), "s", 40);
  Sweep sweep(2, 3);  // config 0: jobs 1-3; config 1: jobs 4-6
  // Config 0 has the best single seed, config 1 the better mean.
  sweep.Pause(1, 10, -1), sweep.Pause(2, 10, -100), sweep.Pause(3, 10, -100);
  sweep.Pause(4, 10, -20), sweep.Pause(5, 10, -20), sweep.Pause(6, 10, -20);
  EXPECT_EQ(sweep.Decide(s),
            (std::map<int64_t, bool>{
                {1, false}, {2, false}, {3, false}, {4, true}, {5, true}, {6, true}}));
  // Each job alone: the best seed of config 0 and two of config 1 (ties by index).
  spec.per_job = true;
  const Scheduler alone(spec, Objective(), "s", 40);
  EXPECT_EQ(sweep.Decide(alone),
            (std::map<int64_t, bool>{
                {1, true}, {2, false}, {3, false}, {4, true}, {5, true}, {6, false}}));
}

TEST(SchedulerTest, AFailedSeedLeavesItsGroupToTheOthersAndAMissingValueRanksLast) {
  SchedulerSpec spec = Spec(SchedulerSpec::Kind::kSuccessiveHalving);
  spec.eta = 2;
  spec.min_episodes = 10;
  const Scheduler s(spec, Objective(), "s", 40);
  Sweep sweep(3, 2);
  sweep.job(1).status = JobStatus::kFailed;
  sweep.Pause(2, 10, -10);  // config 0: only job 2 counts
  sweep.Pause(3, 10, -50), sweep.Pause(4, 10, -50);
  sweep.Pause(5, 10, 0);
  sweep.job(6).status = JobStatus::kPaused, sweep.job(6).episodes = 10;  // no value
  // Three groups, the top 1: config 0 (-10); config 2 has no value and ranks after config 1.
  EXPECT_EQ(sweep.Decide(s),
            (std::map<int64_t, bool>{{2, true}, {3, false}, {4, false}, {5, false}, {6, false}}));
}

TEST(SchedulerTest, MedianStopsWhatIsBelowTheOthersMedianOnceThereAreEnoughPeers) {
  SchedulerSpec spec = Spec(SchedulerSpec::Kind::kMedian);
  spec.grace_episodes = 10;
  spec.interval = 10;
  spec.min_peers = 3;
  const Scheduler s(spec, Objective(), "s", 40);
  Sweep sweep(5, 1);
  const double values[] = {-10, -20, -30, -40, -50};
  for (int64_t id = 1; id <= 5; ++id) sweep.Pause(id, 10, values[id - 1]);
  // Job 3's others: -10, -20, -40, -50, median -30: not below. Jobs 4 and 5 are.
  EXPECT_EQ(sweep.Decide(s),
            (std::map<int64_t, bool>{{1, true}, {2, true}, {3, true}, {4, false}, {5, false}}));
  // Two jobs left at the next rung: one peer each, fewer than min_peers: both go on.
  Sweep later(5, 1);
  for (int64_t id : {3, 4, 5}) later.job(id).status = JobStatus::kDone, later.job(id).episodes = 10;
  later.Pause(1, 20, -100);
  later.Pause(2, 20, 0);
  EXPECT_EQ(later.Decide(s), (std::map<int64_t, bool>{{1, true}, {2, true}}));
}

TEST(SchedulerTest, HyperbandRunsEachBracketsHalvingOnItsOwn) {
  SchedulerSpec spec = Spec(SchedulerSpec::Kind::kHyperband);
  spec.min_episodes = 1;
  const Scheduler s(spec, Objective(), "s", 27);  // brackets with 0 .. 3 rungs
  // Find configurations in bracket 0 (no rungs) and bracket 3 (rungs 1, 3, 9).
  std::vector<int> in0, in3;
  for (int c = 0; c < 200 && (in0.size() < 1 || in3.size() < 3); ++c) {
    if (s.Bracket(Config(c)) == 0 && in0.empty()) in0.push_back(c);
    if (s.Bracket(Config(c)) == 3 && in3.size() < 3) in3.push_back(c);
  }
  ASSERT_EQ(in0.size(), 1u);
  ASSERT_EQ(in3.size(), 3u);
  EXPECT_EQ(s.NextPause(Config(in0[0]), 0), 0);
  EXPECT_EQ(s.Rungs(Config(in3[0])), (std::vector<int64_t>{1, 3, 9}));
  std::vector<Scheduler::Member> members;
  for (int c : {in0[0], in3[0], in3[1], in3[2]}) {
    Scheduler::Member m;
    m.job_id = static_cast<int64_t>(members.size()) + 1;
    m.index = m.job_id - 1;
    m.params_json = Config(c);
    m.status = c == in0[0] ? JobStatus::kRunning : JobStatus::kPaused;
    m.episodes = c == in0[0] ? 0 : 1;
    members.push_back(m);
  }
  // Bracket 3 decides its full rung while bracket 0's job runs: the top max(1, 3 / 3).
  const auto decisions = s.Decide(
      members, [](int64_t id, int64_t) { return std::optional<double>(-static_cast<double>(id)); });
  ASSERT_EQ(decisions.size(), 3u);
  for (const auto& d : decisions) EXPECT_EQ(d.promote, d.job_id == 2) << d.job_id;
}

TEST(SchedulerTest, AshaPromotesTheTopThirdSoFarAndStopsTheRestWhenNoneCanArrive) {
  SchedulerSpec spec = Spec(SchedulerSpec::Kind::kAsha);
  spec.min_episodes = 10;
  const Scheduler s(spec, Objective(), "s", 90);  // rungs 10, 30
  Sweep sweep(6, 1);
  sweep.Pause(1, 10, -30);
  sweep.Pause(2, 10, -20);
  // Two arrived: 2 / 3 = 0 promotable; both wait.
  EXPECT_TRUE(sweep.Decide(s).empty());
  sweep.Pause(3, 10, -10);
  // Three: the top one, job 3, goes on at once; the others wait for more arrivals.
  EXPECT_EQ(sweep.Decide(s), (std::map<int64_t, bool>{{3, true}}));
  sweep.job(3).status = JobStatus::kRunning;
  sweep.Pause(4, 10, -25);
  sweep.Pause(5, 10, -40);
  sweep.Pause(6, 10, -50);
  // Six reached; none can arrive any more: top 2 (jobs 3 and 2); job 2 promoted, the rest stop.
  EXPECT_EQ(sweep.Decide(s),
            (std::map<int64_t, bool>{{1, false}, {2, true}, {4, false}, {5, false}, {6, false}}));
}

// Two objectives (higher better in both, as the coordinator orients them): halving keeps the
// top 1/eta by front then crowding distance; the median rule stops a configuration only when at
// least half of the others dominate it.
TEST(SchedulerTest, UnderTwoObjectivesRunsRankByFrontAndStopOnlyWhenDominated) {
  // Six configurations, one job each; at rung 10: (reward, -cost).
  const std::map<int64_t, std::pair<double, double>> at = {
      {1, {-100, -9}}, {2, {-300, -1}}, {3, {-200, -5}},  // front 0: trade-offs
      {4, {-250, -8}}, {5, {-400, -9}}, {6, {-350, -2}}};
  std::vector<Scheduler::Member> members;
  for (int64_t id = 1; id <= 6; ++id) {
    Scheduler::Member m;
    m.job_id = id;
    m.index = id - 1;
    m.params_json = Config(static_cast<int>(id));
    m.status = JobStatus::kPaused;
    m.episodes = 10;
    members.push_back(m);
  }
  const Scheduler::ObjectivesFn metric = [&](int64_t id, int64_t, size_t k) {
    const auto& v = at.at(id);
    return std::optional<double>(k == 0 ? v.first : v.second);
  };
  const std::vector<Objective> two = {Objective(),
                                      ObjectiveOf(Objective::Kind::kEnvSteps, "", true)};
  SchedulerSpec halving = Spec(SchedulerSpec::Kind::kSuccessiveHalving);
  halving.eta = 2;
  halving.min_episodes = 10;
  std::map<int64_t, bool> kept;
  for (const auto& d : Scheduler(halving, two, "s", 40).Decide(members, metric)) {
    kept[d.job_id] = d.promote;
  }
  // The top 3 of 6: front 0 is {1, 2, 3}.
  EXPECT_EQ(kept, (std::map<int64_t, bool>{
                      {1, true}, {2, true}, {3, true}, {4, false}, {5, false}, {6, false}}));
  SchedulerSpec median = Spec(SchedulerSpec::Kind::kMedian);
  median.grace_episodes = median.interval = 10;
  median.min_peers = 3;
  std::map<int64_t, bool> went_on;
  std::string reason;
  for (const auto& d : Scheduler(median, two, "s", 40).Decide(members, metric)) {
    went_on[d.job_id] = d.promote;
    if (d.job_id == 5) reason = d.reason;
  }
  // Job 5 (-400, -9) is dominated by all 5 others: stopped; job 4 (-250, -8) only by 3 and
  // job 6 (-350, -2) only by 2 (1 of 5 each): both go on.
  EXPECT_EQ(went_on, (std::map<int64_t, bool>{
                         {1, true}, {2, true}, {3, true}, {4, true}, {5, false}, {6, true}}));
  EXPECT_EQ(reason,
            "median: rung 1 (episode 10): dominated in its 2 objectives by 5 of the 5 others");
}

}  // namespace
}  // namespace mcsweep
