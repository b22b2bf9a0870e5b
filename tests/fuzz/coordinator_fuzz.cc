// Fuzz target: frames from peers through a real coordinator's round. The input is a sequence of
// records, each one byte naming the peer, two bytes of length (little-endian) and the frame; an
// input that is not such a sequence is one frame. A record whose peer byte is even is sent over
// inproc to a coordinator with no keys (every message is anyone's to send), fresh for each input
// with its store in a temporary file; an odd one goes over ipc, under CURVE, from a peer holding
// a worker's key or a client's, to one coordinator kept for the whole run (its role checks, and
// whatever state the inputs build up). Each record is followed by a round, the clock 0.4 s on.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "coordinator/coordinator.h"
#include "tests/fuzz/fuzz_setup.h"

namespace mcsweep {
namespace {

struct Record {
  uint8_t peer;
  std::string frame;
};

std::vector<Record> Records(const uint8_t* data, size_t size) {
  std::vector<Record> out;
  size_t at = 0;
  while (at + 3 <= size && out.size() < 64) {
    const size_t length = data[at + 1] | (static_cast<size_t>(data[at + 2]) << 8);
    if (at + 3 + length > size) break;
    out.push_back({data[at], std::string(reinterpret_cast<const char*>(data + at + 3), length)});
    at += 3 + length;
  }
  if (out.empty() || at != size) {
    out.assign(1, Record{0, std::string(reinterpret_cast<const char*>(data), size)});
  }
  return out;
}

std::filesystem::path TempDir() {
  static const std::filesystem::path dir = [] {
    const char* shm = "/dev/shm";
    auto base = std::filesystem::exists(shm) ? std::filesystem::path(shm)
                                             : std::filesystem::temp_directory_path();
    auto d = base / ("mcsweep-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

CoordinatorOptions Options() {
  CoordinatorOptions o;
  o.max_jobs = 2000;
  o.environments = {{"qlearning", "MountainCar-v0"},
                    {"dqn", "MountainCar-v0"},
                    {"a2c", "MountainCarContinuous-v0"}};
  o.check_job = fuzz::MemoryCheck();
  return o;
}

// The coordinator under CURVE, its peers and its clock, for the whole run.
struct Secured {
  Secured() {
    const CurveKeyPair server = *GenerateCurveKeyPair(), worker = *GenerateCurveKeyPair(),
                       client = *GenerateCurveKeyPair();
    store = std::move(Store::Open((TempDir() / "secured.db").string())).value();
    CoordinatorOptions o = Options();
    o.security.keys = server;
    o.security.allowed = {{worker.public_key, PeerRole::kWorker},
                          {client.public_key, PeerRole::kClient}};
    coordinator =
        std::make_unique<Coordinator>(ctx, *store, fuzz::Algorithms(), o, [this] { return now; });
    const std::string endpoint = "ipc://" + (TempDir() / "secured.sock").string();
    if (!coordinator->Bind(endpoint).ok()) __builtin_trap();
    peers.push_back(
        std::make_unique<DealerSocket>(ctx, "worker", ClientSecurity{server.public_key, worker}));
    peers.push_back(
        std::make_unique<DealerSocket>(ctx, "client", ClientSecurity{server.public_key, client}));
    for (auto& p : peers) (void)p->Connect(endpoint);
  }
  TransportContext ctx;
  std::unique_ptr<Store> store;
  std::unique_ptr<Coordinator> coordinator;
  std::vector<std::unique_ptr<DealerSocket>> peers;
  double now = 1000;
};

void Drain(std::vector<std::unique_ptr<DealerSocket>>& peers) {
  for (auto& p : peers) {
    for (int i = 0; i < 1000 && p->Receive(0); ++i) {
    }
  }
}

}  // namespace
}  // namespace mcsweep

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mcsweep;
  static TransportContext* ctx = new TransportContext;
  static Secured* secured = new Secured;
  static int64_t inputs = 0;
  const std::vector<Record> records = Records(data, size);

  const std::string db = (TempDir() / "fresh.db").string();
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
  auto store = Store::Open(db);
  if (!store.ok()) __builtin_trap();
  double now = 1000;
  Coordinator fresh(*ctx, **store, fuzz::Algorithms(), Options(), [&now] { return now; });
  const std::string endpoint = "inproc://fuzz-" + std::to_string(++inputs);
  if (!fresh.Bind(endpoint).ok()) __builtin_trap();
  std::vector<std::unique_ptr<DealerSocket>> peers;
  for (int i = 0; i < 3; ++i) {
    peers.push_back(std::make_unique<DealerSocket>(*ctx, "peer-" + std::to_string(i)));
    (void)peers.back()->Connect(endpoint);
  }
  for (const Record& r : records) {
    if (r.peer % 2 == 0) {
      peers[(r.peer / 2) % peers.size()]->Send(r.frame);
      now += 0.4;
      (void)fresh.RunOnce(0);
      Drain(peers);
    } else {
      secured->peers[(r.peer / 2) % secured->peers.size()]->Send(r.frame);
      secured->now += 0.4;
      for (int i = 0; i < 3; ++i) (void)secured->coordinator->RunOnce(1);
      Drain(secured->peers);
    }
  }
  return 0;
}
