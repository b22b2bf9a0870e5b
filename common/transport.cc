#include "common/transport.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <vector>
#include <zmq.hpp>

#include "common/text.h"

namespace mcsweep {

StatusOr<CurveKeyPair> GenerateCurveKeyPair() {
  char pub[41] = {}, sec[41] = {};
  if (zmq_curve_keypair(pub, sec) != 0) {
    return Status::Internal(std::string("zmq_curve_keypair: ") + zmq_strerror(zmq_errno()));
  }
  return CurveKeyPair{pub, sec};
}

Status WriteKeyFiles(const std::string& base, const CurveKeyPair& keys) {
  const std::string secret_path = base + ".key", public_path = base + ".pub";
  {
    const int fd = open(secret_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd < 0) return Status::IoError("cannot write " + secret_path);
    const std::string text = "public " + keys.public_key + "\nsecret " + keys.secret_key + "\n";
    const bool ok = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
    close(fd);
    if (!ok) return Status::IoError("cannot write " + secret_path);
  }
  std::ofstream pub(public_path, std::ios::trunc);
  pub << "public " << keys.public_key << "\n";
  if (!pub) return Status::IoError("cannot write " + public_path);
  return Status::Ok();
}

StatusOr<CurveKeyPair> ReadKeyFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::InvalidArgument(path + ": cannot read the key file");
  CurveKeyPair keys;
  std::string word, value;
  while (in >> word >> value) {
    if (value.size() != 40) return Status::InvalidArgument(path + ": " + word + " key is not Z85");
    if (word == "public")
      keys.public_key = value;
    else if (word == "secret")
      keys.secret_key = value;
    else
      return Status::InvalidArgument(path + ": unexpected '" + word + "'");
  }
  if (keys.public_key.empty()) {
    return Status::InvalidArgument(path + ": no public key (expected a file of mcsweep keygen)");
  }
  return keys;
}

std::string_view PeerRoleName(PeerRole role) {
  switch (role) {
    case PeerRole::kWorker:
      return "worker";
    case PeerRole::kClient:
      return "client";
    case PeerRole::kAny:
      break;
  }
  return "any";
}

namespace {

PeerRole RoleFromUserId(std::string_view user_id) {
  if (user_id == "worker") return PeerRole::kWorker;
  if (user_id == "client") return PeerRole::kClient;
  return PeerRole::kAny;
}

}  // namespace

ZapAuthenticator::ZapAuthenticator(
    TransportContext& ctx, std::map<std::string, PeerRole> allowed,
    std::function<void(const std::string&, const std::string&)> on_denied)
    : allowed_(std::move(allowed)),
      on_denied_(std::move(on_denied)),
      socket_(std::make_unique<zmq::socket_t>(ctx.get(), zmq::socket_type::rep)) {
  socket_->set(zmq::sockopt::linger, 0);
  // Bound before any CURVE server socket on this context, so no handshake goes unanswered.
  socket_->bind("inproc://zeromq.zap.01");
  thread_ = std::thread([this] { Serve(*socket_); });
}

ZapAuthenticator::~ZapAuthenticator() {
  stop_ = true;
  thread_.join();
}

void ZapAuthenticator::Serve(zmq::socket_t& socket) {
  while (!stop_.load()) {
    zmq::pollitem_t item{static_cast<void*>(socket), 0, ZMQ_POLLIN, 0};
    try {
      zmq::poll(&item, 1, std::chrono::milliseconds(100));
      if ((item.revents & ZMQ_POLLIN) == 0) continue;
      // Request frames: version, request id, domain, address, routing id, mechanism, key...
      std::vector<zmq::message_t> frames;
      while (true) {
        zmq::message_t m;
        if (!socket.recv(m, zmq::recv_flags::none)) break;
        const bool more = m.more();
        frames.push_back(std::move(m));
        if (!more) break;
      }
      // A REP socket must answer every request before it can take the next one, so even a
      // malformed request (fewer frames than ZAP's) gets a refusal.
      bool ok = false;
      std::string key_text, user_id;
      if (frames.size() >= 7 && frames[5].to_string() == "CURVE" && frames[6].size() == 32) {
        char z85[41] = {};
        zmq_z85_encode(z85, static_cast<const uint8_t*>(frames[6].data()), 32);
        key_text = z85;
        const auto it = allowed_.find(key_text);
        ok = it != allowed_.end() && it->second != PeerRole::kAny;
        if (ok) user_id = std::string(PeerRoleName(it->second));
      }
      if (!ok) {
        denied_.fetch_add(1);
        if (on_denied_) {
          on_denied_(key_text.empty() ? "(none)" : key_text,
                     frames.size() > 3 ? frames[3].to_string() : "(malformed request)");
        }
      }
      socket.send(zmq::buffer(std::string("1.0")), zmq::send_flags::sndmore);
      if (frames.size() > 1) {
        socket.send(frames[1], zmq::send_flags::sndmore);
      } else {
        socket.send(zmq::message_t(), zmq::send_flags::sndmore);
      }
      socket.send(zmq::buffer(std::string(ok ? "200" : "400")), zmq::send_flags::sndmore);
      socket.send(zmq::buffer(std::string(ok ? "OK" : "key not allowed")),
                  zmq::send_flags::sndmore);
      socket.send(zmq::buffer(user_id), zmq::send_flags::sndmore);  // the role, on every message
      socket.send(zmq::message_t(), zmq::send_flags::none);
    } catch (const zmq::error_t&) {
      if (stop_.load()) return;
    }
  }
}

TransportContext::TransportContext() : ctx_(std::make_unique<zmq::context_t>(1)) {}
TransportContext::~TransportContext() = default;

std::string EncodeEnvelope(wire::Envelope& envelope) {
  envelope.set_version(wire::VERSION_CURRENT);
  return envelope.SerializeAsString();
}

bool DecodeEnvelope(const std::string& frame, wire::Envelope* envelope) {
  // Hostile frames are counted by the coordinator; protobuf's own complaints about them (invalid
  // UTF-8 and the like) would only flood stderr.
  static std::once_flag quiet;
  std::call_once(quiet, [] { google::protobuf::SetLogHandler(nullptr); });
  return envelope->ParseFromString(frame);
}

namespace {

// A connection over a cut link looks open until TCP gives up, and a worker whose link healed
// waited out TCP's retransmission backoff (28 s seen) before its next message got through; the
// coordinator's side must drop the dead pipe too, so that the reconnecting worker's routing id is
// free again. Both sides send on every connection at least every heartbeat period (our
// protocol's heartbeats), so the kernel finds a dead connection for us: a send unacknowledged
// for kUnackedTimeoutMs closes it (TCP_USER_TIMEOUT, ZeroMQ's ZMQ_TCP_MAXRT on Linux), and
// ZeroMQ reconnects.
//
// ZeroMQ's own heartbeats (ZMTP PING/PONG) did this before, at a cost that grows with the
// square of the fleet: every message a connection receives cancels its pending PING timeout,
// and libzmq cancels a timer by walking all of its I/O thread's timers. With 2,000 idle workers
// over TCP they cost the coordinator 0.18 of a core, and at 10,000 a burst of 0.2 s of CPU each
// time the pings came round. TCP keepalives (kernel timers too) close a connection on which
// nothing is sent any more, such as a lost worker's.
constexpr int kUnackedTimeoutMs = 10000;
constexpr int kKeepaliveIdleSeconds = 30;
// A connect that has not completed by then is abandoned and tried again (a SYN sent into a cut
// link would otherwise wait out its own backoff after the link heals).
constexpr int kConnectTimeoutMs = 2000;

void CommonOptions(zmq::socket_t& s) {
  s.set(zmq::sockopt::linger, 0);
  s.set(zmq::sockopt::maxmsgsize, kMaxMessageBytes);
  s.set(zmq::sockopt::tcp_maxrt, kUnackedTimeoutMs);
  s.set(zmq::sockopt::tcp_keepalive, 1);
  s.set(zmq::sockopt::tcp_keepalive_idle, kKeepaliveIdleSeconds);
  s.set(zmq::sockopt::tcp_keepalive_intvl, 5);
  s.set(zmq::sockopt::tcp_keepalive_cnt, 3);
}

}  // namespace

RouterSocket::RouterSocket(TransportContext& ctx, const ServerSecurity& security)
    : socket_(std::make_unique<zmq::socket_t>(ctx.get(), zmq::socket_type::router)) {
  CommonOptions(*socket_);
  if (security.enabled()) {
    socket_->set(zmq::sockopt::curve_server, 1);
    socket_->set(zmq::sockopt::curve_secretkey, security.keys.secret_key);
    socket_->set(zmq::sockopt::zap_domain, "mcsweep");
  }
  socket_->set(zmq::sockopt::sndhwm, 100000);
  socket_->set(zmq::sockopt::rcvhwm, 100000);
}

RouterSocket::~RouterSocket() = default;

StatusOr<std::string> RouterSocket::Bind(const std::string& endpoint) {
  try {
    socket_->bind(endpoint);
    return socket_->get(zmq::sockopt::last_endpoint);
  } catch (const zmq::error_t& e) {
    return Status::InvalidArgument("cannot bind '" + endpoint + "': " + e.what());
  }
}

bool RouterSocket::Poll(int timeout_ms) {
  zmq::pollitem_t item{static_cast<void*>(*socket_), 0, ZMQ_POLLIN, 0};
  try {
    zmq::poll(&item, 1, std::chrono::milliseconds(timeout_ms));
  } catch (const zmq::error_t&) {
    return false;  // interrupted by a signal
  }
  return (item.revents & ZMQ_POLLIN) != 0;
}

std::optional<RouterMessage> RouterSocket::Receive() {
  std::vector<zmq::message_t> frames;
  try {
    while (true) {
      zmq::message_t frame;
      if (!socket_->recv(frame, zmq::recv_flags::dontwait)) {
        if (frames.empty()) return std::nullopt;
        break;
      }
      const bool more = frame.more();
      frames.push_back(std::move(frame));
      if (!more) break;
      if (frames.size() > 8) {
        // Drain the rest of an absurd multipart message.
        zmq::message_t rest;
        while (socket_->recv(rest, zmq::recv_flags::dontwait) && rest.more()) {
        }
        break;
      }
    }
  } catch (const zmq::error_t&) {
    return std::nullopt;
  }
  RouterMessage m;
  m.peer = frames[0].to_string();
  // Set by the ZAP handler for a CURVE connection; absent on plain ones (the C call says so with
  // NULL, where cppzmq's gets() throws: an exception a message cost a plain coordinator more
  // than the rest of a heartbeat).
  if (const char* user_id = zmq_msg_gets(frames.back().handle(), "User-Id")) {
    m.role = RoleFromUserId(user_id);
  }
  if (frames.size() == 2) {
    m.payload = frames[1].to_string();
  } else if (frames.size() == 3 && frames[1].size() == 0) {
    m.req_style = true;
    m.payload = frames[2].to_string();
  } else {
    m.well_framed = false;
  }
  return m;
}

bool RouterSocket::Send(const std::string& peer, bool req_style, const std::string& payload) {
  try {
    if (!socket_->send(zmq::buffer(peer), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
      return false;
    }
    if (req_style) socket_->send(zmq::message_t(), zmq::send_flags::sndmore);
    return socket_->send(zmq::buffer(payload), zmq::send_flags::dontwait).has_value();
  } catch (const zmq::error_t&) {
    return false;
  }
}

namespace {
std::optional<zmq::socket_t> MonitorConnection(TransportContext& ctx, zmq::socket_t& socket,
                                               int events);
std::optional<uint16_t> NextEvent(zmq::socket_t& monitor);
}  // namespace

DealerSocket::DealerSocket(TransportContext& ctx, const std::string& identity,
                           const ClientSecurity& security)
    : socket_(std::make_unique<zmq::socket_t>(ctx.get(), zmq::socket_type::dealer)) {
  CommonOptions(*socket_);
  if (security.enabled()) {
    socket_->set(zmq::sockopt::curve_serverkey, security.server_key);
    socket_->set(zmq::sockopt::curve_publickey, security.keys.public_key);
    socket_->set(zmq::sockopt::curve_secretkey, security.keys.secret_key);
  }
  if (!identity.empty()) socket_->set(zmq::sockopt::routing_id, identity);
  socket_->set(zmq::sockopt::reconnect_ivl, 100);
  socket_->set(zmq::sockopt::reconnect_ivl_max, 2000);
  socket_->set(zmq::sockopt::connect_timeout, kConnectTimeoutMs);
  socket_->set(zmq::sockopt::sndhwm, 100000);
}

DealerSocket::~DealerSocket() = default;

void DealerSocket::WatchConnections(TransportContext& ctx) {
  if (auto monitor = MonitorConnection(ctx, *socket_, ZMQ_EVENT_CONNECTED)) {
    monitor_ = std::make_unique<zmq::socket_t>(std::move(*monitor));
  }
}

int DealerSocket::TakeConnections() {
  int connections = 0;
  try {
    while (monitor_ != nullptr) {
      const std::optional<uint16_t> id = NextEvent(*monitor_);
      if (!id) break;
      if (*id == ZMQ_EVENT_CONNECTED) ++connections;
    }
  } catch (const zmq::error_t&) {
  }
  return connections;
}

Status DealerSocket::Connect(const std::string& endpoint) {
  try {
    socket_->connect(endpoint);
    return Status::Ok();
  } catch (const zmq::error_t& e) {
    return Status::InvalidArgument("cannot connect to '" + endpoint + "': " + e.what());
  }
}

bool DealerSocket::Send(const std::string& payload) {
  try {
    return socket_->send(zmq::buffer(payload), zmq::send_flags::dontwait).has_value();
  } catch (const zmq::error_t&) {
    return false;
  }
}

void DealerSocket::SetLinger(int ms) { socket_->set(zmq::sockopt::linger, ms); }

std::optional<std::string> DealerSocket::Receive(int timeout_ms, int wake_fd) {
  try {
    if (timeout_ms > 0) {
      zmq::pollitem_t items[] = {{static_cast<void*>(*socket_), 0, ZMQ_POLLIN, 0},
                                 {nullptr, wake_fd, ZMQ_POLLIN, 0}};
      zmq::poll(items, wake_fd >= 0 ? 2 : 1, std::chrono::milliseconds(timeout_ms));
      if ((items[0].revents & ZMQ_POLLIN) == 0) return std::nullopt;
    }
    zmq::message_t frame;
    if (!socket_->recv(frame, zmq::recv_flags::dontwait)) return std::nullopt;
    // A DEALER peer of ours never sends multipart; drop any extra frames.
    while (frame.more()) {
      zmq::message_t extra;
      if (!socket_->recv(extra, zmq::recv_flags::dontwait)) break;
      frame.move(extra);
    }
    return frame.to_string();
  } catch (const zmq::error_t&) {
    return std::nullopt;
  }
}

StatusOr<std::string> PrivateEndpoint() {
  std::string dir;
  if (const char* given = std::getenv("MCSWEEP_RUNTIME_DIR"); given != nullptr && *given) {
    dir = given;
  } else if (const char* runtime = std::getenv("XDG_RUNTIME_DIR"); runtime != nullptr && *runtime) {
    dir = std::string(runtime) + "/mcsweep";
  } else {
    dir = "/tmp/mcsweep-" + std::to_string(geteuid());
  }
  if (mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) {
    return Status::Unavailable(dir +
                               ": cannot make the directory of this user's coordinator "
                               "socket: " +
                               std::strerror(errno));
  }
  struct stat st {};
  if (lstat(dir.c_str(), &st) != 0) {
    return Status::Unavailable(dir + ": " + std::strerror(errno));
  }
  const auto refuse = [&dir](const std::string& what) {
    return Status::Unavailable(dir + ": " + what +
                               "; refusing to use it for this user's coordinator socket (remove "
                               "it, or set MCSWEEP_RUNTIME_DIR to a directory of your own, mode "
                               "0700)");
  };
  if (!S_ISDIR(st.st_mode)) return refuse("not a directory");
  if (st.st_uid != geteuid()) {
    return refuse("owned by another user (uid " + std::to_string(st.st_uid) + ")");
  }
  if ((st.st_mode & 077) != 0) {
    return refuse(fmt::format("others may enter it (mode {:04o})", st.st_mode & 07777));
  }
  const std::string path = dir + "/coordinator.ipc";
  if (path.size() >= sizeof(sockaddr_un::sun_path)) {
    return Status::Unavailable(path + ": longer than a socket's path may be (" +
                               std::to_string(sizeof(sockaddr_un::sun_path) - 1) +
                               " bytes); set MCSWEEP_RUNTIME_DIR to a shorter directory");
  }
  return "ipc://" + path;
}

bool IsLoopbackEndpoint(const std::string& endpoint) {
  if (endpoint.rfind("inproc://", 0) == 0 || endpoint.rfind("ipc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  const std::string rest = endpoint.substr(6);
  std::string host;
  if (!rest.empty() && rest[0] == '[') {
    const size_t close = rest.find(']');
    if (close == std::string::npos) return false;
    host = rest.substr(1, close - 1);
    return host == "::1";
  }
  const size_t colon = rest.rfind(':');
  host = colon == std::string::npos ? rest : rest.substr(0, colon);
  // A "source;destination" form names the connecting side first; judge the bound address.
  if (host.find(';') != std::string::npos) return false;
  return host == "localhost" || host.rfind("127.", 0) == 0;
}

Status CheckEndpoint(const std::string& endpoint, bool bind) {
  const auto bad = [&](const std::string& why) {
    return Status::InvalidArgument("'" + endpoint + "': " + why +
                                   "; an endpoint looks like tcp://HOST:PORT (tcp://127.0.0.1:5555"
                                   ", tcp://node7.example.org:5555), ipc://PATH or inproc://NAME");
  };
  if (endpoint.size() > 1024)
    return Status::InvalidArgument("an endpoint of over 1,024 characters");
  for (const std::string prefix : {"ipc://", "inproc://"}) {
    if (endpoint.rfind(prefix, 0) == 0) {
      return endpoint.size() > prefix.size() ? Status::Ok() : bad("nothing after " + prefix);
    }
  }
  if (endpoint.rfind("tcp://", 0) != 0) {
    return bad(endpoint.find("://") == std::string::npos ? "no transport" : "an unknown transport");
  }
  const std::string rest = endpoint.substr(6);
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) return bad("no HOST:PORT after tcp://");
  const std::string port = rest.substr(colon + 1);
  if (bind && port == "*") return Status::Ok();
  const std::optional<int64_t> n = ParseInt(port);
  // Bound, port 0 (like *) takes a free one.
  if (!n || *n < (bind ? 0 : 1) || *n > 65535 || port[0] == '+') {
    return bad("the port '" + port + "' is not a number in 1-65535" + (bind ? " or *" : ""));
  }
  return Status::Ok();
}

namespace {

// A monitor of `socket`'s connection events, to tell a dead endpoint or a refused key from a
// slow reply; nullopt where libzmq gives none.
std::optional<zmq::socket_t> MonitorConnection(TransportContext& ctx, zmq::socket_t& socket,
                                               int events) {
  static std::atomic<uint64_t> monitors{0};
  const std::string address = "inproc://mcsweep-request-monitor-" + std::to_string(getpid()) + "-" +
                              std::to_string(monitors.fetch_add(1));
  if (zmq_socket_monitor(static_cast<void*>(socket), address.c_str(), events) != 0) {
    return std::nullopt;
  }
  std::optional<zmq::socket_t> monitor;
  monitor.emplace(ctx.get(), zmq::socket_type::pair);
  monitor->set(zmq::sockopt::linger, 0);
  monitor->connect(address);
  return monitor;
}

// The number of the event waiting on `monitor`; nullopt when none is whole.
std::optional<uint16_t> NextEvent(zmq::socket_t& monitor) {
  // A frame of its number (16 bits) and value (32 bits), then one of the address.
  zmq::message_t event, address;
  if (!monitor.recv(event, zmq::recv_flags::dontwait)) return std::nullopt;
  if (event.more()) (void)monitor.recv(address, zmq::recv_flags::dontwait);
  if (event.size() < 6) return std::nullopt;
  uint16_t id = 0;
  std::memcpy(&id, event.data(), sizeof id);
  return id;
}

// What a failed handshake with `endpoint` means, by its event.
Status HandshakeFailure(uint16_t id, const std::string& endpoint, const ClientSecurity& security) {
  if (id == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) {
    return Status::Unavailable("the coordinator at " + endpoint +
                               " refused our CURVE key: is our .pub among its --curve-clients?");
  }
  return Status::Unavailable(
      "the handshake with " + endpoint + " failed" +
      (security.enabled() ? ": is --curve-server-key the coordinator's .pub, and does it use "
                            "CURVE?"
                          : ": does the coordinator there want CURVE keys (--curve-server-key, "
                            "--curve-key)?"));
}

}  // namespace

StatusOr<wire::Envelope> Request(TransportContext& ctx, const std::string& endpoint,
                                 wire::Envelope request, int timeout_ms,
                                 const ClientSecurity& security) {
  MCSWEEP_RETURN_IF_ERROR(CheckEndpoint(endpoint, false));
  DealerSocket socket(ctx, "", security);
  std::optional<zmq::socket_t> monitor = MonitorConnection(
      ctx, *socket.socket_,
      ZMQ_EVENT_CONNECTED | ZMQ_EVENT_CONNECT_RETRIED | ZMQ_EVENT_HANDSHAKE_SUCCEEDED |
          ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
          ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL);
  MCSWEEP_RETURN_IF_ERROR(socket.Connect(endpoint));
  if (!socket.Send(EncodeEnvelope(request))) {
    // A handshake that failed before the send (a client without keys and a coordinator that
    // wants them, on a loaded machine) leaves nothing to send on: say why when the monitor does.
    for (int i = 0; monitor && i < std::max(1, std::min(timeout_ms, 1000) / 10); ++i) {
      zmq::pollitem_t item = {static_cast<void*>(*monitor), -1, ZMQ_POLLIN, 0};
      try {
        zmq::poll(&item, 1, std::chrono::milliseconds(10));
      } catch (const zmq::error_t&) {
        break;
      }
      const std::optional<uint16_t> id = NextEvent(*monitor);
      if (id && *id != ZMQ_EVENT_CONNECTED && *id != ZMQ_EVENT_HANDSHAKE_SUCCEEDED &&
          *id != ZMQ_EVENT_CONNECT_RETRIED) {
        return HandshakeFailure(*id, endpoint, security);
      }
    }
    return Status::Unavailable("could not send to the coordinator at " + endpoint);
  }
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  std::optional<Clock::time_point> refused_since;
  bool connected = false;
  while (true) {
    const auto now = Clock::now();
    if (now >= deadline) break;
    if (!connected && refused_since && now - *refused_since >= std::chrono::seconds(1)) {
      return Status::Unavailable("nothing listens at " + endpoint +
                                 " (connection refused): is the coordinator running there?");
    }
    const auto wait =
        std::min(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now),
                 std::chrono::milliseconds(100));
    zmq::pollitem_t items[] = {
        {static_cast<void*>(*socket.socket_), 0, ZMQ_POLLIN, 0},
        {monitor ? static_cast<void*>(*monitor) : nullptr, -1, ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, monitor ? 2 : 1, std::max(wait, std::chrono::milliseconds(1)));
    } catch (const zmq::error_t&) {
      break;
    }
    if (items[0].revents & ZMQ_POLLIN) {
      const auto reply = socket.Receive(0);
      if (!reply) continue;
      wire::Envelope envelope;
      if (!DecodeEnvelope(*reply, &envelope)) {
        return Status::Internal("malformed reply from the coordinator at " + endpoint);
      }
      return envelope;
    }
    if (!monitor || (items[1].revents & ZMQ_POLLIN) == 0) continue;
    const std::optional<uint16_t> id = NextEvent(*monitor);
    if (!id) continue;
    if (*id == ZMQ_EVENT_CONNECTED || *id == ZMQ_EVENT_HANDSHAKE_SUCCEEDED) {
      connected = true;
    } else if (*id == ZMQ_EVENT_CONNECT_RETRIED) {
      if (!refused_since) refused_since = Clock::now();
    } else {
      return HandshakeFailure(*id, endpoint, security);
    }
  }
  return Status::Unavailable("the coordinator at " + endpoint + " did not answer within " +
                             FormatDouble(timeout_ms / 1000.0) + " s");
}

}  // namespace mcsweep
