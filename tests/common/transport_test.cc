#include "common/transport.h"

#include <gtest/gtest.h>
#include <zmq.hpp>

#include <thread>
#include <vector>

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

// The ZAP handler is a REP socket: one request it left unanswered would leave it unable to take
// the next, and every later CURVE handshake on the context would hang. A malformed request gets
// a refusal, and the handler goes on serving.
TEST(TransportTest, ZapHandlerRefusesAMalformedRequestAndServesTheNextOne) {
  TransportContext ctx;
  auto keys = GenerateCurveKeyPair();
  ASSERT_TRUE(keys.ok());
  int denied_calls = 0;
  ZapAuthenticator zap(ctx, {{keys->public_key, PeerRole::kWorker}},
                       [&](const std::string&, const std::string&) { ++denied_calls; });
  zmq::socket_t req(ctx.get(), zmq::socket_type::req);
  req.set(zmq::sockopt::rcvtimeo, 3000);
  req.set(zmq::sockopt::linger, 0);
  req.connect("inproc://zeromq.zap.01");
  auto ask = [&](const std::vector<std::string>& frames) {
    for (size_t i = 0; i < frames.size(); ++i) {
      req.send(zmq::buffer(frames[i]),
               i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
    std::vector<std::string> reply;
    while (true) {
      zmq::message_t m;
      if (!req.recv(m)) break;
      reply.push_back(m.to_string());
      if (!m.more()) break;
    }
    return reply;
  };
  const auto short_reply = ask({"1.0"});
  ASSERT_EQ(short_reply.size(), 6u);
  EXPECT_EQ(short_reply[2], "400");
  EXPECT_EQ(zap.denied(), 1);

  std::string key(32, '\0');
  ASSERT_NE(zmq_z85_decode(reinterpret_cast<uint8_t*>(key.data()), keys->public_key.c_str()),
            nullptr);
  const auto allowed = ask({"1.0", "req-7", "mcsweep", "127.0.0.1", "", "CURVE", key});
  ASSERT_EQ(allowed.size(), 6u);
  EXPECT_EQ(allowed[1], "req-7");
  EXPECT_EQ(allowed[2], "200");
  EXPECT_EQ(allowed[4], "worker");  // the user id: the key's role
  EXPECT_EQ(zap.denied(), 1);
  EXPECT_EQ(denied_calls, 1);
}

}  // namespace
}  // namespace mcsweep
