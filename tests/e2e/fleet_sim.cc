// mcsweep_fleet_sim ENDPOINT WORKERS SECONDS [busy]: a fleet of WORKERS simulated workers in one
// process (tests/simulated_fleet.h: the real protocol's heartbeat, at the period the coordinator
// asks), for SECONDS or until SIGTERM; busy ones say their one slot is taken by a job not ours.
// At its end it prints "sent N longest_period S": the heartbeats sent, and the longest period
// any worker was asked (seconds).
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <zmq.hpp>

#include "common/transport.h"
#include "tests/simulated_fleet.h"

namespace {
std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s ENDPOINT WORKERS SECONDS [busy]\n", argv[0]);
    return 2;
  }
  const int workers = std::atoi(argv[2]);
  const double seconds = std::atof(argv[3]);
  if (workers < 1 || workers > 20000 || !(seconds > 0)) {
    std::fprintf(stderr, "WORKERS must be in 1-20000 and SECONDS above 0\n");
    return 2;
  }
  // Two descriptors a socket (its connection and its mailbox): up to the hard limit.
  rlimit files{};
  if (getrlimit(RLIMIT_NOFILE, &files) == 0) {
    files.rlim_cur = files.rlim_max;
    (void)setrlimit(RLIMIT_NOFILE, &files);
  }
  signal(SIGTERM, OnSignal);
  signal(SIGINT, OnSignal);
  mcsweep::TransportContext ctx;
  ctx.get().set(zmq::ctxopt::max_sockets, workers + 64);  // ZeroMQ's default is 1,023
  // Named after the process, so that two fleets on one coordinator do not share routing ids.
  mcsweep::test::SimulatedFleet fleet(ctx, argv[1], workers,
                                      argc > 4 && std::string(argv[4]) == "busy",
                                      "fleet" + std::to_string(getpid()) + "-");
  fleet.Beat(seconds, &g_stop);
  std::printf("sent %lld longest_period %.3f\n", static_cast<long long>(fleet.sent()),
              fleet.longest_period());
  std::fflush(stdout);
  return 0;
}
