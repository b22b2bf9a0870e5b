// The worker loop against a fake coordinator on inproc: a ROUTER socket the test drives by hand,
// registering the worker, assigning one job and acknowledging what it sends. The worker's clock
// is injected and advances by a fixed step each time it is read, so its cadences (checkpoints,
// batches, heartbeats) fire after a known number of readings whatever the machine's speed, and
// the assertions are on what the worker sends, never on its log.
#include "worker/worker_loop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <thread>
#include <vector>

#include "common/file_system.h"
#include "common/params.h"
#include "common/transport.h"
#include "tests/testutil.h"

namespace mcsweep {
namespace {

// What the fake coordinator received for its one job.
struct Received {
  std::vector<int64_t> episodes;  // in arrival order
  // Each checkpoint's episodes, and how many episodes had arrived before it.
  std::vector<std::pair<int64_t, size_t>> checkpoints;
  bool finished = false;
  wire::JobFinished finish;
};

class WorkerLoopTest : public ::testing::Test {
 protected:
  // Runs one job of `algorithm` with `overrides` through a worker taking checkpoints every
  // `checkpoint_seconds` of its clock, to its JobFinished (bounded: 60 s of real time).
  // `adjust` changes the worker's options and the assignment before they are used.
  using Adjust = std::function<void(WorkerOptions&, wire::JobAssignment&)>;
  Received RunJob(const std::string& algorithm,
                  const std::vector<std::pair<std::string, ParamValue>>& overrides,
                  double checkpoint_seconds, bool skip_model = false,
                  const Adjust& adjust = nullptr) {
    const std::string endpoint = "inproc://worker-loop-test-" + std::to_string(++endpoints_);
    RouterSocket coordinator(ctx_);
    EXPECT_TRUE(coordinator.Bind(endpoint).ok());
    WorkerOptions options;
    options.endpoint = endpoint;
    options.name = "w";
    options.checkpoint_seconds = checkpoint_seconds;
    options.clock = test::SteppingClock(0.05, 1000);  // each reading 50 ms after the one before
    wire::JobAssignment assignment;
    assignment.set_job_id(1);
    assignment.set_attempt(1);
    assignment.set_algorithm(algorithm);
    assignment.set_seed(3);
    assignment.set_skip_model(skip_model);
    if (auto info = FindTrainer(algorithm); info.ok()) {
      auto params = ResolveParams(algorithm, (*info)->params, overrides);
      EXPECT_TRUE(params.ok()) << params.status().message();
      if (params.ok()) assignment.set_params_json(params->ToJson());
    }
    if (adjust) adjust(options, assignment);
    worker_ = std::make_unique<Worker>(ctx_, options);
    std::atomic<bool> stop{false};
    std::thread running([&] { EXPECT_TRUE(worker_->Run(stop).ok()); });

    Received got;
    bool assigned = false;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!got.finished && std::chrono::steady_clock::now() < deadline) {
      if (!coordinator.Poll(20)) continue;
      while (auto m = coordinator.Receive()) {
        wire::Envelope e;
        if (!DecodeEnvelope(m->payload, &e)) continue;
        wire::Envelope reply;
        if (e.has_heartbeat()) {
          reply.mutable_heartbeat();
          if (!assigned) {
            coordinator.Send(m->peer, false, EncodeEnvelope(reply));
            *reply.mutable_assignment() = assignment;
            assigned = true;
          }
        } else if (e.has_batch()) {
          for (const wire::Episode& ep : e.batch().episodes()) got.episodes.push_back(ep.episode());
          reply.mutable_ack()->set_batch_seq(e.batch().batch_seq());
        } else if (e.has_checkpoint()) {
          got.checkpoints.emplace_back(e.checkpoint().episodes(), got.episodes.size());
          reply.mutable_ack()->set_batch_seq(e.checkpoint().seq());
        } else if (e.has_finished()) {
          got.finished = true;
          got.finish = e.finished();
          reply.mutable_ack()->set_batch_seq(e.finished().seq());
        }
        if (reply.body_case() != wire::Envelope::BODY_NOT_SET) {
          coordinator.Send(m->peer, false, EncodeEnvelope(reply));
        }
      }
    }
    stop = true;
    running.join();
    return got;
  }

  TransportContext ctx_;
  std::unique_ptr<Worker> worker_;
  int endpoints_ = 0;
};

// A disk that fails under a program job's resume checkpoint fails that job with the file and
// the reason, before any program starts; the worker goes on (Run ends OK when told to stop).
class FullDisk : public FileSystem {
 public:
  StatusOr<std::string> ReadFile(const std::string& path, size_t) override {
    return Status::IoError("cannot read " + path + ": No space left on device");
  }
  Status WriteFile(const std::string& path, std::string_view) override {
    ++writes;
    return Status::IoError("cannot write " + path + ": No space left on device");
  }
  int writes = 0;
};

TEST_F(WorkerLoopTest, AFailingDiskUnderAProgramsResumeCheckpointFailsItsJobWithTheReason) {
  FullDisk disk;
  test::TempDir dir;
  const Received got =
      RunJob("program", {}, 30, false, [&](WorkerOptions& o, wire::JobAssignment& a) {
        o.files = &disk;
        o.programs = {{"toy", "/nonexistent/never-started"}};
        o.work_dir = dir.path().string();
        a.set_program("toy");
        a.set_params_json(R"({"episodes":4,"x":1})");
        a.set_checkpoint("its state after episode 2");
        a.set_checkpoint_episodes(2);
      });
  ASSERT_TRUE(got.finished);
  EXPECT_FALSE(got.finish.ok());
  EXPECT_EQ(disk.writes, 1);
  EXPECT_NE(got.finish.error().find("resume.checkpoint: No space left on device"),
            std::string::npos)
      << got.finish.error();
  EXPECT_TRUE(got.episodes.empty());
}

// Its checkpoint (an A2C critic of 1,024 x 1,024 with its Adam moments: about 12 MB) would not
// fit half a frame: none is sent, each is counted, and the job runs to its end undisturbed.
TEST_F(WorkerLoopTest, ACheckpointTooBigForAFrameIsCountedAndNotSent) {
  const Received got = RunJob("a2c",
                              {{"episodes", int64_t{12}},
                               {"max_steps", int64_t{20}},
                               {"critic_hidden", std::vector<int64_t>{1024, 1024}}},
                              0.2);
  ASSERT_TRUE(got.finished);
  EXPECT_TRUE(got.finish.ok()) << got.finish.error();
  EXPECT_EQ(got.finish.episodes(), 12);
  EXPECT_TRUE(got.checkpoints.empty());
  EXPECT_GE(worker_->checkpoints_too_big(), 1);
  EXPECT_EQ(worker_->checkpoints_taken(), 0);
  ASSERT_EQ(got.episodes.size(), 12u);
  for (int64_t i = 0; i < 12; ++i) EXPECT_EQ(got.episodes[i], i);
}

// A job done sends its trained agent with its JobFinished: the model its trainer would save
// (the same bytes as a standalone run's, seed and parameters alike); none when told to skip it.
TEST_F(WorkerLoopTest, AJobDoneSendsItsModelUnlessToldToSkipIt) {
  const std::vector<std::pair<std::string, ParamValue>> overrides = {
      {"episodes", int64_t{15}}, {"max_steps", int64_t{300}}, {"bins", int64_t{8}}};
  const Received sent = RunJob("qlearning", overrides, 0);
  ASSERT_TRUE(sent.finished);
  ASSERT_TRUE(sent.finish.ok()) << sent.finish.error();
  const TrainerInfo* info = *FindTrainer("qlearning");
  auto trainer = info->create(*ResolveParams("qlearning", info->params, overrides), 3);
  RunTrainer(*trainer, 15, [](const EpisodeResult&) { return true; });
  EXPECT_EQ(sent.finish.model(), trainer->SaveModel());
  const Received skipped = RunJob("qlearning", overrides, 0, /*skip_model=*/true);
  ASSERT_TRUE(skipped.finished);
  EXPECT_TRUE(skipped.finish.ok());
  EXPECT_TRUE(skipped.finish.model().empty());
}

// A checkpoint that fits goes out on the clock's cadence, after the batch holding its episodes.
TEST_F(WorkerLoopTest, CheckpointsGoOutOnTheCadenceAfterTheirEpisodes) {
  const Received got =
      RunJob("qlearning", {{"episodes", int64_t{12}}, {"max_steps", int64_t{200}}}, 0.2);
  ASSERT_TRUE(got.finished);
  EXPECT_EQ(got.finish.episodes(), 12);
  ASSERT_FALSE(got.checkpoints.empty());
  EXPECT_EQ(worker_->checkpoints_too_big(), 0);
  EXPECT_GE(worker_->checkpoints_taken(), static_cast<int64_t>(got.checkpoints.size()));
  for (const auto& [after, arrived] : got.checkpoints) {
    EXPECT_GT(after, 0);
    EXPECT_LT(after, 12);
    EXPECT_GE(static_cast<int64_t>(arrived), after) << "a checkpoint before its episodes";
  }
  // Without a cadence, none.
  const Received none =
      RunJob("qlearning", {{"episodes", int64_t{12}}, {"max_steps", int64_t{200}}}, 0);
  ASSERT_TRUE(none.finished);
  EXPECT_TRUE(none.checkpoints.empty());
  EXPECT_EQ(worker_->checkpoints_taken(), 0);
}

// When a fake coordinator at `endpoint` received each heartbeat within `seconds` (real time,
// seconds from its start); it answers each with a heartbeat asking `asked_ms` (0: nothing asked).
std::vector<double> HeartbeatsWithin(TransportContext& ctx, const std::string& endpoint,
                                     double seconds, int asked_ms) {
  RouterSocket coordinator(ctx);
  EXPECT_TRUE(coordinator.Bind(endpoint).ok());
  std::vector<double> beats;
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (!coordinator.Poll(10)) continue;
    while (auto m = coordinator.Receive()) {
      wire::Envelope e;
      if (!DecodeEnvelope(m->payload, &e) || !e.has_heartbeat()) continue;
      beats.push_back(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      wire::Envelope reply;
      reply.mutable_heartbeat()->set_interval_ms(asked_ms);
      coordinator.Send(m->peer, false, EncodeEnvelope(reply));
    }
  }
  return beats;
}

// A large fleet's coordinator asks a longer period: the worker beats at it, and goes back to its
// own, beating at once, when it connects again (to a coordinator that restarted, which must
// learn what it runs before the lease on its jobs ends).
TEST_F(WorkerLoopTest, AWorkerBeatsAtThePeriodAskedUntilItReconnects) {
  test::TempDir dir;
  const std::string endpoint = "ipc://" + (dir.path() / "c.sock").string();
  WorkerOptions options;
  options.endpoint = endpoint;
  options.name = "w";
  options.heartbeat_interval = 0.05;
  Worker worker(ctx_, options);
  std::atomic<bool> stop{false};
  std::thread running([&] { EXPECT_TRUE(worker.Run(stop).ok()); });
  // Asked 2 s: from a second after the first beat (time enough to have read the ask, however
  // busy the machine) to the end, at most one more (at 0.05 s it would be 30 or more).
  const std::vector<double> paced = HeartbeatsWithin(ctx_, endpoint, 3.0, 2000);
  ASSERT_GE(paced.size(), 1u);
  EXPECT_LE(std::count_if(paced.begin(), paced.end(),
                          [&paced](double t) { return t > paced.front() + 1.0; }),
            1);
  // The coordinator comes back, asking nothing: beats at 0.05 s again, from the first moment.
  const std::vector<double> own = HeartbeatsWithin(ctx_, endpoint, 1.5, 0);
  EXPECT_GE(own.size(), 5u);
  stop = true;
  running.join();
}

}  // namespace
}  // namespace mcsweep
