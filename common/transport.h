// Transport: the one place that talks to ZeroMQ. A shared context, a ROUTER socket for the
// coordinator, a DEALER socket for workers and clients, and the framing of wire::Envelope
// messages (one protobuf frame each; REQ peers' empty delimiter frame is understood too).
// ZeroMQ errors become Status values here. Each socket belongs to one thread.
#ifndef MCSWEEP_COMMON_TRANSPORT_H_
#define MCSWEEP_COMMON_TRANSPORT_H_

#include <memory>
#include <optional>
#include <string>

#include "common/status.h"
#include "proto/mcsweep.pb.h"

namespace zmq {
class context_t;
class socket_t;
}  // namespace zmq

namespace mcsweep {

// The largest frame any socket accepts; bigger ones are dropped by ZeroMQ before we see them.
inline constexpr int64_t kMaxMessageBytes = 16 << 20;

class TransportContext {
 public:
  TransportContext();
  ~TransportContext();
  zmq::context_t& get() { return *ctx_; }

 private:
  std::unique_ptr<zmq::context_t> ctx_;
};

// `envelope` with the current protocol version, serialized.
std::string EncodeEnvelope(wire::Envelope& envelope);
// Parses one frame; false when it is not a well-formed Envelope.
bool DecodeEnvelope(const std::string& frame, wire::Envelope* envelope);

struct RouterMessage {
  std::string peer;        // the peer's routing id
  bool req_style = false;  // the peer framed it as a REQ socket does
  std::string payload;
  bool well_framed = true;  // false: an unexpected frame layout; payload is empty
};

class RouterSocket {
 public:
  explicit RouterSocket(TransportContext& ctx);
  ~RouterSocket();

  // Binds `endpoint`; returns the endpoint actually bound (the port chosen for "tcp://h:*").
  StatusOr<std::string> Bind(const std::string& endpoint);
  // Waits up to `timeout_ms` for input; true if a message is ready.
  bool Poll(int timeout_ms);
  // The next message if one is ready, without waiting.
  std::optional<RouterMessage> Receive();
  // Sends `payload` to `peer`; false when the peer is gone or the send would block.
  bool Send(const std::string& peer, bool req_style, const std::string& payload);

 private:
  std::unique_ptr<zmq::socket_t> socket_;
};

class DealerSocket {
 public:
  // `identity` becomes the routing id the ROUTER sees (empty: ZeroMQ picks one).
  DealerSocket(TransportContext& ctx, const std::string& identity);
  ~DealerSocket();

  Status Connect(const std::string& endpoint);
  bool Send(const std::string& payload);
  // The next frame, waiting up to `timeout_ms` (0: do not wait).
  std::optional<std::string> Receive(int timeout_ms);

 private:
  std::unique_ptr<zmq::socket_t> socket_;
};

// Whether `endpoint` can only be reached from this machine: inproc://, ipc://, or tcp:// on a
// 127.0.0.0/8 address, localhost or [::1]. "tcp://*:port" and "tcp://0.0.0.0:port" are not.
bool IsLoopbackEndpoint(const std::string& endpoint);

// One request and its reply over a fresh DEALER connection; Unavailable when no reply comes
// within `timeout_ms`, naming the endpoint.
StatusOr<wire::Envelope> Request(TransportContext& ctx, const std::string& endpoint,
                                 wire::Envelope request, int timeout_ms);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_TRANSPORT_H_
