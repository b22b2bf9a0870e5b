// The fleet on its own: workers as their heartbeats describe them, their free slots handed out
// round-robin, and the ones set aside.
#include "coordinator/fleet.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>

namespace mcsweep {
namespace {

wire::Heartbeat Beat(const std::string& name, int slots) {
  wire::Heartbeat h;
  h.set_worker(name);
  h.set_slots(slots);
  return h;
}

TEST(FleetTest, FreeSlotsGoRoundRobinAndAWorkerSetAsideGetsNone) {
  std::map<std::string, size_t> held = {{"a", 1}};
  Fleet fleet(3, [&](const std::string& peer) { return held[peer]; });
  fleet.Heard("a", Beat("alpha", 3), 10);
  fleet.Heard("b", Beat("beta", 2), 10);
  EXPECT_EQ(fleet.FreeSlots(), 4);  // a holds one of ours
  const auto slots = fleet.Slots(10, 100);
  ASSERT_EQ(slots.size(), 4u);
  EXPECT_EQ(slots[0].first, "a");
  EXPECT_EQ(slots[1].first, "b");
  EXPECT_EQ(slots[2].first, "a");
  EXPECT_EQ(slots[3].first, "b");
  EXPECT_EQ(fleet.Slots(10, 3).size(), 3u);
  WorkerInfo& b = *fleet.Find("b");
  fleet.CountAgainst(b, 2, "jobs in a row failed");
  EXPECT_FALSE(b.flapping);
  fleet.CountAgainst(b, 3, "jobs in a row failed");
  EXPECT_TRUE(b.flapping);
  for (const auto& [peer, name] : fleet.Slots(10, 100)) EXPECT_EQ(peer, "a");
}

TEST(FleetTest, SilentWorkersAreTakenAndAnExcusedSilenceIsNot) {
  Fleet fleet(3, [](const std::string&) { return size_t{0}; });
  fleet.Heard("a", Beat("alpha", 1), 10);
  fleet.Heard("b", Beat("beta", 1), 14);
  const auto gone = fleet.TakeSilent(15.5, 3);
  ASSERT_EQ(gone.size(), 1u);
  EXPECT_EQ(gone[0].second, "alpha");
  EXPECT_EQ(fleet.size(), 1u);
  // We were not listening until 30: b's silence until then is ours.
  fleet.ExcuseSilence(30);
  EXPECT_TRUE(fleet.TakeSilent(32, 3).empty());
  EXPECT_EQ(fleet.TakeSilent(33.5, 3).size(), 1u);
}

// Of 10,000 workers, those silent past the deadline are taken, in routing-id order, and only
// they: one heard again since, one seen (a batch), one forgotten and one that only made a claim
// (At) are each handled as their last word says.
TEST(FleetTest, OfManyWorkersOnlyTheSilentOnesAreTaken) {
  Fleet fleet(3, [](const std::string&) { return size_t{0}; });
  for (int i = 0; i < 10000; ++i) {
    const std::string peer = "w" + std::to_string(i);
    fleet.Heard(peer, Beat(peer, 1), i % 10 == 0 ? 1.0 : 5.0);  // 1,000 of them beat early
  }
  fleet.Heard("w0", Beat("w0", 1), 4.5);  // heard again
  fleet.Seen("w10", 4.5);                 // a batch: alive
  fleet.Forget("w20");
  fleet.At("claimant");  // never heard: silent from the start
  const auto gone = fleet.TakeSilent(6.0, 3);
  ASSERT_EQ(gone.size(), 1000u - 3u + 1u);
  EXPECT_EQ(gone.front().first, "claimant");
  EXPECT_EQ(gone[1].first, "w100");
  EXPECT_TRUE(std::is_sorted(gone.begin(), gone.end()));
  for (const auto& [peer, name] : gone) {
    EXPECT_TRUE(peer != "w0" && peer != "w10" && peer != "w20") << peer;
  }
  EXPECT_EQ(fleet.size(), 10000u - 1000u + 2u);
  EXPECT_TRUE(fleet.TakeSilent(7.0, 3).empty());
  EXPECT_EQ(fleet.TakeSilent(8.1, 3).size(), fleet.size());
  EXPECT_EQ(fleet.size(), 0u);
}

// Offers look only at workers that had room when last heard or Touched: of 1,000 workers all
// busy but one, one offer; a busy one our job left has room again once Touched.
TEST(FleetTest, OffersComeFromTheWorkersWithRoom) {
  std::map<std::string, int64_t> held;  // CPUs our jobs hold, by worker
  Fleet fleet(
      3, [](const std::string&) { return size_t{0}; },
      [&held](const std::string& peer) {
        return Resources{held[peer], 0, 0};
      });
  for (int i = 0; i < 1000; ++i) {
    const std::string peer = "w" + std::to_string(i);
    held[peer] = i == 7 ? 0 : 1;  // w7 alone has its one CPU free
    wire::Heartbeat h = Beat(peer, 1);
    h.mutable_offer()->set_cpus(1);
    fleet.Heard(peer, h, 10);
  }
  auto offers = fleet.Offers(10);
  ASSERT_EQ(offers.size(), 1u);
  EXPECT_EQ(offers[0].peer, "w7");
  held["w3"] = 0;  // our job on w3 ended
  EXPECT_EQ(fleet.Offers(10).size(), 1u) << "not looked at until touched";
  fleet.Touch("w3");
  offers = fleet.Offers(10);
  ASSERT_EQ(offers.size(), 2u);
  EXPECT_EQ(offers[0].peer, "w3");
  held["w7"] = 1;  // a job of ours started there: looked at again, no room
  EXPECT_EQ(fleet.Offers(10).size(), 1u);
  fleet.Forget("w3");
  EXPECT_TRUE(fleet.Offers(10).empty());
}

TEST(FleetTest, ALargeFleetIsPacedAndAShrinkingOneJudgedByTheLongerPeriodAWhile) {
  HeartbeatPace pace(1.0, 1000, 3);
  pace.Update(1000, 0);
  EXPECT_FALSE(pace.paced());  // 1,000 workers at 1,000 a second: the own period
  EXPECT_DOUBLE_EQ(pace.asked(), 1.0);
  pace.Update(10000, 0);
  EXPECT_TRUE(pace.paced());
  EXPECT_DOUBLE_EQ(pace.asked(), 10.0);
  EXPECT_DOUBLE_EQ(pace.judged(0), 10.0);
  pace.Update(6000, 1);  // less than halved: no change, so a leaving worker does not flap it
  EXPECT_DOUBLE_EQ(pace.asked(), 10.0);
  pace.Update(4000, 2);
  EXPECT_DOUBLE_EQ(pace.asked(), 4.0);
  // Workers told 10 s may still follow it: judged by 10 s for (3 + 1) x 10 s + 4 s.
  EXPECT_DOUBLE_EQ(pace.judged(2), 10.0);
  EXPECT_DOUBLE_EQ(pace.judged(45.9), 10.0);
  EXPECT_DOUBLE_EQ(pace.judged(46.1), 4.0);
  HeartbeatPace slow(1.0, 0.001, 3);  // --max-heartbeats 0.001: at most 10 minutes apart
  slow.Update(20000, 0);
  EXPECT_DOUBLE_EQ(slow.asked(), HeartbeatPace::kLongestPeriod);
  HeartbeatPace unbounded(0.5, 0, 3);
  unbounded.Update(100000, 0);
  EXPECT_DOUBLE_EQ(unbounded.asked(), 0.5);
}

TEST(FleetTest, AWorkerFullOfOurJobsMayTakeOneToWaitAndOneBusyElsewhereNone) {
  std::map<std::string, size_t> jobs = {{"ours", 2}, {"waiting", 3}, {"theirs", 0}};
  Fleet fleet(
      3, [&jobs](const std::string& peer) { return jobs[peer]; },
      [&jobs](const std::string& peer) {
        return Resources{static_cast<int64_t>(jobs[peer]), 0, 0};
      });
  fleet.SetJobsAhead(1);
  fleet.Heard("ours", Beat("ours", 2), 10);        // both slots ours
  fleet.Heard("waiting", Beat("waiting", 2), 10);  // and one waiting already
  fleet.Heard("theirs", Beat("theirs", 2), 10);
  fleet.Find("theirs")->busy_elsewhere = 2;  // its heartbeat said: both busy, not with ours
  fleet.Touch("theirs");
  EXPECT_TRUE(fleet.Offers(10).empty()) << "only when a short job is queued";
  const auto offers = fleet.Offers(10, /*ahead=*/true);
  ASSERT_EQ(offers.size(), 1u);
  EXPECT_EQ(offers[0].peer, "ours");
  EXPECT_EQ(offers[0].ahead, 1);
  EXPECT_LE(offers[0].free.cpus, 0);
}

TEST(FleetTest, AClaimedNameIsBoundedAndControlCharactersAreShown) {
  EXPECT_EQ(ReadableName("ok\nforged line"), "ok?forged line");
  EXPECT_EQ(ReadableName(std::string(300, 'x')).size(), 100u);
  // Cut before a character that would be split: 99 bytes, then a two-byte character.
  EXPECT_EQ(ReadableName(std::string(99, 'x') + "\xc3\xa9").size(), 99u);
}

TEST(FleetTest, AProgramsFailureIsItsJobsUnlessItFailsAtTheStartEveryTime) {
  WorkerInfo w;
  wire::JobFinished f;
  f.set_error("exec failed");
  f.set_episodes(0);
  EXPECT_FALSE(Fleet::AgainstTheWorker(f, "program", &w));  // the first such failure
  EXPECT_TRUE(Fleet::AgainstTheWorker(f, "program", &w));   // the same again: the worker's
  f.set_fault(wire::JobFinished::FAULT_JOB);
  EXPECT_FALSE(Fleet::AgainstTheWorker(f, "qlearning", &w));
}

}  // namespace
}  // namespace mcsweep
