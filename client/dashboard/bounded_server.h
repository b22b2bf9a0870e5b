// BoundedServer: cpp-httplib's server with what one connection may hold bounded. httplib gives
// each connection a thread from a small pool for as long as the client takes to send its request,
// so a few dozen clients that send half a request line and then nothing held every thread and the
// dashboard answered no one. Here a connection first waits, holding a file descriptor and no
// thread, in one epoll thread that reads its request line and headers: they must arrive within
// `head_seconds` and `max_head_bytes`, or the connection is closed. Only a connection whose
// request head is complete goes to one of `threads` handler threads, at most half of them for one
// peer address at once, and its reply must be taken within `reply_seconds`. Connections beyond
// `max_connections` in all, or `max_per_peer` from one address, are closed at once. Each
// connection serves one request (Connection: close).
//
// Threads: the listening thread (Server::listen_after_bind) only hands sockets over; Stop()
// from any thread ends the epoll and handler threads and closes what they hold. Everything
// else of httplib::Server (routes, timeouts, the pre-routing handler) is set on it as usual.
#ifndef MCSWEEP_CLIENT_DASHBOARD_BOUNDED_SERVER_H_
#define MCSWEEP_CLIENT_DASHBOARD_BOUNDED_SERVER_H_

#include <httplib.h>

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "client/dashboard/dashboard.h"

namespace mcsweep {

class BoundedServer : public httplib::Server {
 public:
  explicit BoundedServer(HttpLimits limits);
  ~BoundedServer() override;

  // Ends the epoll and handler threads; connections still waiting or queued are closed. Call
  // before stop() (the listening socket), or after it: either order is safe.
  void StopGate();

  // After bind_to_port: the listening socket's queue of connections not yet accepted holds up
  // to max_connections (httplib's own is 5, so a burst of connects waited out SYN retries).
  void WidenBacklog();

  // Connections refused at once (over a cap) and closed for a late or oversized head, so far.
  int64_t refused() const;
  int64_t timed_out() const;

 private:
  struct Waiting {
    int fd;
    std::string peer;
    double deadline;
    std::string head;  // the bytes read so far
  };
  struct Ready {
    int fd;
    std::string peer;
    std::string head;
  };

  bool process_and_close_socket(socket_t sock) override;
  void EpollLoop();
  void HandlerLoop();
  // Reads what `w` has ready. True when its head is complete (it moves to ready_), false while
  // it waits; closes it and returns false on end of file, an error or too many bytes.
  bool ReadHead(Waiting& w);
  void Release(const std::string& peer);  // mu_ held
  void Serve(Ready& r);

  const HttpLimits limits_;
  int epoll_fd_ = -1;
  int wake_fd_ = -1;
  std::thread epoll_thread_;
  std::vector<std::thread> handlers_;

  mutable std::mutex mu_;
  std::condition_variable ready_cv_;
  bool stopping_ = false;
  std::vector<Waiting> incoming_;       // handed over, not yet in the epoll set
  std::deque<Ready> ready_;             // heads complete, waiting for a handler
  std::map<std::string, int> held_;     // connections held per peer address
  std::map<std::string, int> serving_;  // connections being handled per peer address
  int total_ = 0;
  int64_t refused_ = 0, timed_out_ = 0;
};

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_DASHBOARD_BOUNDED_SERVER_H_
