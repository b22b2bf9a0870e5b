// Simulated workers for the fleet benchmarks and the fleet test: one DEALER socket each, with
// the real protocol's heartbeat (one CPU, free or busy with a job not ours), at the period the
// coordinator asks (its heartbeat's interval_ms), else once a second. They run no job.
#ifndef MCSWEEP_TESTS_SIMULATED_FLEET_H_
#define MCSWEEP_TESTS_SIMULATED_FLEET_H_

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <queue>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/transport.h"
#include "proto/mcsweep.pb.h"

namespace mcsweep::test {

class SimulatedFleet {
 public:
  SimulatedFleet(TransportContext& ctx, const std::string& endpoint, int workers, bool busy,
                 const std::string& prefix = "") {
    for (int i = 0; i < workers; ++i) {
      const std::string name = prefix + (busy ? "busy-" : "sim-") + std::to_string(i);
      sockets_.push_back(std::make_unique<DealerSocket>(ctx, name));
      (void)sockets_.back()->Connect(endpoint);
      wire::Envelope hb;
      hb.mutable_heartbeat()->set_slots(1);
      if (busy) hb.mutable_heartbeat()->set_busy(1);
      hb.mutable_heartbeat()->set_worker(name);
      hb.mutable_heartbeat()->mutable_offer()->set_cpus(1);
      beats_.push_back(EncodeEnvelope(hb));
      periods_.push_back(1.0);
    }
  }

  // Beats for `seconds` or until `stop`: first spread evenly over a second, then each worker at
  // its period. A later call goes on where this one ended.
  void Beat(double seconds, const std::atomic<bool>* stop = nullptr) {
    const size_t n = sockets_.size();
    if (n == 0) return;
    const double start = Now();
    if (next_.empty()) {
      for (size_t i = 0; i < n; ++i) next_.emplace(start + static_cast<double>(i) / n, i);
    }
    while (stop == nullptr || !stop->load()) {
      const auto [at, i] = next_.top();
      if (at - start > seconds) return;
      next_.pop();
      std::this_thread::sleep_until(std::chrono::steady_clock::time_point(
          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
              std::chrono::duration<double>(at))));
      sockets_[i]->Send(beats_[i]);
      ++sent_;
      while (auto frame = sockets_[i]->Receive(0)) {
        wire::Envelope e;
        if (!DecodeEnvelope(*frame, &e) || !e.has_heartbeat()) continue;
        // As a worker does: its own period (1 s), or the coordinator's when longer.
        periods_[i] = std::max(1.0, std::min(600000, e.heartbeat().interval_ms()) / 1000.0);
        longest_ = std::max(longest_, periods_[i]);
      }
      next_.emplace(at + periods_[i], i);
    }
  }

  int64_t sent() const { return sent_; }
  double longest_period() const { return longest_; }  // the longest any worker was asked

 private:
  static double Now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  std::vector<std::unique_ptr<DealerSocket>> sockets_;
  std::vector<std::string> beats_;
  std::vector<double> periods_;
  // (when, worker): the next heartbeat of each, earliest first.
  std::priority_queue<std::pair<double, size_t>, std::vector<std::pair<double, size_t>>,
                      std::greater<>>
      next_;
  int64_t sent_ = 0;
  double longest_ = 1.0;
};

}  // namespace mcsweep::test

#endif  // MCSWEEP_TESTS_SIMULATED_FLEET_H_
