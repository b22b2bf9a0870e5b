// EmbeddedService: the sweep service inside one process, for `mcsweep run`. A coordinator on its
// own thread owns the store; a worker (its I/O thread and trainer threads) runs beside it; they
// talk over inproc exactly as separate processes talk over TCP, and requests reach the
// coordinator as any client's do.
//
// Start(), Request(), failed() and Stop() are called from one thread, the owner's. The
// coordinator's and the worker's results are handed over through atomics: each thread writes its
// Status before it raises its done flag.
#ifndef MCSWEEP_CLIENT_SERVICE_EMBEDDED_H_
#define MCSWEEP_CLIENT_SERVICE_EMBEDDED_H_

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "common/status.h"
#include "common/transport.h"
#include "coordinator/coordinator.h"
#include "coordinator/store.h"
#include "worker/worker_loop.h"

namespace mcsweep {

class EmbeddedService {
 public:
  // `worker.endpoint` is ignored: the service picks its inproc endpoint.
  EmbeddedService(Store& store, AlgorithmParams algorithms, CoordinatorOptions coordinator,
                  WorkerOptions worker);
  ~EmbeddedService();  // Stop()s if still running
  EmbeddedService(const EmbeddedService&) = delete;
  EmbeddedService& operator=(const EmbeddedService&) = delete;

  // Binds, recovers the store's unfinished jobs and starts the threads.
  Status Start();
  // One request and its reply; the coordinator's Error reply as a Status.
  StatusOr<wire::Envelope> Request(wire::Envelope request, int timeout_ms);
  // Whether the coordinator or the worker has stopped by itself (with an error).
  bool failed() const { return coordinator_done_.load() || worker_done_.load(); }
  // Stops the worker, then the coordinator, and returns the first error either ended with.
  Status Stop();

 private:
  TransportContext ctx_;
  Coordinator coordinator_;
  Worker worker_;
  std::string endpoint_;
  std::atomic<bool> stop_coordinator_{false}, stop_worker_{false};
  // Written by each thread before its done flag is set, read only after it is seen set.
  Status coordinator_status_, worker_status_;
  std::atomic<bool> coordinator_done_{false}, worker_done_{false};
  std::thread coordinator_thread_, worker_thread_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_SERVICE_EMBEDDED_H_
