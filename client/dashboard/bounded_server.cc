#include "client/dashboard/bounded_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>

#include "common/steady_seconds.h"

namespace mcsweep {
namespace {

int Millis(double seconds) {
  return static_cast<int>(std::clamp(seconds * 1000.0, 0.0, 3600000.0));
}

void CloseSocket(int fd) {
  shutdown(fd, SHUT_RDWR);
  close(fd);
}

// The address of the peer or of this end of `fd`, as text, and its port.
void AddressOf(int fd, bool peer, std::string* ip, int* port) {
  sockaddr_storage address{};
  socklen_t size = sizeof(address);
  const int got = peer ? getpeername(fd, reinterpret_cast<sockaddr*>(&address), &size)
                       : getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size);
  char text[INET6_ADDRSTRLEN] = {};
  *port = 0;
  if (got == 0 && address.ss_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(&address);
    inet_ntop(AF_INET, &in->sin_addr, text, sizeof(text));
    *port = ntohs(in->sin_port);
  } else if (got == 0 && address.ss_family == AF_INET6) {
    const auto* in6 = reinterpret_cast<const sockaddr_in6*>(&address);
    inet_ntop(AF_INET6, &in6->sin6_addr, text, sizeof(text));
    *port = ntohs(in6->sin6_port);
  }
  *ip = text;
}

// A connection whose request head was read already: the head first, then the socket, each read
// and write bounded by the time left.
class HeadFirstStream : public httplib::Stream {
 public:
  HeadFirstStream(int fd, std::string head, double read_timeout, double deadline)
      : fd_(fd), head_(std::move(head)), read_timeout_(read_timeout), deadline_(deadline) {}

  bool is_readable() const override {
    return pos_ < head_.size() ||
           Wait(POLLIN, std::min(read_timeout_, deadline_ - SteadySeconds()));
  }
  bool is_writable() const override { return Wait(POLLOUT, deadline_ - SteadySeconds()); }
  ssize_t read(char* ptr, size_t size) override {
    if (pos_ < head_.size()) {
      const size_t n = std::min(size, head_.size() - pos_);
      std::memcpy(ptr, head_.data() + pos_, n);
      pos_ += n;
      return static_cast<ssize_t>(n);
    }
    if (!Wait(POLLIN, std::min(read_timeout_, deadline_ - SteadySeconds()))) return -1;
    return recv(fd_, ptr, size, 0);
  }
  ssize_t write(const char* ptr, size_t size) override {
    if (!is_writable()) return -1;
    return send(fd_, ptr, size, MSG_NOSIGNAL);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    AddressOf(fd_, true, &ip, &port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    AddressOf(fd_, false, &ip, &port);
  }
  socket_t socket() const override { return fd_; }

 private:
  bool Wait(short events, double seconds) const {
    if (seconds <= 0) return false;
    pollfd p{fd_, events, 0};
    return poll(&p, 1, Millis(seconds)) > 0 && (p.revents & events) != 0;
  }

  int fd_;
  std::string head_;
  size_t pos_ = 0;
  double read_timeout_;
  double deadline_;
};

}  // namespace

BoundedServer::BoundedServer(HttpLimits limits) : limits_(limits) {
  set_keep_alive_max_count(1);
  epoll_fd_ = epoll_create1(EPOLL_CLOEXEC);
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (epoll_fd_ >= 0 && wake_fd_ >= 0) {
    epoll_event e{};
    e.events = EPOLLIN;
    e.data.fd = wake_fd_;
    epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, wake_fd_, &e);
  }
  epoll_thread_ = std::thread([this] { EpollLoop(); });
  for (int i = 0; i < std::max(1, limits_.threads); ++i) {
    handlers_.emplace_back([this] { HandlerLoop(); });
  }
}

BoundedServer::~BoundedServer() {
  StopGate();
  if (epoll_fd_ >= 0) close(epoll_fd_);
  if (wake_fd_ >= 0) close(wake_fd_);
}

void BoundedServer::StopGate() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  ready_cv_.notify_all();
  if (wake_fd_ >= 0) {
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof(one));
  }
  if (epoll_thread_.joinable()) epoll_thread_.join();
  for (std::thread& t : handlers_) {
    if (t.joinable()) t.join();
  }
  std::lock_guard<std::mutex> lock(mu_);
  for (const Ready& r : ready_) CloseSocket(r.fd);
  ready_.clear();
  for (const Waiting& w : incoming_) CloseSocket(w.fd);
  incoming_.clear();
}

void BoundedServer::WidenBacklog() {
  const int sock = svr_sock_.load();
  if (sock >= 0) ::listen(sock, std::max(16, limits_.max_connections));
}

int64_t BoundedServer::refused() const {
  std::lock_guard<std::mutex> lock(mu_);
  return refused_;
}

int64_t BoundedServer::timed_out() const {
  std::lock_guard<std::mutex> lock(mu_);
  return timed_out_;
}

bool BoundedServer::process_and_close_socket(socket_t sock) {
  std::string peer;
  int port = 0;
  AddressOf(sock, true, &peer, &port);
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!stopping_ && total_ < limits_.max_connections && held_[peer] < limits_.max_per_peer) {
      ++held_[peer];
      ++total_;
      incoming_.push_back(Waiting{sock, peer, SteadySeconds() + limits_.head_seconds, {}});
      sock = -1;
    } else {
      ++refused_;
      if (held_[peer] == 0) held_.erase(peer);
    }
  }
  if (sock >= 0) {
    CloseSocket(sock);
    return false;
  }
  const uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof(one));
  return true;
}

void BoundedServer::Release(const std::string& peer) {
  --total_;
  if (--held_[peer] <= 0) held_.erase(peer);
}

bool BoundedServer::ReadHead(Waiting& w) {
  char buffer[4096];
  while (true) {
    const ssize_t n = recv(w.fd, buffer, sizeof(buffer), MSG_DONTWAIT);
    if (n > 0) {
      w.head.append(buffer, static_cast<size_t>(n));
      if (w.head.size() > limits_.max_head_bytes) return false;
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    if (n < 0 && errno == EINTR) continue;
    return false;  // end of file or an error
  }
  return true;
}

void BoundedServer::EpollLoop() {
  std::map<int, Waiting> waiting;  // by file descriptor
  // The room is released before the socket closes: a peer that sees the close and connects
  // again at once finds it free.
  const auto drop = [&](std::map<int, Waiting>::iterator it, bool late) {
    epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, it->first, nullptr);
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (late) ++timed_out_;
      Release(it->second.peer);
    }
    CloseSocket(it->first);
    return waiting.erase(it);
  };
  epoll_event events[64];
  while (true) {
    double next = SteadySeconds() + 0.1;
    for (const auto& [fd, w] : waiting) next = std::min(next, w.deadline);
    const int n = epoll_wait(epoll_fd_, events, 64, Millis(next - SteadySeconds()) + 1);
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stopping_) break;
      for (Waiting& w : incoming_) {
        epoll_event e{};
        e.events = EPOLLIN | EPOLLRDHUP;
        e.data.fd = w.fd;
        if (epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, w.fd, &e) == 0) {
          waiting.emplace(w.fd, std::move(w));
        } else {
          CloseSocket(w.fd);
          Release(w.peer);
        }
      }
      incoming_.clear();
    }
    for (int i = 0; i < n; ++i) {
      const int fd = events[i].data.fd;
      if (fd == wake_fd_) {
        uint64_t count = 0;
        [[maybe_unused]] const ssize_t r = ::read(wake_fd_, &count, sizeof(count));
        continue;
      }
      const auto it = waiting.find(fd);
      if (it == waiting.end()) continue;
      if (!ReadHead(it->second)) {
        drop(it, false);
        continue;
      }
      const std::string& head = it->second.head;
      if (head.find("\r\n\r\n") == std::string::npos && head.find("\n\n") == std::string::npos) {
        continue;  // more to come, before its deadline
      }
      epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, fd, nullptr);
      {
        std::lock_guard<std::mutex> lock(mu_);
        ready_.push_back(Ready{fd, it->second.peer, std::move(it->second.head)});
      }
      waiting.erase(it);
      ready_cv_.notify_all();
    }
    const double now = SteadySeconds();
    for (auto it = waiting.begin(); it != waiting.end();) {
      it = it->second.deadline <= now ? drop(it, true) : std::next(it);
    }
  }
  for (auto it = waiting.begin(); it != waiting.end();) it = drop(it, false);
}

void BoundedServer::HandlerLoop() {
  // One peer may hold at most half the handlers, so a peer that reads its replies slowly
  // leaves the others theirs.
  const int per_peer = std::max(1, limits_.threads / 2);
  while (true) {
    Ready r;
    {
      std::unique_lock<std::mutex> lock(mu_);
      std::deque<Ready>::iterator pick;
      ready_cv_.wait(lock, [&] {
        if (stopping_) return true;
        pick = std::find_if(ready_.begin(), ready_.end(), [&](const Ready& c) {
          const auto s = serving_.find(c.peer);
          return s == serving_.end() || s->second < per_peer;
        });
        return pick != ready_.end();
      });
      if (stopping_) return;
      r = std::move(*pick);
      ready_.erase(pick);
      ++serving_[r.peer];
    }
    const int fd = r.fd;
    Serve(r);
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (--serving_[r.peer] <= 0) serving_.erase(r.peer);
      Release(r.peer);
    }
    CloseSocket(fd);  // after the release, as in EpollLoop
    ready_cv_.notify_all();
  }
}

void BoundedServer::Serve(Ready& r) {
  HeadFirstStream stream(r.fd, std::move(r.head), static_cast<double>(read_timeout_sec_),
                         SteadySeconds() + limits_.reply_seconds);
  bool closed = false;
  process_request(stream, /*close_connection=*/true, closed, [](httplib::Request&) {});
}

}  // namespace mcsweep
