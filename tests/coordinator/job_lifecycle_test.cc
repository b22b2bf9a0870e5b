// The job lifecycle, driven through the coordinator's round function: fake workers and a client
// on inproc sockets, an injected clock advanced by the test (nothing sleeps), and a store whose
// writes fail on demand. Each transition is checked in memory (what the coordinator sends) and
// in the store, and each store call at each transition is made to fail once to show that the
// transition stays pending and is written by a later round.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "coordinator/coordinator.h"
#include "tests/coordinator/test_algorithms.h"

namespace mcsweep {
namespace {

constexpr int64_t kEpisodes = 4;
constexpr const char* kTwoJobs = R"(name: lifecycle
algorithm: qlearning
episodes: 4
parameters:
  alpha: [0.1, 0.2]
)";

// A peer speaking the worker side of the protocol, by hand.
class FakeWorker {
 public:
  FakeWorker(TransportContext& ctx, const std::string& endpoint, std::string name, int slots)
      : ctx_(ctx), name_(std::move(name)), slots_(slots) {
    Connect(endpoint);
  }
  // A new connection under the same routing id, as a worker's socket reconnects to a
  // coordinator that restarted.
  void Connect(const std::string& endpoint) {
    socket_.reset();
    socket_ = std::make_unique<DealerSocket>(ctx_, name_);
    EXPECT_TRUE(socket_->Connect(endpoint).ok());
  }

  void Heartbeat(const std::vector<std::pair<int64_t, int>>& running = {}, int busy = 0) {
    wire::Envelope e;
    e.mutable_heartbeat()->set_slots(slots_);
    e.mutable_heartbeat()->set_busy(busy);
    e.mutable_heartbeat()->set_worker(name_);
    for (const auto& [job, attempt] : running) {
      wire::RunningJob* r = e.mutable_heartbeat()->add_running();
      r->set_job_id(job);
      r->set_attempt(attempt);
    }
    Send(e);
  }
  // Episodes [from, from + count) of the job, as one batch; `forge` changes them first.
  void Batch(int64_t job, int attempt, int64_t from, int64_t count,
             const std::function<void(wire::Episode*)>& forge = nullptr) {
    wire::Envelope e;
    wire::EpisodeBatch* b = e.mutable_batch();
    b->set_job_id(job);
    b->set_attempt(attempt);
    b->set_batch_seq(++seq_);
    for (int64_t i = from; i < from + count; ++i) {
      wire::Episode* ep = b->add_episodes();
      // As MountainCar-v0 has it: cut at the step limit (100), -1 a step.
      ep->set_episode(i);
      ep->set_total_reward(-100.0);
      ep->set_steps(100);
      ep->set_epsilon(std::nan(""));      // none applies
      ep->set_eval_reward(std::nan(""));  // no evaluation ran
      if (forge) forge(ep);
    }
    Send(e);
  }
  // Returns the message's seq, which its acknowledgement echoes.
  uint64_t Finished(int64_t job, int attempt, bool ok, int64_t episodes, bool stopped = false,
                    const std::string& error = "", bool paused = false,
                    wire::JobFinished::Fault fault = wire::JobFinished::FAULT_UNSPECIFIED) {
    wire::Envelope e;
    wire::JobFinished* f = e.mutable_finished();
    f->set_seq(++seq_);
    f->set_job_id(job);
    f->set_attempt(attempt);
    f->set_ok(ok);
    f->set_episodes(episodes);
    f->set_stopped(stopped);
    f->set_error(error);
    f->set_paused(paused);
    f->set_fault(fault);
    Send(e);
    return seq_;
  }
  // Episodes [from, to) each with `reward`, a checkpoint after them, and JobFinished paused: what
  // a worker sends at a rung.
  void PauseAt(const wire::JobAssignment& a, int64_t from, int64_t to, double reward) {
    Batch(a.job_id(), a.attempt(), from, to - from, [reward](wire::Episode* ep) {
      ep->set_total_reward(reward);  // -1 a step, as MountainCar-v0 has it
      ep->set_steps(static_cast<int64_t>(-reward));
      ep->set_reached_goal(true);  // under the step limit
    });
    Checkpoint(a.job_id(), a.attempt(), to);
    Finished(a.job_id(), a.attempt(), true, to, false, "", /*paused=*/true);
  }
  // The state "state after N" after `episodes` of the job; `seq` 0: the next one. Returns its seq.
  uint64_t Checkpoint(int64_t job, int attempt, int64_t episodes, uint64_t seq = 0) {
    wire::Envelope e;
    wire::JobCheckpoint* c = e.mutable_checkpoint();
    c->set_job_id(job);
    c->set_attempt(attempt);
    c->set_episodes(episodes);
    c->set_data("state after " + std::to_string(episodes));
    c->set_seq(seq != 0 ? seq : ++seq_);
    Send(e);
    return c->seq();
  }
  uint64_t LastSeq() const { return seq_; }
  // A whole attempt: every episode, then JobFinished.
  void RunToTheEnd(const wire::JobAssignment& a) {
    Batch(a.job_id(), a.attempt(), 0, kEpisodes);
    Finished(a.job_id(), a.attempt(), true, kEpisodes);
  }

  // What the coordinator sent since the last call, sorted by kind.
  struct Inbox {
    std::vector<wire::JobAssignment> assignments;
    std::vector<wire::BatchAck> acks;
    std::vector<int64_t> stops;
    std::vector<int32_t> periods;  // each heartbeat's interval_ms
  };
  Inbox Drain() {
    Inbox in;
    while (auto frame = socket_->Receive(1)) {
      wire::Envelope e;
      if (!DecodeEnvelope(*frame, &e)) continue;
      if (e.has_assignment()) in.assignments.push_back(e.assignment());
      if (e.has_ack()) in.acks.push_back(e.ack());
      if (e.has_stop_job()) in.stops.push_back(e.stop_job().job_id());
      if (e.has_heartbeat()) in.periods.push_back(e.heartbeat().interval_ms());
    }
    return in;
  }

  void SendRaw(wire::Envelope e) { Send(e); }

 private:
  void Send(wire::Envelope& e) { ASSERT_TRUE(socket_->Send(EncodeEnvelope(e))); }
  TransportContext& ctx_;
  std::unique_ptr<DealerSocket> socket_;
  std::string name_;
  int slots_;
  uint64_t seq_ = 0;
};

class JobLifecycleTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = std::move(Store::Open(":memory:")).value();
    store_->SetWriteFaultsForTesting(
        [this](std::string_view op) { return failing_.count(std::string(op)) > 0; });
    coordinator_ = NewCoordinator();
  }

  // The coordinator dies and a new one starts on the same store (at a new inproc endpoint:
  // inproc does not reconnect); `workers` reconnect to it.
  void Restart(const std::vector<FakeWorker*>& workers) {
    coordinator_.reset();
    coordinator_ = NewCoordinator();
    for (FakeWorker* w : workers) w->Connect(endpoint_);
  }

  std::unique_ptr<Coordinator> NewCoordinator() {
    CoordinatorOptions options;
    options.stall_seconds = stall_seconds_;
    options.max_heartbeats_per_second = max_heartbeats_;
    options.jobs_ahead = jobs_ahead_;
    options.schedule_share = 0;  // each round decides at once, however long the last took
    options.heartbeat_interval = 1.0;
    options.liveness = 3;  // a worker silent for 3 s is lost; a lease lasts 6 s
    options.max_attempts = 3;
    options.flap_failures = 3;
    options.environments = {{"qlearning", "MountainCar-v0"}};
    auto c = std::make_unique<Coordinator>(ctx_, *store_, test::TestAlgorithms(), options,
                                           [this] { return now_; });
    endpoint_ = "inproc://job-lifecycle-test-" + std::to_string(++incarnation_);
    EXPECT_TRUE(c->Bind(endpoint_).ok());
    EXPECT_TRUE(c->Recover().ok());
    client_ = std::make_unique<DealerSocket>(ctx_, "client");
    EXPECT_TRUE(client_->Connect(endpoint_).ok());
    return c;
  }

  void Round() { ASSERT_TRUE(coordinator_->RunOnce(5).ok()); }
  // `seconds` of rounds a quarter second apart, `w` heartbeating with `running` listed in each.
  void PassListing(double seconds, FakeWorker& w,
                   const std::vector<std::pair<int64_t, int>>& running) {
    for (double t = 0; t < seconds; t += 0.25) {
      now_ += 0.25;
      w.Heartbeat(running, static_cast<int>(running.size()));
      Round();
    }
  }
  // `seconds` of rounds a quarter second apart, the `alive` workers heartbeating in each.
  void Pass(double seconds, const std::vector<FakeWorker*>& alive = {}) {
    for (double t = 0; t < seconds; t += 0.25) {
      now_ += 0.25;
      for (FakeWorker* w : alive) w->Heartbeat();
      Round();
    }
  }

  // Sends a request as a client and returns the reply the next round gives.
  wire::Envelope Ask(wire::Envelope request) {
    EXPECT_TRUE(client_->Send(EncodeEnvelope(request)));
    Round();
    wire::Envelope reply;
    auto frame = client_->Receive(1000);
    EXPECT_TRUE(frame.has_value());
    if (frame) {
      EXPECT_TRUE(DecodeEnvelope(*frame, &reply));
    }
    return reply;
  }
  int64_t Submit(const std::string& spec = kTwoJobs) {
    wire::Envelope e;
    e.mutable_submit()->set_spec_yaml(spec);
    const wire::Envelope reply = Ask(e);
    EXPECT_TRUE(reply.has_submit_reply()) << reply.DebugString();
    return reply.submit_reply().sweep_id();
  }
  wire::StatusReply Status() {
    wire::Envelope e;
    e.mutable_status_query();
    return Ask(e).status_reply();
  }
  wire::CancelReply Cancel(int64_t sweep) {
    wire::Envelope e;
    e.mutable_cancel()->set_sweep_id(sweep);
    return Ask(e).cancel_reply();
  }
  std::unique_ptr<FakeWorker> Worker(const std::string& name, int slots = 1) {
    return std::make_unique<FakeWorker>(ctx_, endpoint_, name, slots);
  }
  // Registers `w` and returns the assignments the same round gave it.
  std::vector<wire::JobAssignment> Join(FakeWorker& w) {
    w.Heartbeat();
    Round();
    return w.Drain().assignments;
  }

  JobStatus Stored(int64_t job) { return store_->GetJob(job)->status; }
  int64_t StoredAttempts(int64_t job) { return store_->GetJob(job)->attempts; }
  const Job* InMemory(int64_t job) { return coordinator_->jobs().Find(job); }

  double stall_seconds_ = 600;
  double max_heartbeats_ = 1000;
  int jobs_ahead_ = 0;
  std::string endpoint_;
  int incarnation_ = 0;
  double now_ = 1000.0;
  std::set<std::string> failing_;  // store operations that fail while named here
  TransportContext ctx_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<Coordinator> coordinator_;
  std::unique_ptr<DealerSocket> client_;
};

// Successive halving over three configurations, 9 episodes, eta 3: rungs at 1 and 3.
constexpr const char* kHalving = R"(name: halving
algorithm: qlearning
episodes: 9
parameters:
  alpha: [0.1, 0.2, 0.3]
scheduler:
  type: successive_halving
  min_episodes: 1
  window: 1
)";

// A sweep's new jobs are held by id until they start: the table reads from the store only
// the few it reaches (at most 64 at a time), counts the rest, and holds them so again after a
// restart; a cancel ends them all in the store at once.
TEST_F(JobLifecycleTest, QueuedJobsAreHeldByIdUntilTheyStart) {
  const int64_t sweep = Submit(R"(name: many
algorithm: qlearning
episodes: 4
repeats: 500
parameters:
  alpha: [0.1, 0.2]
)");
  const JobTable& table = coordinator_->jobs();
  EXPECT_EQ(table.held_by_id(), 1000u);
  EXPECT_EQ(table.queued(), 1000u);
  EXPECT_EQ(table.JobsIn(sweep), 1000u);
  EXPECT_EQ(InMemory(1), nullptr);
  auto w = Worker("w1", 2);
  const auto started = Join(*w);
  ASSERT_EQ(started.size(), 2u);
  EXPECT_EQ(started[0].job_id(), 1);
  EXPECT_EQ(started[1].job_id(), 2);
  EXPECT_EQ(started[0].params_json(), store_->GetJob(1)->job.params_json);
  EXPECT_EQ(started[1].seed(), store_->GetJob(2)->job.seed);
  EXPECT_EQ(table.held_by_id(), 1000u - 64u) << "the first 64 were read, not all";
  EXPECT_EQ(table.JobsIn(sweep), 1000u);
  EXPECT_EQ(InMemory(64)->state, JobState::kQueued);
  EXPECT_EQ(InMemory(65), nullptr);
  // Its ETA counts the jobs held by id as whole jobs of its sweep.
  const std::vector<JobSteps> costs = table.Costs(sweep);
  ASSERT_EQ(costs.size(), 65u);
  EXPECT_EQ(costs.back().count, 936);
  EXPECT_EQ(costs.back().planned, 4);

  Restart({w.get()});
  const JobTable& again = coordinator_->jobs();
  EXPECT_EQ(again.held_by_id(), 998u) << "after a restart, all that never started";
  EXPECT_EQ(again.JobsIn(sweep), 1000u);

  EXPECT_EQ(Cancel(sweep).cancelled(), 998);
  Round();
  EXPECT_EQ(again.held_by_id(), 0u);
  EXPECT_EQ(Stored(500), JobStatus::kCancelled);
  EXPECT_EQ(Stored(1000), JobStatus::kCancelled);
  // With the 2 that ran, leased since the restart: cancelled at once.
  EXPECT_EQ(Status().sweeps(0).cancelled(), 1000);
}

// Under max_concurrent a finishing job (its end reported, some of its episodes still to come)
// holds its place: the store and status count it as running, so the next job starts only once
// it is done.
TEST_F(JobLifecycleTest, AFinishingJobCountsAgainstMaxConcurrent) {
  Submit(R"(name: limited
algorithm: qlearning
episodes: 4
max_concurrent: 1
parameters:
  alpha: [0.1, 0.2]
)");
  auto w = Worker("w1", 2);
  const auto first = Join(*w);
  ASSERT_EQ(first.size(), 1u);
  w->Batch(first[0].job_id(), first[0].attempt(), 0, 2);
  w->Finished(first[0].job_id(), first[0].attempt(), true, 4);  // 2 episodes still to come
  Round();
  w->Heartbeat({{first[0].job_id(), first[0].attempt()}});
  Round();
  EXPECT_EQ(InMemory(first[0].job_id())->state, JobState::kFinishing);
  EXPECT_EQ(Stored(first[0].job_id()), JobStatus::kRunning);
  EXPECT_TRUE(w->Drain().assignments.empty()) << "the finishing job still counts";
  w->Batch(first[0].job_id(), first[0].attempt(), 2, 2);
  Round();
  Round();
  EXPECT_EQ(Stored(first[0].job_id()), JobStatus::kDone);
  EXPECT_EQ(w->Drain().assignments.size(), 1u) << "the next starts once it is done";
}

TEST_F(JobLifecycleTest, AtARungJobsPauseUntilItIsCompleteThenTheBestGoesOnFromItsCheckpoint) {
  Submit(kHalving);
  auto w = Worker("w", 2);
  auto got = Join(*w);
  ASSERT_EQ(got.size(), 2u);
  for (const auto& a : got) EXPECT_EQ(a.pause_after(), 1);
  w->PauseAt(got[0], 0, 1, -50);  // job 1
  w->PauseAt(got[1], 0, 1, -10);  // job 2
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kPaused);
  EXPECT_EQ(Stored(2), JobStatus::kPaused);
  EXPECT_EQ(store_->GetJob(1)->episodes_stored, 1);
  EXPECT_EQ(InMemory(1)->state, JobState::kPaused);
  // Job 3 takes the freed slot; nothing is decided while it runs.
  auto in = w->Drain();
  ASSERT_EQ(in.assignments.size(), 1u);
  EXPECT_EQ(in.assignments[0].job_id(), 3);
  w->PauseAt(in.assignments[0], 0, 1, -30);
  Round();
  // The rung is complete: the top max(1, 3 / 3) = 1, job 2, resumes from its checkpoint to the
  // next rung; the others stop there.
  EXPECT_EQ(Stored(1), JobStatus::kStopped);
  EXPECT_EQ(Stored(3), JobStatus::kStopped);
  EXPECT_EQ(InMemory(1), nullptr);
  auto results = store_->Results(1);
  EXPECT_EQ((*results)[0].error,
            "successive_halving: rung 1 (episode 1): ranked 3 of 3 by the mean reward of the last "
            "1 episodes (-50.0); the top 1 went on");
  in = w->Drain();
  ASSERT_EQ(in.assignments.size(), 1u);
  const wire::JobAssignment resumed = in.assignments[0];
  EXPECT_EQ(resumed.job_id(), 2);
  EXPECT_EQ(resumed.attempt(), 2);
  EXPECT_EQ(resumed.pause_after(), 3);
  EXPECT_EQ(resumed.checkpoint_episodes(), 1);
  EXPECT_EQ(resumed.checkpoint(), "state after 1");
  // Alone at rung 2, it goes on at once, then runs to the end.
  w->PauseAt(resumed, 1, 3, -5);
  Round();
  in = w->Drain();
  ASSERT_EQ(in.assignments.size(), 1u);
  EXPECT_EQ(in.assignments[0].pause_after(), 0);
  w->Batch(2, in.assignments[0].attempt(), 3, 6);
  w->Finished(2, in.assignments[0].attempt(), true, 9);
  Round();
  EXPECT_EQ(Stored(2), JobStatus::kDone);
  const wire::SweepStatus s = Status().sweeps(0);
  EXPECT_EQ(s.done(), 1);
  EXPECT_EQ(s.stopped(), 2);
  EXPECT_EQ(s.episodes_total(), 9 + 1 + 1);  // the stopped jobs count what they ran
  EXPECT_TRUE(coordinator_->Idle());
}

TEST_F(JobLifecycleTest, APauseAtNoRungOrWithoutASchedulerIsAFalseClaim) {
  Submit(kHalving);
  auto w = Worker("w", 1);
  auto a = Join(*w).at(0);
  w->Batch(1, a.attempt(), 0, 2);
  w->Finished(1, a.attempt(), true, 2, false, "", /*paused=*/true);  // 2 is no rung
  Round();
  EXPECT_EQ(coordinator_->invalid_claims(), 1);
  EXPECT_NE(Stored(1), JobStatus::kPaused);
  // Running to the end when it should have paused at its rung is false too.
  a = w->Drain().assignments.at(0);
  w->Batch(a.job_id(), a.attempt(), 0, 9);
  w->Finished(a.job_id(), a.attempt(), true, 9);
  Round();
  EXPECT_EQ(coordinator_->invalid_claims(), 1) << "9 episodes is the whole job: done is true";
}

TEST_F(JobLifecycleTest, APauseInASweepWithoutASchedulerIsAFalseClaim) {
  Submit();
  auto w = Worker("w", 1);
  const auto a = Join(*w).at(0);
  EXPECT_EQ(a.pause_after(), 0);
  w->Batch(a.job_id(), a.attempt(), 0, 1);
  w->Finished(a.job_id(), a.attempt(), true, 1, false, "", /*paused=*/true);
  Round();
  EXPECT_EQ(coordinator_->invalid_claims(), 1);
  EXPECT_EQ(Stored(1), JobStatus::kRunning) << "its next attempt";
}

TEST_F(JobLifecycleTest, PausedJobsSurviveARestartAndTheRungIsDecidedTheSameWay) {
  Submit(kHalving);
  auto w = Worker("w", 2);
  auto got = Join(*w);
  w->PauseAt(got[0], 0, 1, -50);
  w->PauseAt(got[1], 0, 1, -10);
  Round();
  ASSERT_EQ(Stored(2), JobStatus::kPaused);
  auto in = w->Drain();
  ASSERT_EQ(in.assignments.size(), 1u);
  Restart({w.get()});
  EXPECT_EQ(InMemory(1)->state, JobState::kPaused);
  EXPECT_TRUE(InMemory(3)->leased());
  w->Heartbeat({{3, in.assignments[0].attempt()}});
  Round();
  w->PauseAt(in.assignments[0], 0, 1, -30);
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kStopped);
  EXPECT_EQ(Stored(3), JobStatus::kStopped);
  in = w->Drain();
  ASSERT_EQ(in.assignments.size(), 1u);
  EXPECT_EQ(in.assignments[0].job_id(), 2);
  EXPECT_EQ(in.assignments[0].pause_after(), 3);
}

// A job promoted from rung 1 stores episodes up to rung 2 and a checkpoint before it, and the
// coordinator dies before it hears the pause there. Resumed from that checkpoint, the job pauses
// at rung 2 again: it is decided there as it would have been, not run past it.
TEST_F(JobLifecycleTest, AJobWhosePauseWasLostInACrashPausesThereAgainFromAnEarlierCheckpoint) {
  Submit(kHalving);
  auto w = Worker("w", 2);
  auto got = Join(*w);
  w->PauseAt(got[0], 0, 1, -50);
  w->PauseAt(got[1], 0, 1, -10);
  Round();
  w->PauseAt(w->Drain().assignments.at(0), 0, 1, -30);  // job 3: rung 1 is complete
  Round();
  const wire::JobAssignment resumed = w->Drain().assignments.at(0);
  ASSERT_EQ(resumed.job_id(), 2);
  ASSERT_EQ(resumed.pause_after(), 3);
  w->Batch(2, resumed.attempt(), 1, 1);
  w->Checkpoint(2, resumed.attempt(), 2);
  Round();
  w->Batch(2, resumed.attempt(), 2, 1);  // its rung's last episode, stored; its pause never heard
  Round();
  ASSERT_EQ(store_->GetJob(2)->episodes_stored, 3);
  Restart({w.get()});
  Pass(7, {w.get()});  // it does not list the job: the lease ends and the job runs again
  bool again = false;
  for (const auto& a : w->Drain().assignments) {
    if (a.job_id() != 2) continue;
    again = true;
    EXPECT_EQ(a.checkpoint_episodes(), 2);
    EXPECT_EQ(a.pause_after(), 3) << "the rung it passed unheard";
  }
  EXPECT_TRUE(again);
}

// A state sent for a job that waits to be taken back after a restart is not acknowledged: its
// worker sends it again once it has taken the job back, and it is kept then. Dropped, a job
// paused at its rung would have lost its state there.
TEST_F(JobLifecycleTest, AStateSentBeforeItsJobIsTakenBackIsKeptWhenSentAgain) {
  Submit(kHalving);
  auto w = Worker("w", 1);
  const auto a = Join(*w).at(0);
  w->Batch(1, a.attempt(), 0, 1);
  Round();
  w->Drain();
  Restart({w.get()});
  ASSERT_TRUE(InMemory(1)->leased());
  const uint64_t seq = w->Checkpoint(1, a.attempt(), 1);
  Round();
  EXPECT_TRUE(w->Drain().acks.empty()) << "its worker must send it again";
  EXPECT_FALSE(store_->GetCheckpoint(1)->has_value());
  w->Heartbeat({{1, a.attempt()}}, 1);  // takes it back
  Round();
  w->Checkpoint(1, a.attempt(), 1, seq);  // the same message, resent
  Round();
  const auto in = w->Drain();
  ASSERT_EQ(in.acks.size(), 1u);
  EXPECT_EQ(in.acks[0].batch_seq(), seq);
  EXPECT_EQ((*store_->GetCheckpoint(1))->second, "state after 1");
}

// Two members of one seed; a generation every 2 of their 4 episodes.
constexpr const char* kPbtPair = R"(name: pair
algorithm: qlearning
episodes: 4
seed: 3
method: pbt
parameters:
  alpha: {uniform: [0.1, 0.9]}
pbt:
  population: 2
  interval: 2
  mutations:
    alpha: {uniform: [0.1, 0.9]}
)";

// A member paused at its generation without its state there (the checkpoint its pause came with
// was lost) runs again to that generation before it is decided: the decision does not depend on
// which states a crash kept.
TEST_F(JobLifecycleTest, APbtMemberPausedWithoutItsStateRunsAgainToItBeforeTheGenerationIsDecided) {
  Submit(kPbtPair);
  auto w = Worker("w", 2);
  const auto got = Join(*w);
  ASSERT_EQ(got.size(), 2u);
  w->PauseAt(got[0], 0, 2, -50);
  // Its episodes as PauseAt sends them, but its state never arrives.
  w->Batch(got[1].job_id(), got[1].attempt(), 0, 2, [](wire::Episode* ep) {
    ep->set_total_reward(-40);
    ep->set_steps(40);
    ep->set_reached_goal(true);
  });
  w->Finished(got[1].job_id(), got[1].attempt(), true, 2, false, "", /*paused=*/true);
  Round();
  auto in = w->Drain();
  ASSERT_EQ(in.assignments.size(), 1u);
  const wire::JobAssignment again = in.assignments[0];
  EXPECT_EQ(again.job_id(), got[1].job_id());
  EXPECT_EQ(again.pause_after(), 2) << "the generation it paused at without its state";
  EXPECT_TRUE(store_->Lineage(1)->size() <= 2u) << "generation 1 is not decided yet";
  w->PauseAt(again, 0, 2, -40);
  Round();
  in = w->Drain();
  EXPECT_EQ(in.assignments.size(), 2u) << "decided with both states: both go on";
  for (const auto& a : in.assignments) EXPECT_EQ(a.checkpoint_episodes(), 2);
}

// A worker forgets a job's end once it is acknowledged: the ack waits until the job's
// transition is in the store, so a coordinator lost before writing it hears the end again.
TEST_F(JobLifecycleTest, AJobsEndIsAcknowledgedOnlyOnceItsTransitionIsStored) {
  Submit(kHalving);
  auto w = Worker("w", 3);
  auto got = Join(*w);
  ASSERT_EQ(got.size(), 3u);
  const auto acked = [](const std::vector<wire::BatchAck>& acks, uint64_t seq) {
    return std::count_if(acks.begin(), acks.end(),
                         [&](const wire::BatchAck& a) { return a.batch_seq() == seq; });
  };
  failing_ = {"mark paused"};
  w->PauseAt(got[0], 0, 1, -50);
  const uint64_t end = w->LastSeq();
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
  EXPECT_EQ(acked(w->Drain().acks, end), 0) << "acknowledged before it was stored";
  failing_.clear();
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kPaused);
  EXPECT_EQ(acked(w->Drain().acks, end), 1);
}

TEST_F(JobLifecycleTest, ACancelEndsPausedJobsAndAFailedWriteOfAPauseOrStopIsRetried) {
  Submit(kHalving);
  auto w = Worker("w", 3);
  auto got = Join(*w);
  ASSERT_EQ(got.size(), 3u);
  failing_ = {"mark paused"};
  w->PauseAt(got[0], 0, 1, -50);
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
  EXPECT_EQ(InMemory(1)->state, JobState::kPaused);
  failing_.clear();
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kPaused);
  w->PauseAt(got[1], 0, 1, -10);
  failing_ = {"mark stopped"};
  w->PauseAt(got[2], 0, 1, -30);
  Round();
  EXPECT_EQ(InMemory(1)->state, JobState::kStopped);
  EXPECT_EQ(Stored(1), JobStatus::kPaused);
  EXPECT_TRUE(w->Drain().assignments.empty()) << "nothing starts while a write waits";
  failing_.clear();
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kStopped);
  EXPECT_EQ(Stored(3), JobStatus::kStopped);
  // Job 2 was promoted: queued or running; cancelled with the sweep either way.
  Cancel(1);
  auto in = w->Drain();
  for (const auto& a : in.assignments) w->Finished(a.job_id(), a.attempt(), true, 1, true);
  Pass(1, {w.get()});
  EXPECT_EQ(Stored(2), JobStatus::kCancelled);
}

// Resuming after a rung is a new attempt (results of the paused one are stale), but not a
// failure: it spends none of the job's --max-attempts, in memory or after a restart.
TEST_F(JobLifecycleTest, ResumesAfterRungsSpendNoneOfTheJobsAttempts) {
  Submit(R"(name: one
algorithm: qlearning
episodes: 27
parameters: {alpha: 0.5}
scheduler: {type: successive_halving, min_episodes: 1, window: 1}
)");  // rungs at 1, 3 and 9; alone, it is promoted at each
  auto w = Worker("w", 1);
  auto a = Join(*w).at(0);
  int64_t done = 0;
  for (const int64_t rung : {1, 3, 9}) {
    ASSERT_EQ(a.pause_after(), rung);
    w->PauseAt(a, done, rung, -20);
    done = rung;
    Round();
    a = w->Drain().assignments.at(0);
  }
  EXPECT_EQ(a.attempt(), 4);
  EXPECT_EQ(a.pause_after(), 0);
  // The coordinator restarts; w is silent, the lease ends and the job starts again: attempt 5,
  // the second that is not a resume (the store's rung says how many were).
  Restart({w.get()});
  Pass(7);
  a = Join(*w).at(0);
  ASSERT_EQ(a.attempt(), 5);
  w->Finished(1, a.attempt(), false, 0, false, "boom");
  Round();
  a = w->Drain().assignments.at(0);
  EXPECT_EQ(a.attempt(), 6) << "5 attempts, 3 of them resumes: retried";
  w->Finished(1, a.attempt(), false, 0, false, "boom");
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kFailed) << "6 attempts, 3 of them resumes";
}

TEST_F(JobLifecycleTest, APausedJobIsCancelledWithItsSweep) {
  Submit(kHalving);
  auto w = Worker("w", 1);
  auto a = Join(*w).at(0);
  w->PauseAt(a, 0, 1, -50);
  Round();
  ASSERT_EQ(Stored(1), JobStatus::kPaused);
  auto in = w->Drain();
  ASSERT_EQ(in.assignments.size(), 1u);
  Cancel(1);
  EXPECT_EQ(Stored(1), JobStatus::kCancelled);
  EXPECT_EQ(InMemory(1), nullptr);
}

TEST_F(JobLifecycleTest, QueuedJobStartsOnAFreeSlotAndTheStoreSaysRunning) {
  Submit();
  EXPECT_EQ(Stored(1), JobStatus::kQueued);
  auto w = Worker("w1");
  const auto got = Join(*w);
  ASSERT_EQ(got.size(), 1u);  // one slot, one job
  EXPECT_EQ(got[0].job_id(), 1);
  EXPECT_EQ(got[0].attempt(), 1);
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
  EXPECT_EQ(StoredAttempts(1), 1);
  EXPECT_EQ(Stored(2), JobStatus::kQueued);
  EXPECT_EQ(InMemory(1)->state, JobState::kRunning);
  EXPECT_EQ(InMemory(1)->worker, "w1");
}

TEST_F(JobLifecycleTest, RunningJobIsDoneOnceAllItsEpisodesAreStoredAndLeavesTheTable) {
  Submit();
  auto w = Worker("w1");
  const auto got = Join(*w);
  ASSERT_EQ(got.size(), 1u);
  w->RunToTheEnd(got[0]);
  Round();
  const auto in = w->Drain();
  ASSERT_EQ(in.acks.size(), 2u);  // the batch and the JobFinished
  EXPECT_EQ(Stored(1), JobStatus::kDone);
  EXPECT_EQ(store_->GetJob(1)->episodes_stored, kEpisodes);
  EXPECT_EQ(InMemory(1), nullptr);
  // The freed slot took the next job in the same round.
  ASSERT_EQ(in.assignments.size(), 1u);
  EXPECT_EQ(in.assignments[0].job_id(), 2);
}

TEST_F(JobLifecycleTest, JobFinishedBeforeItsLastEpisodesIsFinishingUntilTheyArrive) {
  Submit();
  auto w = Worker("w1");
  const auto a = Join(*w).at(0);
  w->Batch(1, a.attempt(), 0, 2);
  w->Finished(1, a.attempt(), true, kEpisodes);
  Round();
  EXPECT_EQ(InMemory(1)->state, JobState::kFinishing);
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
  EXPECT_TRUE(w->Drain().assignments.empty());  // the slot is still taken
  w->Batch(1, a.attempt(), 2, 2);
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kDone);
  EXPECT_EQ(InMemory(1), nullptr);
}

TEST_F(JobLifecycleTest, FailedJobIsRetriedFirstThenFailsAfterItsLastAttempt) {
  Submit();
  auto w = Worker("w1");
  auto a = Join(*w).at(0);
  for (int attempt = 1; attempt <= 3; ++attempt) {
    ASSERT_EQ(a.job_id(), 1) << "a retry goes before job 2";
    ASSERT_EQ(a.attempt(), attempt);
    w->Finished(1, attempt, false, 0, false, "boom " + std::to_string(attempt));
    Round();
    const auto in = w->Drain();
    if (attempt < 3) {
      EXPECT_EQ(Stored(1), JobStatus::kRunning);  // started again in the same round
      ASSERT_EQ(in.assignments.size(), 1u);
      a = in.assignments[0];
    } else {
      EXPECT_EQ(Stored(1), JobStatus::kFailed);
      EXPECT_EQ(store_->GetJob(1)->attempts, 3);
      auto results = store_->Results(1);
      EXPECT_EQ((*results)[0].error, "boom 3");
      ASSERT_EQ(in.assignments.size(), 0u) << "three failures in a row: w1 is flapping";
    }
  }
}

TEST_F(JobLifecycleTest, ARetriedJobGetsItsAttemptsAgainFromEpisodeZeroThroughARestart) {
  Submit();
  auto w = Worker("w1");
  auto a = Join(*w).at(0);
  for (int attempt = 1; attempt <= 3; ++attempt) {
    w->Batch(1, attempt, 0, 2);
    w->Finished(1, attempt, false, 0, false, "boom " + std::to_string(attempt));
    Round();
    const auto in = w->Drain();
    if (!in.assignments.empty()) a = in.assignments[0];
  }
  ASSERT_EQ(Stored(1), JobStatus::kFailed);
  wire::Envelope retry;
  retry.mutable_retry()->set_sweep_id(1);
  retry.mutable_retry()->add_job_ids(2);  // queued, not failed: refused, nothing changed
  EXPECT_EQ(Ask(retry).error().code(), wire::Error::BAD_REQUEST);
  retry.mutable_retry()->clear_job_ids();
  const wire::Envelope reply = Ask(retry);
  ASSERT_TRUE(reply.has_retry_reply()) << reply.DebugString();
  ASSERT_EQ(reply.retry_reply().requeued_size(), 1);
  EXPECT_EQ(reply.retry_reply().requeued(0), 1);
  EXPECT_EQ(Stored(1), JobStatus::kQueued);
  EXPECT_EQ(store_->GetJob(1)->episodes_stored, 0);
  // The renewed attempts are the store's, so a coordinator that restarts keeps them.
  Restart({});
  auto w2 = Worker("w2");
  a = Join(*w2).at(0);
  for (int attempt = 4; attempt <= 6; ++attempt) {
    ASSERT_EQ(a.job_id(), 1);
    ASSERT_EQ(a.attempt(), attempt);
    EXPECT_EQ(a.checkpoint_episodes(), 0) << "a retry starts from episode 0";
    w2->Finished(1, attempt, false, 0, false, "again " + std::to_string(attempt));
    Round();
    const auto in = w2->Drain();
    if (attempt < 6) {
      EXPECT_EQ(Stored(1), JobStatus::kRunning) << attempt;
      ASSERT_EQ(in.assignments.size(), 1u);
      a = in.assignments[0];
    }
  }
  EXPECT_EQ(Stored(1), JobStatus::kFailed);
  EXPECT_EQ(StoredAttempts(1), 6);
}

TEST_F(JobLifecycleTest, WorkerThatFailsThreeJobsInARowGetsNoMoreWork) {
  Submit(std::string(kTwoJobs) + "seeds: [1, 2]\n");  // 4 jobs
  auto bad = Worker("bad");
  auto a = Join(*bad).at(0);
  for (int i = 0; i < 3; ++i) {
    bad->Finished(a.job_id(), a.attempt(), false, 0, false, "broken");
    Round();
    const auto in = bad->Drain();
    if (i < 2) {
      a = in.assignments.at(0);
    } else {
      EXPECT_TRUE(in.assignments.empty());
    }
  }
  Pass(2, {bad.get()});
  EXPECT_TRUE(bad->Drain().assignments.empty());
  EXPECT_EQ(Stored(1), JobStatus::kFailed);  // its three attempts were all on `bad`
  auto good = Worker("good", 4);
  EXPECT_EQ(Join(*good).size(), 3u);
}

TEST_F(JobLifecycleTest, AJobsOwnFailuresNeverSetItsWorkerAsideAndABreachIsNotRetried) {
  Submit(std::string(kTwoJobs) + "seeds: [1, 2]\n");  // 4 jobs
  auto w = Worker("w");
  auto a = Join(*w).at(0);
  // Job 1 fails by its own doing on each of its 3 attempts: failed, and w goes on.
  for (int attempt = 1; attempt <= 3; ++attempt) {
    ASSERT_EQ(a.job_id(), 1);
    w->Finished(1, attempt, false, 0, false, "it exited with code 1", false,
                wire::JobFinished::FAULT_JOB);
    Round();
    a = w->Drain().assignments.at(0);
  }
  EXPECT_EQ(Stored(1), JobStatus::kFailed);
  // Job 2 breaks its program's protocol: failed at its first attempt, and w still goes on.
  ASSERT_EQ(a.job_id(), 2);
  w->Finished(2, 1, false, 0, false, "line 1: not a JSON object", false,
              wire::JobFinished::FAULT_CONTRACT);
  Round();
  EXPECT_EQ(Stored(2), JobStatus::kFailed);
  EXPECT_EQ(store_->GetJob(2)->attempts, 1);
  EXPECT_NE((*store_->Results(1))[1].error.find("line 1: not a JSON object (not retried"),
            std::string::npos);
  EXPECT_EQ(w->Drain().assignments.at(0).job_id(), 3);
}

TEST_F(JobLifecycleTest, AWorkersOwnFailuresSetItAsideWhateverItRuns) {
  Submit(std::string(kTwoJobs) + "seeds: [1, 2]\n");  // 4 jobs
  auto w = Worker("w");
  auto a = Join(*w).at(0);
  for (int i = 0; i < 3; ++i) {
    w->Finished(a.job_id(), a.attempt(), false, 0, false, "cannot make the job's directory", false,
                wire::JobFinished::FAULT_WORKER);
    Round();
    const auto in = w->Drain();
    if (i < 2) a = in.assignments.at(0);
    if (i == 2) {
      EXPECT_TRUE(in.assignments.empty()) << "three of its own failures in a row";
    }
  }
}

TEST_F(JobLifecycleTest, AMessageProtobufCannotParseIsAcknowledgedAndFailsItsAttempt) {
  Submit();
  auto w = Worker("w");
  const auto a = Join(*w).at(0);
  // A metric's name that is not UTF-8, as a worker that did not cut its texts would send it.
  w->Batch(1, a.attempt(), 0, 2, [](wire::Episode* ep) {
    wire::Metric* m = ep->add_metrics();
    m->set_name("bad\xff");
    m->set_value(1);
  });
  const uint64_t seq = w->LastSeq();
  Round();
  const auto in = w->Drain();
  ASSERT_EQ(in.acks.size(), 1u) << "answered, so it is not sent for ever";
  EXPECT_EQ(in.acks[0].batch_seq(), seq);
  EXPECT_EQ(in.stops, std::vector<int64_t>{1});
  EXPECT_EQ(store_->GetJob(1)->episodes_stored, 0);
  // The attempt is over; the job runs again, as attempt 2.
  ASSERT_EQ(in.assignments.size(), 1u);
  EXPECT_EQ(in.assignments[0].job_id(), 1);
  EXPECT_EQ(in.assignments[0].attempt(), 2);
}

TEST_F(JobLifecycleTest, SilentWorkerIsLostAfterItsLivenessAndItsJobRunsElsewhere) {
  Submit();
  auto w1 = Worker("w1");
  auto w2 = Worker("w2");
  ASSERT_EQ(Join(*w1).size(), 1u);
  ASSERT_EQ(Join(*w2).size(), 1u);
  // w2 has job 2; w1 (job 1) falls silent. Within the deadline nothing happens.
  Pass(2.75, {w2.get()});
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
  EXPECT_EQ(coordinator_->live_workers(), 2u);
  Pass(0.75, {w2.get()});
  EXPECT_EQ(coordinator_->live_workers(), 1u);
  EXPECT_EQ(Stored(1), JobStatus::kQueued);
  EXPECT_EQ(InMemory(1)->state, JobState::kQueued);
  // A third worker takes it, as attempt 2.
  auto w3 = Worker("w3");
  const auto got = Join(*w3);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].job_id(), 1);
  EXPECT_EQ(got[0].attempt(), 2);
  // The lost worker's late results are not stored.
  w1->Batch(1, 1, 0, kEpisodes);
  Round();
  EXPECT_EQ(store_->GetJob(1)->episodes_stored, 0);
  EXPECT_GT(coordinator_->dropped_messages(), 0);
}

TEST_F(JobLifecycleTest, ALargeFleetIsAskedToBeatLessOftenAndIsJudgedByThatPeriod) {
  max_heartbeats_ = 2;  // 6 workers: every 3 s
  coordinator_ = NewCoordinator();
  Submit();
  std::vector<std::unique_ptr<FakeWorker>> fleet;
  std::vector<FakeWorker*> all;
  for (int i = 0; i < 6; ++i) {
    fleet.push_back(Worker("w" + std::to_string(i)));
    all.push_back(fleet.back().get());
    if (i < 5) (void)Join(*fleet.back());
  }
  // The sixth learns the period as it joins.
  fleet[5]->Heartbeat();
  Round();
  EXPECT_EQ(fleet[5]->Drain().periods, std::vector<int32_t>({3000}));
  Pass(3, all);  // the coordinator beats every 3 s too, saying so
  EXPECT_EQ(fleet[5]->Drain().periods, std::vector<int32_t>({3000}));
  EXPECT_EQ(fleet[0]->Drain().periods, std::vector<int32_t>({3000}));
  // Silent for 6 s (past 3 x 1 s, within 3 x 3 s): still live, its job running.
  std::vector<FakeWorker*> others(all.begin() + 1, all.end());
  for (int i = 0; i < 2; ++i) Pass(3, others);
  EXPECT_EQ(coordinator_->live_workers(), 6u);
  EXPECT_EQ(InMemory(1)->attempt, 1);
  Pass(3.5, others);
  EXPECT_EQ(coordinator_->live_workers(), 5u);
  EXPECT_EQ(InMemory(1)->attempt, 2);  // taken back, and given to a free worker
  // The fleet halves: asked its own period again (0), and judged by 3 s a while yet.
  for (int i = 1; i < 4; ++i) {
    wire::Envelope bye;
    bye.mutable_goodbye()->set_worker("w" + std::to_string(i));
    fleet[static_cast<size_t>(i)]->SendRaw(bye);
  }
  Round();
  EXPECT_EQ(coordinator_->live_workers(), 2u);
  (void)fleet[4]->Drain();
  Pass(2, {});
  Pass(2, {fleet[4].get()});
  EXPECT_EQ(coordinator_->live_workers(), 2u);  // w5 silent 4 s: judged by 3 x 3 s yet
  const auto periods = fleet[4]->Drain().periods;
  ASSERT_FALSE(periods.empty());
  EXPECT_EQ(periods.back(), 0);
}

// A sweep's jobs once they are known to be short: each worker holds one more than its slots,
// waiting there, so a slot is refilled without the coordinator's round trip. Not before, and
// not for a sweep whose jobs took longer.
TEST_F(JobLifecycleTest, OnceItsJobsAreShortAWorkerHoldsOneMoreThanItsSlotsWaiting) {
  jobs_ahead_ = 1;
  coordinator_ = NewCoordinator();
  Submit("name: short\nalgorithm: qlearning\nepisodes: 4\nrepeats: 10\n");
  auto w = Worker("w1", 1);
  auto got = Join(*w);
  // Unknown yet: one job, as many as its slot.
  for (int ended = 0; ended < JobTable::kShortJobsSeen; ++ended) {
    ASSERT_EQ(got.size(), 1u) << "after " << ended << " jobs ended";
    now_ += 0.1;  // each job 0.1 s long
    w->RunToTheEnd(got[0]);
    Round();
    got = w->Drain().assignments;
  }
  // Four ended within a second each: the next comes with one more to wait behind it.
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(coordinator_->jobs().JobsOn("w1"), 2u);
  Pass(0.5, {w.get()});
  EXPECT_TRUE(w->Drain().assignments.empty()) << "never more than one waiting";
  w->RunToTheEnd(got[0]);
  Round();
  EXPECT_EQ(w->Drain().assignments.size(), 1u) << "the one ended is replaced";
}

TEST_F(JobLifecycleTest, ASweepOfLongerJobsGetsNoMoreThanItsWorkersSlots) {
  jobs_ahead_ = 1;
  coordinator_ = NewCoordinator();
  Submit("name: long\nalgorithm: qlearning\nepisodes: 4\nrepeats: 10\n");  // 2 s each
  auto v = Worker("w2", 1);
  auto long_jobs = Join(*v);
  for (int ended = 0; ended < JobTable::kShortJobsSeen + 2; ++ended) {
    ASSERT_LE(long_jobs.size(), 1u) << "after " << ended << " long jobs ended";
    if (long_jobs.empty()) break;
    now_ += 2;
    v->RunToTheEnd(long_jobs[0]);
    Round();
    long_jobs = v->Drain().assignments;
  }
}

// What a worker's heartbeats say it holds is checked against what it was given.
TEST_F(JobLifecycleTest, AnAssignmentItsWorkerNeverListsGoesBackWithNoAttemptSpent) {
  Submit();
  auto w = Worker("w1", 2);
  ASSERT_EQ(Join(*w).size(), 2u);
  // Heartbeats sent before the assignments arrived do not list them: within the grace (3 s)
  // and one interval after it, the jobs stay where they are.
  PassListing(3.75, *w, {{1, 1}});
  EXPECT_EQ(Stored(2), JobStatus::kRunning);
  EXPECT_TRUE(w->Drain().assignments.empty());
  PassListing(0.5, *w, {{1, 1}});
  // Job 2 was never listed: queued again, its start undone; job 1, listed, stays. The worker
  // gets no new job for the grace.
  EXPECT_EQ(Stored(2), JobStatus::kQueued);
  EXPECT_EQ(StoredAttempts(2), 0);
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
  EXPECT_TRUE(w->Drain().assignments.empty());
  PassListing(3, *w, {{1, 1}});
  // Then it is given again, with the same attempt (the first never counted).
  const auto again = w->Drain().assignments;
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].job_id(), 2);
  EXPECT_EQ(again[0].attempt(), 1);
  EXPECT_EQ(StoredAttempts(2), 1);
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
  EXPECT_EQ(coordinator_->missed_assignments(), 1);
  const wire::StatusReply status = Status();
  EXPECT_EQ(status.missed_assignments(), 1);
  ASSERT_EQ(status.worker_notes_size(), 1);
  EXPECT_EQ(status.worker_notes(0).worker(), "w1");
  EXPECT_EQ(status.worker_notes(0).missed_assignments(), 1);
  // Listed now, it runs to the end there.
  PassListing(5, *w, {{1, 1}, {2, 1}});
  EXPECT_EQ(coordinator_->missed_assignments(), 1);
  w->RunToTheEnd(again[0]);
  Round();
  EXPECT_EQ(Stored(2), JobStatus::kDone);
}

TEST_F(JobLifecycleTest, AHeartbeatIsReadToItsFirst16384Jobs) {
  Submit();
  auto w = Worker("w1", 2);
  ASSERT_EQ(Join(*w).size(), 2u);
  // Job 1 listed first, job 2 after 16,384 entries of nothing: only job 1 counts as listed.
  std::vector<std::pair<int64_t, int>> running = {{1, 1}};
  for (int i = 0; i < 16383; ++i) running.emplace_back(1000000 + i, 1);
  running.emplace_back(2, 1);
  PassListing(4.5, *w, running);
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
  EXPECT_EQ(Stored(2), JobStatus::kQueued);
  EXPECT_EQ(coordinator_->missed_assignments(), 1);
}

TEST_F(JobLifecycleTest, AWorkerThatSaysItIsFullGetsNoJob) {
  Submit();
  // Busy with jobs that are not ours (or claiming so): no slot of it is free.
  auto full = Worker("full", 1);
  full->Heartbeat({}, /*busy=*/1);
  Round();
  EXPECT_TRUE(full->Drain().assignments.empty());
  EXPECT_EQ(Status().free_slots(), 0);
  auto real = Worker("real", 2);
  EXPECT_EQ(Join(*real).size(), 2u);
  // Once it says a slot is free, it is one.
  real->Drain();
  EXPECT_EQ(Status().worker_notes(0).busy_elsewhere(), 1);
}

TEST_F(JobLifecycleTest, AWorkerThatLosesThreeAssignmentsInARowGetsNoMoreAndOthersComeFirst) {
  Submit(R"(name: many
algorithm: qlearning
episodes: 4
parameters:
  alpha: [0.1, 0.2, 0.3, 0.4]
)");
  auto taker = Worker("a-taker", 1);  // takes jobs, lists none
  ASSERT_EQ(Join(*taker).size(), 1u);
  // Each miss holds it back longer (3 s, then 6 s); the third makes it flap.
  size_t given = 1;
  std::vector<double> misses_at;
  for (int round = 0; round < 160; ++round) {  // 40 s
    PassListing(0.25, *taker, {});
    given += taker->Drain().assignments.size();
    if (coordinator_->missed_assignments() > static_cast<int64_t>(misses_at.size())) {
      misses_at.push_back(now_);
    }
  }
  EXPECT_EQ(given, 3u);
  ASSERT_EQ(misses_at.size(), 3u);
  EXPECT_GE(misses_at[1] - misses_at[0], 3 + 4);  // held back 3 s, then 4 s to be missed
  EXPECT_GE(misses_at[2] - misses_at[1], 6 + 4);
  // Flapping: nothing more for it; an honest worker takes the jobs.
  auto honest = Worker("b-honest", 4);
  const auto got = Join(*honest);
  EXPECT_EQ(got.size(), 4u);
  for (const auto& a : got) EXPECT_EQ(a.attempt(), 1) << a.job_id();
  PassListing(5, *taker, {});
  EXPECT_TRUE(taker->Drain().assignments.empty());
}

TEST_F(JobLifecycleTest, AJobItsWorkerListedAndThenDropsIsRetried) {
  Submit();
  auto w = Worker("w1", 2);
  ASSERT_EQ(Join(*w).size(), 2u);
  PassListing(1, *w, {{1, 1}, {2, 1}});
  PassListing(4.5, *w, {{1, 1}});  // job 2 gone from its list: not a lost message, a failure
  const auto again = w->Drain().assignments;
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].job_id(), 2);
  EXPECT_EQ(again[0].attempt(), 2);
  EXPECT_EQ(coordinator_->missed_assignments(), 0);
}

TEST_F(JobLifecycleTest, AJobListedByAWorkerItWasTakenFromIsToldToStop) {
  Submit();
  auto w1 = Worker("w1");
  ASSERT_EQ(Join(*w1).size(), 1u);
  // w1 falls silent, is lost, and job 1 goes to w2 as attempt 2.
  auto w2 = Worker("w2");
  ASSERT_EQ(Join(*w2).size(), 1u);
  Pass(3.5, {w2.get()});
  auto w3 = Worker("w3");
  ASSERT_EQ(Join(*w3)[0].attempt(), 2);
  // w1 comes back still running attempt 1: its results would be refused; it is told to stop.
  w1->Heartbeat({{1, 1}}, 1);
  Round();
  EXPECT_EQ(w1->Drain().stops, std::vector<int64_t>{1});
}

TEST_F(JobLifecycleTest, AJobSilentFarPastItsPaceIsTakenBackAsAStall) {
  stall_seconds_ = 20;
  coordinator_ = NewCoordinator();
  Submit();
  auto w = Worker("w1", 2);
  const auto got = Join(*w);
  ASSERT_EQ(got.size(), 2u);
  // Job 1 sends an episode every 3 s (its pace: 10 x 3 s = 30 s of silence allowed); job 2
  // one episode, then nothing. Both stay listed.
  for (int i = 0; i < 3; ++i) {
    w->Batch(1, 1, i, 1);
    if (i == 0) w->Batch(2, 1, 0, 1);
    PassListing(3, *w, {{1, 1}, {2, 1}});
  }
  PassListing(14, *w, {{1, 1}, {2, 1}});  // job 2 silent 23 s; job 1 17 s
  EXPECT_EQ(coordinator_->stalled_jobs(), 1);
  const auto inbox = w->Drain();
  EXPECT_EQ(inbox.stops, std::vector<int64_t>{2});
  EXPECT_EQ(InMemory(2)->error.rfind("stalled on w1: nothing from it for", 0), 0u)
      << InMemory(2)->error;
  ASSERT_EQ(inbox.assignments.size(), 1u);  // its slot is free again: a retry, as attempt 2
  EXPECT_EQ(inbox.assignments[0].attempt(), 2);
  // Job 1 keeps its pace's allowance: 25 s of silence is under 30 s.
  PassListing(8, *w, {{1, 1}, {2, 2}});
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
  EXPECT_EQ(coordinator_->stalled_jobs(), 1);
  PassListing(6, *w, {{1, 1}, {2, 2}});
  EXPECT_EQ(coordinator_->stalled_jobs(), 2);
}

TEST_F(JobLifecycleTest, ALongPauseOfTheCoordinatorItselfLosesNoWorker) {
  Submit();
  auto w = Worker("w1");
  ASSERT_EQ(Join(*w).size(), 1u);
  now_ += 10;  // one round 10 s late: a stalled coordinator, not silent workers
  Round();
  EXPECT_EQ(coordinator_->live_workers(), 1u);
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
}

// After a restart: a running job waits for its worker, which takes it back with the attempt the
// store recorded; a job nobody takes back is queued when the lease ends.
TEST_F(JobLifecycleTest, RestartLeasesRunningJobsUntilTheirWorkersTakeThemBack) {
  Submit();
  auto w1 = Worker("w1");
  auto w2 = Worker("w2");
  const auto a1 = Join(*w1).at(0);
  const auto a2 = Join(*w2).at(0);
  w1->Batch(a1.job_id(), a1.attempt(), 0, 1);
  Round();
  w1->Drain();

  Restart({w1.get(), w2.get()});  // the store keeps both jobs running
  EXPECT_TRUE(InMemory(1)->leased());
  EXPECT_TRUE(InMemory(2)->leased());
  // A batch of a leased job is stored by nobody and not acknowledged: its worker keeps it.
  w1->Batch(a1.job_id(), a1.attempt(), 1, 1);
  Round();
  EXPECT_TRUE(w1->Drain().acks.empty());
  // w1 says it runs job 1, attempt 1: it takes it back. w2 claims the wrong attempt.
  w1->Heartbeat({{a1.job_id(), a1.attempt()}});
  w2->Heartbeat({{a2.job_id(), a2.attempt() + 1}});
  Round();
  EXPECT_FALSE(InMemory(1)->leased());
  EXPECT_TRUE(InMemory(2)->leased());
  EXPECT_TRUE(w2->Drain().assignments.empty()) << "nothing queued while job 2 is leased";
  w1->Batch(a1.job_id(), a1.attempt(), 1, 3);
  w1->Finished(a1.job_id(), a1.attempt(), true, kEpisodes);
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kDone);
  EXPECT_EQ(StoredAttempts(1), 1);
  // The lease (6 s) ends: job 2 is queued and started again on a free slot.
  Pass(5.5, {w1.get(), w2.get()});
  EXPECT_EQ(Stored(2), JobStatus::kRunning);
  EXPECT_EQ(StoredAttempts(2), 1);
  Pass(0.75, {w1.get(), w2.get()});
  const auto again = w1->Drain().assignments.size() + w2->Drain().assignments.size();
  EXPECT_EQ(again, 1u);
  EXPECT_EQ(StoredAttempts(2), 2);
}

TEST_F(JobLifecycleTest, CancelEndsQueuedAndLeasedJobsAndStopsRunningOnes) {
  const int64_t sweep = Submit(std::string(kTwoJobs) + "seeds: [1, 2]\n");  // 4 jobs
  auto w = Worker("w1", 2);
  const auto got = Join(*w);
  ASSERT_EQ(got.size(), 2u);
  const wire::CancelReply reply = Cancel(sweep);
  EXPECT_EQ(reply.cancelled(), 2);
  EXPECT_EQ(reply.stopping(), 2);
  EXPECT_EQ(Stored(3), JobStatus::kCancelled);
  EXPECT_EQ(Stored(4), JobStatus::kCancelled);
  const auto in = w->Drain();
  EXPECT_EQ(in.stops, (std::vector<int64_t>{1, 2}));
  // One stops early, one fails while stopping: both end cancelled, neither is retried.
  w->Batch(1, got[0].attempt(), 0, 1);
  w->Finished(1, got[0].attempt(), true, 1, /*stopped=*/true);
  w->Finished(2, got[1].attempt(), false, 0, false, "interrupted");
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kCancelled);
  EXPECT_EQ(Stored(2), JobStatus::kCancelled);
  EXPECT_TRUE(w->Drain().assignments.empty());
  EXPECT_TRUE(coordinator_->Idle());
  EXPECT_EQ(Status().sweeps(0).cancelled(), 4);
}

TEST_F(JobLifecycleTest, CancelWhileAJobIsFinishingLetsItEndDone) {
  const int64_t sweep = Submit();
  auto w = Worker("w1", 2);
  const auto got = Join(*w);
  ASSERT_EQ(got.size(), 2u);
  w->Batch(1, got[0].attempt(), 0, 2);
  w->Finished(1, got[0].attempt(), true, kEpisodes);
  Round();
  ASSERT_EQ(InMemory(1)->state, JobState::kFinishing);
  EXPECT_EQ(Cancel(sweep).stopping(), 1);  // job 2 only: job 1 has run its course
  EXPECT_EQ(w->Drain().stops, (std::vector<int64_t>{2}));
  w->Batch(1, got[0].attempt(), 2, 2);
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kDone);
}

TEST_F(JobLifecycleTest, CancelOfALeasedJobAfterARestartEndsItWithoutRunningItAgain) {
  const int64_t sweep = Submit();
  auto w = Worker("w1", 2);
  ASSERT_EQ(Join(*w).size(), 2u);
  Restart({w.get()});
  Cancel(sweep);
  EXPECT_EQ(Stored(1), JobStatus::kCancelled);
  EXPECT_EQ(Stored(2), JobStatus::kCancelled);
  Pass(7, {w.get()});
  EXPECT_TRUE(w->Drain().assignments.empty());
  EXPECT_TRUE(coordinator_->Idle());
}

// JobFinished is kept and resent by the worker until acknowledged: the coordinator acknowledges
// it, and a resent one (the ack was lost) is acknowledged again and changes nothing.
TEST_F(JobLifecycleTest, JobFinishedIsAcknowledgedAndAResentOneChangesNothing) {
  Submit();
  auto w = Worker("w1");
  const auto a = Join(*w).at(0);
  w->Batch(1, a.attempt(), 0, kEpisodes);
  const uint64_t seq = w->Finished(1, a.attempt(), true, kEpisodes);
  Round();
  auto in = w->Drain();
  auto acked = [&](const FakeWorker::Inbox& box, uint64_t s) {
    return std::any_of(box.acks.begin(), box.acks.end(),
                       [&](const wire::BatchAck& k) { return k.batch_seq() == s; });
  };
  EXPECT_TRUE(acked(in, seq));
  ASSERT_EQ(in.assignments.size(), 1u);  // job 2 on the freed slot
  const int64_t dropped = coordinator_->dropped_messages();
  const uint64_t again = w->Finished(1, a.attempt(), true, kEpisodes);
  Round();
  in = w->Drain();
  EXPECT_TRUE(acked(in, again));
  EXPECT_TRUE(in.assignments.empty());
  EXPECT_EQ(coordinator_->dropped_messages(), dropped + 1);
  EXPECT_EQ(Stored(1), JobStatus::kDone);
  EXPECT_EQ(Stored(2), JobStatus::kRunning);
}

// After a restart the JobFinished of a leased job waits: it is not acknowledged until the worker
// (whose heartbeat still names the job) takes it back, and then it completes the job.
TEST_F(JobLifecycleTest, JobFinishedOfALeasedJobCompletesItOnceTakenBack) {
  Submit();
  auto w = Worker("w1");
  const auto a = Join(*w).at(0);
  Restart({w.get()});
  w->Batch(1, a.attempt(), 0, kEpisodes);
  w->Finished(1, a.attempt(), true, kEpisodes);
  Round();
  EXPECT_TRUE(w->Drain().acks.empty()) << "neither the batch nor the JobFinished of a leased job";
  w->Heartbeat({{1, a.attempt()}});
  Round();
  ASSERT_FALSE(InMemory(1)->leased());
  w->Batch(1, a.attempt(), 0, kEpisodes);  // both resent
  w->Finished(1, a.attempt(), true, kEpisodes);
  Round();
  EXPECT_EQ(w->Drain().acks.size(), 2u);
  EXPECT_EQ(Stored(1), JobStatus::kDone);
  EXPECT_EQ(StoredAttempts(1), 1) << "not run again";
}

// "Anything bad -> Error": ids that do not exist are NOT_FOUND, a job without episodes yet is an
// empty last page.
TEST_F(JobLifecycleTest, UnknownJobsAndSweepsAreNotFound) {
  Submit();
  wire::Envelope episodes;
  episodes.mutable_episodes_query()->set_job_id(999);
  wire::Envelope reply = Ask(episodes);
  EXPECT_EQ(reply.error().code(), wire::Error::NOT_FOUND);
  EXPECT_EQ(reply.error().message(), "no job 999");
  episodes.mutable_episodes_query()->set_job_id(1);
  reply = Ask(episodes);
  ASSERT_TRUE(reply.has_episodes_reply()) << reply.DebugString();
  EXPECT_EQ(reply.episodes_reply().episodes_size(), 0);
  EXPECT_EQ(reply.episodes_reply().next_episode(), -1);
  wire::Envelope cancel;
  cancel.mutable_cancel()->set_sweep_id(777);
  reply = Ask(cancel);
  EXPECT_EQ(reply.error().code(), wire::Error::NOT_FOUND);
  EXPECT_EQ(reply.error().message(), "no sweep 777");
  EXPECT_EQ(Stored(1), JobStatus::kQueued);  // nothing else was touched
}

// What a worker claims is checked against what the coordinator knows: a false claim is never
// stored, its attempt fails (the job runs again), the worker is told to stop it; three make the
// worker flapping.
TEST_F(JobLifecycleTest, FalseClaimsAreDroppedFailTheirAttemptAndMakeTheWorkerFlap) {
  Submit(std::string(kTwoJobs) + "seeds: [1, 2]\n");  // 4 jobs
  auto liar = Worker("liar");
  auto a = Join(*liar).at(0);
  const std::vector<std::function<void()>> lies = {
      [&] {
        liar->Batch(a.job_id(), a.attempt(), 0, 1, [](wire::Episode* e) { e->set_episode(-5); });
      },
      [&] {
        liar->Batch(a.job_id(), a.attempt(), 0, 1,
                    [](wire::Episode* e) { e->set_episode(int64_t{1} << 62); });
      },
      [&] {
        liar->Batch(a.job_id(), a.attempt(), 0, 1,
                    [](wire::Episode* e) { e->set_total_reward(-3); });  // forged, 100 steps
      },
  };
  for (size_t i = 0; i < lies.size(); ++i) {
    const int64_t job = a.job_id();
    lies[i]();
    Round();
    const auto in = liar->Drain();
    EXPECT_EQ(store_->GetJob(job)->episodes_stored, 0) << "lie " << i;
    EXPECT_EQ(in.stops, std::vector<int64_t>{job}) << "lie " << i;
    EXPECT_EQ(in.acks.size(), 1u) << "the worker may forget the batch";
    EXPECT_EQ(coordinator_->invalid_claims(), static_cast<int64_t>(i + 1));
    if (i + 1 < lies.size()) {
      ASSERT_EQ(in.assignments.size(), 1u) << "lie " << i;
      a = in.assignments[0];
      EXPECT_EQ(a.job_id(), job) << "the job runs again";
    } else {
      EXPECT_TRUE(in.assignments.empty()) << "three false claims: the liar is flapping";
    }
  }
  EXPECT_EQ(StoredAttempts(1), 3);
  EXPECT_EQ(Stored(1), JobStatus::kFailed);
  EXPECT_NE(store_->Results(1)->at(0).error.find("invalid results from worker liar: episode 0: "
                                                 "total reward -3 is not minus its 100 steps"),
            std::string::npos);
  EXPECT_EQ(Status().invalid_claims(), 3);
}

TEST_F(JobLifecycleTest, JobFinishedShortOfItsEpisodesIsAFalseClaimNotDone) {
  Submit();
  auto w = Worker("w1");
  const auto a = Join(*w).at(0);
  w->Finished(1, a.attempt(), true, 0);  // "done", with nothing to show for it
  Round();
  auto in = w->Drain();
  EXPECT_EQ(Stored(1), JobStatus::kRunning);  // again, as attempt 2, on the same (one-slot) worker
  ASSERT_EQ(in.assignments.size(), 1u);
  EXPECT_EQ(in.assignments[0].attempt(), 2);
  EXPECT_EQ(coordinator_->invalid_claims(), 1);
  // Nor "stopped" when nobody stopped it.
  w->Batch(1, 2, 0, 1);
  w->Finished(1, 2, true, 1, /*stopped=*/true);
  Round();
  in = w->Drain();
  EXPECT_EQ(coordinator_->invalid_claims(), 2);
  ASSERT_EQ(in.assignments.size(), 1u);
  EXPECT_EQ(in.assignments[0].attempt(), 3);
  // The honest attempt completes it.
  w->RunToTheEnd(in.assignments[0]);
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kDone);
}

// A poison job (one that fails the same way wherever it runs) is not handed to a third worker.
TEST_F(JobLifecycleTest, AJobThatFailsTheSameWayOnTwoWorkersIsNotTriedOnAThird) {
  Submit();
  auto z = Worker("z");
  const auto a = Join(*z).at(0);  // job 1
  auto y = Worker("y");
  ASSERT_EQ(Join(*y).at(0).job_id(), 2);
  auto w1 = Worker("a");  // idle, and first in line for a free slot
  auto w2 = Worker("b");
  EXPECT_TRUE(Join(*w1).empty());
  EXPECT_TRUE(Join(*w2).empty());
  z->Finished(1, a.attempt(), false, 0, false, "out of memory (std::bad_alloc)");
  Round();
  const auto retry = w1->Drain().assignments.at(0);
  ASSERT_EQ(retry.job_id(), 1);
  w1->Finished(1, retry.attempt(), false, 0, false, "out of memory (std::bad_alloc)");
  Round();
  EXPECT_TRUE(w2->Drain().assignments.empty());
  EXPECT_TRUE(z->Drain().assignments.empty());
  EXPECT_EQ(Stored(1), JobStatus::kFailed);
  EXPECT_EQ(StoredAttempts(1), 2);
  EXPECT_EQ(store_->Results(1)->at(0).error,
            "failed the same way on z and a: out of memory (std::bad_alloc)");
}

// The same failure twice on one worker, or two different failures, are retried as before.
TEST_F(JobLifecycleTest, TheSameFailureOnOneWorkerIsRetried) {
  Submit();
  auto w = Worker("w");
  auto a = Join(*w).at(0);
  for (int attempt = 1; attempt <= 2; ++attempt) {
    w->Finished(1, a.attempt(), false, 0, false, "boom");
    Round();
    a = w->Drain().assignments.at(0);
    EXPECT_EQ(a.attempt(), attempt + 1);
  }
}

// A batch whose insert fails is not acknowledged; the worker's resend is stored.
TEST_F(JobLifecycleTest, BatchThatCannotBeStoredIsNotAcknowledged) {
  Submit();
  auto w = Worker("w1");
  const auto a = Join(*w).at(0);
  for (const char* op : {"begin", "insert episodes", "commit"}) {
    failing_ = {op};
    w->Batch(1, a.attempt(), 0, 2);
    Round();
    EXPECT_TRUE(w->Drain().acks.empty()) << op;
    EXPECT_EQ(store_->GetJob(1)->episodes_stored, 0) << op;
  }
  failing_.clear();
  w->Batch(1, a.attempt(), 0, 2);
  Round();
  EXPECT_EQ(w->Drain().acks.size(), 1u);
  EXPECT_EQ(store_->GetJob(1)->episodes_stored, 2);
  EXPECT_EQ(coordinator_->store_failures(), 3);
}

// Each store call a transition makes, failing, leaves the transition pending: the store keeps
// the old state, status counts it, the job is not started elsewhere; once the store works the
// next round writes it.
class FailedTransitionTest : public JobLifecycleTest,
                             public ::testing::WithParamInterface<const char*> {
 protected:
  // Fails the operation for two rounds, checks the transition stays pending, then lets it write.
  void ExpectPendingThenWritten(int64_t job, JobStatus before, JobStatus after,
                                const std::function<void()>& trigger) {
    failing_ = {GetParam()};
    trigger();
    Round();
    EXPECT_EQ(Stored(job), before);
    EXPECT_GT(coordinator_->jobs().pending(), 0u);
    failing_.clear();
    EXPECT_GT(Status().pending_transitions(), 0) << "status reports it";  // this round writes it
    EXPECT_EQ(Stored(job), after);
    EXPECT_EQ(coordinator_->jobs().pending(), 0u);
  }
};

// Written by `mark queued` (begin, the update, commit).
class QueuedWriteFails : public FailedTransitionTest {};
// Written by `mark finished`.
class FinishedWriteFails : public FailedTransitionTest {};
// Written by `mark sweep cancelled` and `cancel queued` (jobs never started).
class CancelWriteFails : public FailedTransitionTest {};
// Written by `mark running`, before the assignment goes out.
class RunningWriteFails : public FailedTransitionTest {};

TEST_P(QueuedWriteFails, LostWorkersJobIsQueuedOnceTheStoreWorks) {
  Submit();
  auto w1 = Worker("w1");
  ASSERT_EQ(Join(*w1).size(), 1u);
  auto w2 = Worker("w2");
  ASSERT_EQ(Join(*w2).size(), 1u);  // job 2
  auto w3 = Worker("w3");
  // Once queued in the store, the same round starts it on w3's free slot: running again, as
  // attempt 2.
  ExpectPendingThenWritten(1, JobStatus::kRunning, JobStatus::kRunning, [&] {
    Pass(3.25, {w2.get()});  // w1 is lost inside this
    EXPECT_EQ(coordinator_->live_workers(), 1u);
    EXPECT_EQ(InMemory(1)->state, JobState::kQueued);
    EXPECT_TRUE(Join(*w3).empty()) << "not started while the store says it runs";
    EXPECT_EQ(StoredAttempts(1), 1);
  });
  EXPECT_EQ(StoredAttempts(1), 2);
  const auto got = w3->Drain().assignments;
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].job_id(), 1);
  EXPECT_EQ(got[0].attempt(), 2);
  // And it runs to the end: the job is not lost.
  w3->RunToTheEnd(got[0]);
  Round();
  EXPECT_EQ(Stored(1), JobStatus::kDone);
}

TEST_P(FinishedWriteFails, DoneJobIsMarkedDoneOnceTheStoreWorks) {
  Submit();
  auto w = Worker("w1");
  const auto a = Join(*w).at(0);
  w->Batch(1, a.attempt(), 0, kEpisodes);
  Round();
  ExpectPendingThenWritten(1, JobStatus::kRunning, JobStatus::kDone, [&] {
    w->Finished(1, a.attempt(), true, kEpisodes);
    Round();
    EXPECT_EQ(InMemory(1)->state, JobState::kDone);
    EXPECT_TRUE(w->Drain().assignments.empty()) << "nothing starts while the store is failing";
  });
  EXPECT_EQ(InMemory(1), nullptr);
}

TEST_P(FinishedWriteFails, FailedJobIsMarkedFailedOnceTheStoreWorks) {
  Submit();
  auto w = Worker("w1");
  auto a = Join(*w).at(0);
  for (int attempt = 1; attempt < 3; ++attempt) {
    w->Finished(1, attempt, false, 0, false, "boom");
    Round();
    a = w->Drain().assignments.at(0);
  }
  ExpectPendingThenWritten(1, JobStatus::kRunning, JobStatus::kFailed,
                           [&] { w->Finished(1, a.attempt(), false, 0, false, "boom"); });
}

TEST_P(QueuedWriteFails, ExpiredLeaseIsQueuedOnceTheStoreWorks) {
  Submit();
  auto w = Worker("w1");
  ASSERT_EQ(Join(*w).size(), 1u);
  Restart({});
  ExpectPendingThenWritten(1, JobStatus::kRunning, JobStatus::kQueued, [&] {
    now_ += 6;  // the lease ends (no worker heartbeats: w1 is gone)
    Round();
    EXPECT_EQ(InMemory(1)->state, JobState::kQueued);
  });
}

TEST_P(CancelWriteFails, CancelledJobsAreWrittenOnceTheStoreWorks) {
  const int64_t sweep = Submit();
  ExpectPendingThenWritten(1, JobStatus::kQueued, JobStatus::kCancelled, [&] {
    EXPECT_EQ(Cancel(sweep).cancelled(), 2);
    auto w = Worker("w1");
    EXPECT_TRUE(Join(*w).empty()) << "a cancelled job never starts";
  });
  EXPECT_EQ(Stored(2), JobStatus::kCancelled);
  EXPECT_EQ(Status().sweeps(0).cancelled(), 2);
}

// Starting is written before anything is sent: a failed write sends nothing and the job stays
// queued, to start on a later round.
TEST_P(RunningWriteFails, JobStartsOnlyOnceTheStoreSaysRunning) {
  Submit();
  failing_ = {GetParam()};
  auto w = Worker("w1");
  EXPECT_TRUE(Join(*w).empty());
  EXPECT_EQ(Stored(1), JobStatus::kQueued);
  EXPECT_EQ(InMemory(1)->state, JobState::kQueued);
  failing_.clear();
  const auto got = Join(*w);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].attempt(), 1);
  EXPECT_EQ(Stored(1), JobStatus::kRunning);
}

std::string OperationName(const ::testing::TestParamInfo<const char*>& info) {
  std::string name = info.param;
  for (char& c : name) {
    if (c == ' ') c = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(EachStoreCall, QueuedWriteFails,
                         ::testing::Values("begin", "mark queued", "commit"), OperationName);
INSTANTIATE_TEST_SUITE_P(EachStoreCall, FinishedWriteFails,
                         ::testing::Values("begin", "mark finished", "commit"), OperationName);
INSTANTIATE_TEST_SUITE_P(EachStoreCall, CancelWriteFails,
                         ::testing::Values("begin", "mark sweep cancelled", "cancel queued",
                                           "commit"),
                         OperationName);
INSTANTIATE_TEST_SUITE_P(EachStoreCall, RunningWriteFails,
                         ::testing::Values("begin", "mark running", "commit"), OperationName);

// The ETA from environment steps: two jobs of 100 episodes whose episodes get shorter as they
// learn (500 steps each for the first 10, then 50), one running, one queued. What is truly left
// after 60 episodes of the first: its 40 at 50 steps, and the second whole (10 x 500 + 90 x 50),
// 11,500 steps; at the 600 steps a second stored lately, 19.2 s. Counting episodes (140 left at
// the 10 a second stored lately) would say 14 s, and at first 158 s.
TEST_F(JobLifecycleTest, TheEtaComesFromStepsAndFollowsEpisodesThatGetShorter) {
  Submit(R"(name: eta
algorithm: qlearning
episodes: 100
max_steps: 1000
parameters:
  alpha: [0.1, 0.2]
)");
  auto w = Worker("w");
  const std::vector<wire::JobAssignment> got = Join(*w);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(Status().sweeps(0).eta_seconds(), -1) << "nothing seen yet: unknown";
  const auto send = [&](int64_t k, double seconds) {
    const int64_t steps = k < 10 ? 500 : 50;
    w->Batch(got[0].job_id(), got[0].attempt(), k, 1, [&](wire::Episode* ep) {
      ep->set_steps(steps);
      ep->set_total_reward(-static_cast<double>(steps));
      ep->set_reached_goal(true);  // under the step limit
    });
    now_ += seconds;
    w->Heartbeat({{got[0].job_id(), got[0].attempt()}}, 1);
    Round();
  };
  for (int64_t k = 0; k < 10; ++k) send(k, 1.0);
  // The rate window (5 s) holds 6 rounds of 500 steps: 600 a second. Every episode so far was
  // long: 90 left at 500 and a whole job (5,000 run, 45,000 to come) for the queued one.
  EXPECT_EQ(Status().sweeps(0).episodes_stored(), 10);
  EXPECT_NEAR(Status().sweeps(0).eta_seconds(), (90 * 500.0 + 50000.0) / 600.0, 0.01);
  for (int64_t k = 10; k < 60; ++k) send(k, 0.09);
  // 4.5 s later the window holds the last long episode and 50 short ones: 3,000 steps, 600 a
  // second; the running job's recent cost has forgotten the long ones.
  const double recent = 50 + 450 * std::pow(0.9, 50);
  const double eta = Status().sweeps(0).eta_seconds();
  EXPECT_NEAR(eta, (40 * recent + (7500 + 40 * recent)) / 600.0, 0.01);
  EXPECT_NEAR(eta, 11500.0 / 600.0, 0.5);  // the truth, within 3% (episodes: 27% short)
}

// A worker that says goodbye gives back what it was running at once, no attempt spent, and the
// job goes first to the next worker.
TEST_F(JobLifecycleTest, AWorkerThatSaysGoodbyeGivesItsJobBackAtOnceWithNoAttemptSpent) {
  Submit();
  auto w1 = Worker("w1");
  const std::vector<wire::JobAssignment> got = Join(*w1);
  ASSERT_EQ(got.size(), 1u);
  w1->Batch(got[0].job_id(), got[0].attempt(), 0, 2);
  Round();
  wire::Envelope bye;
  bye.mutable_goodbye()->set_worker("w1");
  w1->SendRaw(bye);
  Round();
  EXPECT_EQ(Stored(got[0].job_id()), JobStatus::kQueued);
  EXPECT_EQ(Status().workers(), 0);
  auto w2 = Worker("w2");
  const std::vector<wire::JobAssignment> again = Join(*w2);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].job_id(), got[0].job_id());  // first in line
  // Three goodbyes in a row never fail it: leaving is not failing.
  for (int i = 0; i < 3; ++i) {
    w2->SendRaw(bye);
    Round();
    const std::vector<wire::JobAssignment> next = Join(*w2);
    ASSERT_EQ(next.size(), 1u);
  }
  EXPECT_EQ(Stored(got[0].job_id()), JobStatus::kRunning);
}

}  // namespace
}  // namespace mcsweep
