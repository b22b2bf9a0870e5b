// Transport: the one place that talks to ZeroMQ. A shared context, a ROUTER socket for the
// coordinator, a DEALER socket for workers and clients, and the framing of wire::Envelope
// messages (one protobuf frame each; REQ peers' empty delimiter frame is understood too).
// ZeroMQ errors become Status values here. Each socket belongs to one thread.
#ifndef MCSWEEP_COMMON_TRANSPORT_H_
#define MCSWEEP_COMMON_TRANSPORT_H_

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <thread>

#include "common/status.h"
#include "proto/mcsweep.pb.h"

namespace zmq {
class context_t;
class socket_t;
}  // namespace zmq

namespace mcsweep {

// The largest frame any socket accepts; bigger ones are dropped by ZeroMQ before we see them.
inline constexpr int64_t kMaxMessageBytes = 16 << 20;

// A CURVE key pair as Z85 text (40 characters each); `secret_key` is empty for a public key file.
struct CurveKeyPair {
  std::string public_key;
  std::string secret_key;
};

StatusOr<CurveKeyPair> GenerateCurveKeyPair();
// Writes `base`.key (both keys, mode 0600) and `base`.pub (the public key), as `mcsweep keygen`.
Status WriteKeyFiles(const std::string& base, const CurveKeyPair& keys);
// Reads a .key or .pub file. InvalidArgument naming the file when it is not one.
StatusOr<CurveKeyPair> ReadKeyFile(const std::string& path);

// What a peer may do, by its key: run jobs (a worker) or submit and query sweeps (a client).
// kAny when the transport has no authentication (loopback, inproc, --insecure).
enum class PeerRole { kAny, kWorker, kClient };
std::string_view PeerRoleName(PeerRole role);

// The coordinator's side: its key pair and the public keys it lets in, each with its role.
// Disabled when empty.
struct ServerSecurity {
  CurveKeyPair keys;
  std::map<std::string, PeerRole> allowed;  // Z85 public key -> kWorker or kClient
  bool enabled() const { return !keys.secret_key.empty(); }
};

// A worker's or client's side: the coordinator's public key and its own pair.
struct ClientSecurity {
  std::string server_key;
  CurveKeyPair keys;
  bool enabled() const { return !server_key.empty(); }
};

class TransportContext {
 public:
  TransportContext();
  ~TransportContext();
  zmq::context_t& get() { return *ctx_; }

 private:
  std::unique_ptr<zmq::context_t> ctx_;
};

// The ZAP handler (ZeroMQ's authentication protocol) of one context: answers every CURVE
// handshake on that context, letting in only `allowed` keys, and names each connection's role as
// its user id ("worker" or "client"), which every message it sends then carries. Runs its own
// thread until destroyed; `on_denied` is called from that thread with the refused key and the
// peer's address.
class ZapAuthenticator {
 public:
  ZapAuthenticator(
      TransportContext& ctx, std::map<std::string, PeerRole> allowed,
      std::function<void(const std::string& key, const std::string& address)> on_denied);
  ~ZapAuthenticator();
  int64_t denied() const { return denied_.load(); }

 private:
  void Serve(zmq::socket_t& socket);
  std::map<std::string, PeerRole> allowed_;
  std::function<void(const std::string&, const std::string&)> on_denied_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> denied_{0};
  std::unique_ptr<zmq::socket_t> socket_;
  std::thread thread_;
};

// `envelope` with the current protocol version, serialized.
std::string EncodeEnvelope(wire::Envelope& envelope);
// Parses one frame; false when it is not a well-formed Envelope.
bool DecodeEnvelope(const std::string& frame, wire::Envelope* envelope);

struct RouterMessage {
  std::string peer;                // the peer's routing id
  PeerRole role = PeerRole::kAny;  // what the peer's key lets it do (kAny without CURVE)
  bool req_style = false;          // the peer framed it as a REQ socket does
  std::string payload;
  bool well_framed = true;  // false: an unexpected frame layout; payload is empty
};

class RouterSocket {
 public:
  // With `security` enabled the socket is a CURVE server (a ZapAuthenticator on the same context
  // decides who gets in).
  explicit RouterSocket(TransportContext& ctx, const ServerSecurity& security = {});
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
  DealerSocket(TransportContext& ctx, const std::string& identity,
               const ClientSecurity& security = {});
  ~DealerSocket();

  Status Connect(const std::string& endpoint);
  bool Send(const std::string& payload);
  // How long closing the socket may wait to deliver what is still queued (0 by default: no
  // wait); for a last message, such as a worker's goodbye.
  void SetLinger(int ms);
  // The next frame, waiting up to `timeout_ms` (0: do not wait), or less when the file
  // descriptor `wake_fd` (an eventfd, say; -1 for none) becomes readable first.
  std::optional<std::string> Receive(int timeout_ms, int wake_fd = -1);
  // Counts the connections the socket makes from now on (tcp:// and ipc://; inproc:// makes
  // none that are seen), for TakeConnections.
  void WatchConnections(TransportContext& ctx);
  // The connections made since the last call: more than the first means the peer went away
  // and came back (a restarted coordinator).
  int TakeConnections();

 private:
  friend StatusOr<wire::Envelope> Request(TransportContext&, const std::string&, wire::Envelope,
                                          int, const ClientSecurity&);
  std::unique_ptr<zmq::socket_t> socket_;
  std::unique_ptr<zmq::socket_t> monitor_;  // after socket_: closed first
};

// Ok when `endpoint` has the form ZeroMQ takes: tcp://HOST:PORT (a port in 1-65535, or * or 0
// where `bind`), ipc://PATH or inproc://NAME; else InvalidArgument saying what it should look
// like.
Status CheckEndpoint(const std::string& endpoint, bool bind);

// Whether `endpoint` can only be reached from this machine: inproc://, ipc://, or tcp:// on a
// 127.0.0.0/8 address, localhost or [::1]. "tcp://*:port" and "tcp://0.0.0.0:port" are not.
bool IsLoopbackEndpoint(const std::string& endpoint);

// The endpoint a coordinator binds, and its workers and clients reach, when none is given: an
// ipc:// socket in a directory only this user may enter: $MCSWEEP_RUNTIME_DIR, else
// $XDG_RUNTIME_DIR/mcsweep, else /tmp/mcsweep-UID; made (mode 0700) when missing. Another user
// of the machine can neither connect to it nor put a socket of theirs in its place: a directory
// that is not ours, is a symbolic link, or that others may enter is refused (Unavailable, naming
// it and what is wrong; nothing is changed).
StatusOr<std::string> PrivateEndpoint();

// One request and its reply over a fresh DEALER connection; Unavailable when no reply comes
// within `timeout_ms`, naming the endpoint. A TCP endpoint that refuses the connection for a
// second (nothing listens there) or a handshake that fails (a CURVE key refused) is reported as
// such at once, not after the timeout.
StatusOr<wire::Envelope> Request(TransportContext& ctx, const std::string& endpoint,
                                 wire::Envelope request, int timeout_ms,
                                 const ClientSecurity& security = {});

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_TRANSPORT_H_
