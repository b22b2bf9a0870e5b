#include "coordinator/coordinator.h"

#include <gtest/gtest.h>

#include <thread>

#include "tests/coordinator/test_algorithms.h"

namespace mcsweep {
namespace {

AlgorithmParams Algorithms() { return test::TestAlgorithms(); }

// A coordinator on inproc over an in-memory store, served from a thread.
class CoordinatorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = std::move(Store::Open(":memory:")).value();
    coordinator_ = std::make_unique<Coordinator>(ctx_, *store_, Algorithms(), CoordinatorOptions{});
    ASSERT_TRUE(coordinator_->Bind(kEndpoint).ok());
  }
  void Serve() {
    thread_ = std::thread([this] { (void)coordinator_->Run(stop_); });
  }
  void TearDown() override {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  StatusOr<wire::Envelope> Ask(wire::Envelope e) { return Request(ctx_, kEndpoint, e, 5000); }

  static constexpr const char* kEndpoint = "inproc://coordinator-test";
  TransportContext ctx_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<Coordinator> coordinator_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST_F(CoordinatorTest, EpisodesArePagedInOrder) {
  auto params = ResolveParams("qlearning", Algorithms()["qlearning"], {});
  ASSERT_TRUE(store_->CreateSweep({"s", "qlearning", "x", 50, 0, 0, "", {}, {}}, {{*params, 1}}).ok());
  std::vector<EpisodeResult> rows(50);
  for (int i = 0; i < 50; ++i) rows[i].episode = i, rows[i].total_reward = -i;
  ASSERT_TRUE(store_->Begin().ok());
  ASSERT_TRUE(store_->InsertEpisodes(1, rows).ok());
  ASSERT_TRUE(store_->Commit().ok());
  Serve();

  std::vector<int64_t> seen;
  int64_t from = 0;
  int pages = 0;
  while (from >= 0 && pages < 10) {
    wire::Envelope q;
    q.mutable_episodes_query()->set_job_id(1);
    q.mutable_episodes_query()->set_from_episode(from);
    q.mutable_episodes_query()->set_limit(20);
    auto reply = Ask(q);
    ASSERT_TRUE(reply.ok()) << reply.status().message();
    ASSERT_TRUE(reply->has_episodes_reply());
    for (const wire::Episode& e : reply->episodes_reply().episodes()) seen.push_back(e.episode());
    from = reply->episodes_reply().next_episode();
    ++pages;
  }
  EXPECT_EQ(pages, 3);  // 20 + 20 + 10
  ASSERT_EQ(seen.size(), 50u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(seen[i], i);
}

TEST_F(CoordinatorTest, WrongVersionAndUnexpectedMessagesGetErrorsAndAreCounted) {
  Serve();
  wire::Envelope hb;
  hb.mutable_ack();  // only coordinators send acks
  auto r = Ask(hb);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->has_error());
  DealerSocket raw(ctx_, "raw");
  ASSERT_TRUE(raw.Connect(kEndpoint).ok());
  wire::Envelope old;
  old.mutable_status_query();
  old.set_version(7);
  raw.Send(old.SerializeAsString());
  auto reply = raw.Receive(5000);
  ASSERT_TRUE(reply.has_value());
  wire::Envelope e;
  ASSERT_TRUE(DecodeEnvelope(*reply, &e));
  EXPECT_EQ(e.error().code(), wire::Error::VERSION);
  wire::Envelope status;
  status.mutable_status_query();
  auto s = Ask(status);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->status_reply().dropped_messages(), 2);
}

constexpr const char* kCyclicSpec =
    "name: q\nalgorithm: qlearning\nepisodes: 10\nparameters: &p\n  alpha: *p\n";

TEST_F(CoordinatorTest, ACyclicAliasGetsAnErrorReplyAndTheCoordinatorGoesOnServing) {
  Serve();
  wire::Envelope submit;
  submit.mutable_submit()->set_spec_yaml(kCyclicSpec);
  submit.mutable_submit()->set_file_name("q.yaml");
  auto r = Ask(submit);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_TRUE(r->has_error());
  EXPECT_EQ(r->error().code(), wire::Error::BAD_REQUEST);
  EXPECT_EQ(r->error().message().rfind("q.yaml:5: parameters.alpha: an alias inside", 0), 0u)
      << r->error().message();
  wire::Envelope status;
  status.mutable_status_query();
  auto s = Ask(status);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->has_status_reply());
  EXPECT_EQ(s->status_reply().sweeps_size(), 0);
}

TEST_F(CoordinatorTest, AStoredCyclicFileIsReadAtRestartWithoutACrash) {
  // A database written by a version that stored the file: the restart parses it again.
  auto params = ResolveParams("qlearning", Algorithms()["qlearning"], {});
  ASSERT_TRUE(
      store_->CreateSweep({"q", "qlearning", kCyclicSpec, 10, 0, 0, "", {}, {}}, {{*params, 1}}).ok());
  Coordinator restarted(ctx_, *store_, Algorithms(), CoordinatorOptions{});
  ASSERT_TRUE(restarted.Recover().ok());
  ASSERT_TRUE(restarted.Bind("inproc://coordinator-test-restart").ok());
  std::atomic<bool> stop{false};
  std::thread serve([&] { (void)restarted.Run(stop); });
  wire::Envelope status;
  status.mutable_status_query();
  auto s = Request(ctx_, "inproc://coordinator-test-restart", status, 5000);
  stop = true;
  serve.join();
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->status_reply().sweeps_size(), 1);
}

}  // namespace
}  // namespace mcsweep
