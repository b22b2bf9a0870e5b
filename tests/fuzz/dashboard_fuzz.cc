// Fuzz target: what the dashboard and the command line read from text. The first byte chooses:
// 0, a request to the dashboard's API (the rest is a path, a newline and a query string, decoded
// as the HTTP server decodes it) over a small stored sweep; 1, a --listen address and a ZeroMQ
// endpoint; 2, the numbers and parameter values read from text (ParseInt, ParseDouble, every
// registered parameter's ParseParamValue). Any reply is fine but a crash, a hang or a reply that
// is not JSON where the API promises JSON.
#include <httplib.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "client/dashboard/dashboard.h"
#include "common/sweep_expansion.h"
#include "common/text.h"
#include "common/transport.h"
#include "coordinator/store.h"
#include "tests/fuzz/fuzz_setup.h"

namespace mcsweep {
namespace {

constexpr const char* kSpec =
    "name: fuzz\nalgorithm: qlearning\nepisodes: 5\nseeds: [1, 2]\n"
    "parameters:\n  alpha: [0.1, 0.5]\n";

// A database holding one sweep of four jobs, some of their episodes stored, one job done.
std::string Database() {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("mcsweep-dashboard-fuzz-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string db = (dir / "d.db").string();
  std::filesystem::remove(db);
  auto store = std::move(Store::Open(db)).value();
  auto spec = ParseSweepSpec(kSpec, "fuzz.yaml", fuzz::Algorithms());
  auto jobs = ExpandSweep(*spec, "fuzz.yaml", fuzz::Algorithms(), 100);
  NewSweep sweep;
  sweep.name = "fuzz";
  sweep.algorithm = "qlearning";
  sweep.spec_text = kSpec;
  sweep.episodes_per_job = 5;
  if (!store->CreateSweep(sweep, *jobs).ok()) __builtin_trap();
  std::vector<EpisodeResult> rows(5);
  for (int i = 0; i < 5; ++i) {
    rows[i].episode = i;
    rows[i].total_reward = -200 + 10 * i;
    rows[i].steps = 200 - 10 * i;
  }
  (void)store->Begin();
  (void)store->MarkRunning(1, "w", 1, 1.0);
  (void)store->InsertEpisodes(1, rows);
  rows.resize(2);
  (void)store->InsertEpisodes(2, rows);
  (void)store->MarkFinished(1, JobStatus::kDone, "", 2.0);
  (void)store->Commit();
  return db;
}

}  // namespace
}  // namespace mcsweep

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mcsweep;
  static const std::string db = Database();
  if (size < 1) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  switch (data[0] % 3) {
    case 0: {
      const size_t newline = text.find('\n');
      const std::string path = text.substr(0, newline);
      httplib::Params params;
      if (newline != std::string::npos)
        httplib::detail::parse_query_text(text.substr(newline + 1), params);
      const std::vector<std::pair<std::string, std::string>> query(params.begin(), params.end());
      const HttpReply reply = HandleDashboardRequest(db, path, query);
      if (reply.content_type.rfind("application/json", 0) == 0 &&
          !nlohmann::json::accept(reply.body)) {
        __builtin_trap();  // the API promised JSON
      }
      break;
    }
    case 1:
      (void)ParseListenAddress(text, "--listen");
      (void)IsLoopbackHost(text);
      (void)CheckEndpoint(text, true);
      (void)CheckEndpoint(text, false);
      break;
    default:
      (void)ParseInt(text);
      (void)ParseDouble(text);
      for (const auto& [algorithm, specs] : fuzz::Algorithms()) {
        for (const ParamSpec& spec : specs) (void)ParseParamValue(spec, text);
      }
  }
  return 0;
}
