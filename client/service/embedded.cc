#include "client/service/embedded.h"

#include <chrono>
#include <thread>

#include "client/command_util.h"

namespace mcsweep {
namespace {

constexpr const char* kEndpoint = "inproc://mcsweep-run";

WorkerOptions Embedded(WorkerOptions w) {
  w.endpoint = kEndpoint;
  return w;
}

}  // namespace

EmbeddedService::EmbeddedService(Store& store, AlgorithmParams algorithms,
                                 CoordinatorOptions coordinator, WorkerOptions worker)
    : coordinator_(ctx_, store, std::move(algorithms), std::move(coordinator)),
      worker_(ctx_, Embedded(std::move(worker))),
      endpoint_(kEndpoint) {}

EmbeddedService::~EmbeddedService() { (void)Stop(); }

Status EmbeddedService::Start() {
  auto bound = coordinator_.Bind(endpoint_);
  if (!bound.ok()) return bound.status();
  MCSWEEP_RETURN_IF_ERROR(coordinator_.Recover());
  coordinator_thread_ = std::thread([this] {
    coordinator_status_ = coordinator_.Run(stop_coordinator_);
    coordinator_done_.store(true);
  });
  worker_thread_ = std::thread([this] {
    worker_status_ = worker_.Run(stop_worker_);
    worker_done_.store(true);
  });
  return Status::Ok();
}

StatusOr<wire::Envelope> EmbeddedService::Request(wire::Envelope request, int timeout_ms) {
  auto reply = mcsweep::Request(ctx_, endpoint_, std::move(request), timeout_ms);
  if (!reply.ok()) return reply.status();
  if (reply->has_error()) return FromWireError(reply->error());
  return reply;
}

Status EmbeddedService::Stop() {
  // The worker first: its last batches reach a coordinator that still listens.
  stop_worker_ = true;
  const bool was_running = worker_thread_.joinable();
  if (worker_thread_.joinable()) worker_thread_.join();
  // Then until the coordinator has heard its goodbye (it counts no worker): the jobs it was
  // running are queued again in the database, not left "running" with nothing running them.
  // Bounded: a coordinator that has failed answers nothing.
  for (int round = 0; was_running && !coordinator_done_.load() && round < 40; ++round) {
    wire::Envelope query;
    query.mutable_status_query();
    auto reply = Request(query, 500);
    if (!reply.ok() || reply->status_reply().workers() == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  stop_coordinator_ = true;
  if (coordinator_thread_.joinable()) coordinator_thread_.join();
  if (!coordinator_status_.ok()) return coordinator_status_.WithContext("coordinator");
  if (!worker_status_.ok()) return worker_status_.WithContext("worker");
  return Status::Ok();
}

}  // namespace mcsweep
