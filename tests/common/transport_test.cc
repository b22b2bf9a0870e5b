#include "common/transport.h"

#include <gtest/gtest.h>

#include <thread>

#include "common/rng.h"

namespace mcsweep {
namespace {

TEST(TransportTest, LoopbackEndpoints) {
  EXPECT_TRUE(IsLoopbackEndpoint("tcp://127.0.0.1:5555"));
  EXPECT_TRUE(IsLoopbackEndpoint("tcp://127.0.0.1:*"));
  EXPECT_TRUE(IsLoopbackEndpoint("tcp://127.1.2.3:80"));
  EXPECT_TRUE(IsLoopbackEndpoint("tcp://localhost:5555"));
  EXPECT_TRUE(IsLoopbackEndpoint("tcp://[::1]:5555"));
  EXPECT_TRUE(IsLoopbackEndpoint("inproc://x"));
  EXPECT_TRUE(IsLoopbackEndpoint("ipc:///tmp/x"));
  EXPECT_FALSE(IsLoopbackEndpoint("tcp://*:5555"));
  EXPECT_FALSE(IsLoopbackEndpoint("tcp://0.0.0.0:5555"));
  EXPECT_FALSE(IsLoopbackEndpoint("tcp://10.0.0.5:5555"));
  EXPECT_FALSE(IsLoopbackEndpoint("tcp://eth0:5555"));
  EXPECT_FALSE(IsLoopbackEndpoint("tcp://[::]:5555"));
}

TEST(TransportTest, EnvelopeRoundTripsWithTheCurrentVersion) {
  wire::Envelope e;
  e.mutable_ack()->set_job_id(7);
  e.mutable_ack()->set_batch_seq(9);
  const std::string frame = EncodeEnvelope(e);
  wire::Envelope back;
  ASSERT_TRUE(DecodeEnvelope(frame, &back));
  EXPECT_EQ(back.version(), static_cast<uint32_t>(wire::VERSION_CURRENT));
  EXPECT_EQ(back.ack().batch_seq(), 9u);
}

// Seeded random frames and mutations of valid ones: decoding either fails or yields an
// envelope, never crashes (run under the sanitizers, this is the decoder's fuzz test).
TEST(TransportTest, DecodingRandomAndMutatedFramesNeverCrashes) {
  Rng rng(1234);
  wire::Envelope valid;
  wire::EpisodeBatch* b = valid.mutable_batch();
  b->set_job_id(3);
  for (int i = 0; i < 20; ++i) b->add_episodes()->set_total_reward(-i);
  const std::string base = EncodeEnvelope(valid);
  int decoded = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string frame;
    if (i % 2 == 0) {
      frame.resize(rng.UniformInt(64));
      for (char& c : frame) c = static_cast<char>(rng.UniformInt(256));
    } else {
      frame = base.substr(0, rng.UniformInt(base.size() + 1));  // truncated
      for (int k = 0; k < 3 && !frame.empty(); ++k) {
        frame[rng.UniformInt(frame.size())] = static_cast<char>(rng.UniformInt(256));
      }
    }
    wire::Envelope e;
    decoded += DecodeEnvelope(frame, &e) ? 1 : 0;
  }
  EXPECT_GT(decoded, 0);      // some mutations still parse: the coordinator must check content
  EXPECT_LT(decoded, 20000);  // and many do not
}

TEST(TransportTest, RequestToNobodyTimesOut) {
  TransportContext ctx;
  wire::Envelope e;
  e.mutable_status_query();
  const auto start = std::chrono::steady_clock::now();
  auto r = Request(ctx, "tcp://127.0.0.1:9", e, 200);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kUnavailable);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(3));
}

}  // namespace
}  // namespace mcsweep
