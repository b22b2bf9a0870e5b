// The dashboard: a read-only HTTP server over a results database, serving one page and a small
// JSON API that the page polls while sweeps run. Every request opens the database read-only, so
// the server never writes and never blocks a coordinator writing the same file.
//
// The API (GET only; every response is JSON but the page itself):
//   /api/sweeps                       every sweep's counts (as `status` gives them)
//   /api/sweeps/ID                    the sweep's counts, what its file says (method, log-scale
//                                     parameters, scheduler), its swept parameters, one row per
//                                     job, and its search: each configuration's score in the
//                                     order tried with the best so far, and each parameter's
//                                     importance (as `results --history` and `--importance`)
//                                     A sweep of more than 2,000 jobs is paged: the rows of its
//                                     chart only (its 20 best configurations, 50 seeds each),
//                                     and a history of at most 5,000 trials
//   /api/sweeps/ID/jobs?offset=O      rows [O, O + L) of its table (L at most 1,000; 100 by
//       &limit=L&sort=KEY&desc=0|1    default) sorted by a column or parameter (id by default),
//       &where=K=V                    those where K reads V only, and how many there are
//   /api/sweeps/ID/curves?width=W     its episodes averaged in buckets of W episodes, per job;
//       &jobs=A,B&from=KA,KB          only jobs A and B, from their buckets KA and KB on (the
//                                     buckets a chart still lacks: incremental updates)
//   /api/jobs/ID/episodes?after=N     up to `limit` (default 1,000) of a job's episodes after N
//       &limit=L
// Anything else is 404; a malformed or out-of-range query parameter is 400 naming it; with a
// token, a request that does not carry it (`Authorization: Bearer T` or `?token=T`) is 401.
#ifndef MCSWEEP_CLIENT_DASHBOARD_DASHBOARD_H_
#define MCSWEEP_CLIENT_DASHBOARD_DASHBOARD_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "client/agent_view/model_size.h"
#include "common/status.h"

namespace mcsweep {

// What the server's connections may hold (client/dashboard/bounded_server.h has the rules).
struct HttpLimits {
  int threads = 8;            // requests handled at once
  int max_connections = 512;  // connections held at once, in all
  int max_per_peer = 128;     // connections held at once from one address
  double head_seconds = 10;   // to send the request line and headers
  double reply_seconds = 30;  // to take the reply
  size_t max_head_bytes = 16384;
};

struct DashboardOptions {
  std::string db;                         // the results database, opened read-only per request
  std::string listen = "127.0.0.1:8080";  // HOST:PORT; port 0 picks a free one
  std::string token;                      // empty: no token (loopback only)
  // The options' names, for messages: `dashboard`'s, or `coordinator`'s --http, --http-token-file.
  std::string listen_flag = "--listen";
  std::string token_flag = "--token-file";
  HttpLimits limits;
  // What a job's model would weigh, for the agent page's reason when none was kept (given by
  // the binary, which links the trainers; none: the reason is the models: rule's alone).
  ModelSizeFn model_size;
};

// One HTTP response, as the server sends it.
struct HttpReply {
  HttpReply() = default;
  HttpReply(int status_, std::string content_type_, std::string body_, std::string attachment_ = "")
      : status(status_),
        content_type(std::move(content_type_)),
        body(std::move(body_)),
        attachment(std::move(attachment_)) {}
  int status = 200;
  std::string content_type = "application/json; charset=utf-8";
  std::string body;
  std::string attachment;  // a download: the file name it is saved as; "" for a page or data
};

// The API without the network: the reply to GET `path` with the decoded query parameters
// `query` (name, value pairs in order). For tests and for the server.
HttpReply HandleDashboardRequest(const std::string& db, const std::string& path,
                                 const std::vector<std::pair<std::string, std::string>>& query,
                                 const ModelSizeFn& model_size = nullptr);

// HOST:PORT split and checked; InvalidArgument naming `flag` otherwise.
StatusOr<std::pair<std::string, int>> ParseListenAddress(const std::string& listen,
                                                         const std::string& flag = "--listen");

// Whether HOST can only be reached from this machine (127.0.0.0/8, localhost, ::1).
bool IsLoopbackHost(const std::string& host);

class DashboardServer {
 public:
  // Refuses (InvalidArgument) a non-loopback address without a token, and a token shorter than
  // 16 characters.
  static StatusOr<std::unique_ptr<DashboardServer>> Create(const DashboardOptions& options);
  ~DashboardServer();

  // Binds; returns the bound port.
  StatusOr<int> Bind();
  // Serves until Stop() (from another thread) or `stop` turns true.
  Status Serve(const std::atomic<bool>& stop);
  void Stop();

 private:
  struct Impl;
  explicit DashboardServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_DASHBOARD_DASHBOARD_H_
