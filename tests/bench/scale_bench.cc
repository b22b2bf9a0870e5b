// One coordinator at a million jobs, each figure beside its bare limit in the same run:
// - a 1,000,000-job sweep submitted to a real coordinator until a worker holds its first job
//   (parsed, checked, expanded, stored, queued), against the same rows through a bare batched
//   SQLite insert; the coordinator's memory growth in the counters;
// - `status` of that sweep through the coordinator (a StatusQuery round trip);
// - `results --by-config` and `results --top 10` of a million jobs done (one episode each), as
//   the command runs them on the database, against reading the same rows with one bare query;
// - an idle fleet of 1,000 and 10,000 simulated workers (the real heartbeat, at the period asked):
//   the share of a core it costs the coordinator;
// - 10,000 short jobs on a real worker beside 10,000 busy simulated workers, against alone.
#include <benchmark/benchmark.h>
#include <pthread.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <time.h>

#include <atomic>
#include <filesystem>
#include <optional>
#include <sstream>
#include <thread>
#include <zmq.hpp>

#include "client/query/commands.h"
#include "common/database/objective_sql.h"
#include "common/transport.h"
#include "coordinator/coordinator.h"
#include "coordinator/store.h"
#include "tests/bench/ratio_reporter.h"
#include "tests/testutil.h"
#include "worker/trainer.h"
#include "worker/worker_loop.h"

namespace mcsweep {
namespace {

constexpr int64_t kJobs = 1000000;

// 1,000 configurations x 1,000 seeds of one-episode Q-learning jobs.
const std::string kMillionJobs =
    "name: million\nalgorithm: qlearning\nepisodes: 1\nmax_steps: 20\nrepeats: 1000\n"
    "parameters:\n"
    "  alpha: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]\n"
    "  gamma: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]\n"
    "  bins: [10, 12, 14, 16, 18, 20, 22, 24, 26, 28]\n";

AlgorithmParams Algorithms() {
  AlgorithmParams out;
  for (const TrainerInfo& t : Trainers()) out[t.name] = t.params;
  return out;
}

long RssKb() {
  long rss = 0;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) rss = std::stol(line.substr(6));
  }
  return rss;
}

long PeakRssKb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// The bare limit of a submit: a million job rows (the same columns and a parameter text each)
// through one prepared INSERT in one transaction, into a table with the same index.
void BM_BareInsertOfAMillionJobRows(benchmark::State& state) {
  for (auto _ : state) {
    test::TempDir dir;
    sqlite3* db = nullptr;
    sqlite3_open((dir.path() / "bare.db").c_str(), &db);
    sqlite3_exec(db,
                 "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; CREATE TABLE jobs (id "
                 "INTEGER PRIMARY KEY, sweep_id INTEGER NOT NULL, idx INTEGER NOT NULL, params "
                 "TEXT NOT NULL, seed INTEGER NOT NULL, status TEXT NOT NULL DEFAULT 'queued', "
                 "UNIQUE (sweep_id, idx)); CREATE INDEX by_status ON jobs(sweep_id, status);",
                 nullptr, nullptr, nullptr);
    sqlite3_exec(db, "BEGIN", nullptr, nullptr, nullptr);
    sqlite3_stmt* ins = nullptr;
    sqlite3_prepare_v2(db, "INSERT INTO jobs (sweep_id, idx, params, seed) VALUES (1, ?, ?, ?)", -1,
                       &ins, nullptr);
    const std::string params =
        R"({"alpha":0.1,"bins":10,"episodes":1,"epsilon":0.1,"gamma":0.1,"max_steps":20})";
    for (int64_t i = 0; i < kJobs; ++i) {
      sqlite3_reset(ins);
      sqlite3_bind_int64(ins, 1, i);
      sqlite3_bind_text(ins, 2, params.data(), static_cast<int>(params.size()), SQLITE_STATIC);
      sqlite3_bind_int64(ins, 3, i % 1000);
      sqlite3_step(ins);
    }
    sqlite3_finalize(ins);
    sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  state.SetItemsProcessed(state.iterations() * kJobs);
}
BENCHMARK(BM_BareInsertOfAMillionJobRows)->Unit(benchmark::kMillisecond)->Iterations(1);

// A coordinator holding the million-job sweep, for the status benchmark after the submit.
struct Held {
  test::TempDir dir;
  std::unique_ptr<Store> store;
  TransportContext ctx;
  std::unique_ptr<Coordinator> coordinator;
  std::atomic<bool> stop{false};
  std::thread loop;
  std::string endpoint = "inproc://scale-bench";
  ~Held() {
    stop = true;
    if (loop.joinable()) loop.join();
  }
};
Held& TheCoordinator() {
  static Held held;
  return held;
}

// Submitted to a real coordinator (its store on disk) until a worker holds the first job.
void BM_SubmitAMillionJobsToTheFirstStart(benchmark::State& state) {
  Held& h = TheCoordinator();
  const long rss_before = RssKb();
  const long peak_before = PeakRssKb();
  for (auto _ : state) {
    h.store = std::move(*Store::Open((h.dir.path() / "million.db").string()));
    CoordinatorOptions options;
    options.max_jobs = kJobs;
    h.coordinator = std::make_unique<Coordinator>(h.ctx, *h.store, Algorithms(), options);
    (void)h.coordinator->Bind(h.endpoint);
    h.loop = std::thread([&h] { (void)h.coordinator->Run(h.stop); });
    // A worker with a free slot, beating as a real one does while the sweep is submitted.
    std::atomic<bool> started{false};
    std::thread worker([&h, &started] {
      DealerSocket socket(h.ctx, "scale-worker");
      (void)socket.Connect(h.endpoint);
      wire::Envelope hb;
      hb.mutable_heartbeat()->set_slots(1);
      hb.mutable_heartbeat()->set_worker("scale-worker");
      for (int i = 0; i < 1200 && !started; ++i) {  // at most 120 s
        if (i % 5 == 0) socket.Send(EncodeEnvelope(hb));
        auto frame = socket.Receive(100);
        wire::Envelope e;
        if (frame && DecodeEnvelope(*frame, &e) && e.has_assignment()) started = true;
      }
    });
    wire::Envelope submit;
    submit.mutable_submit()->set_spec_yaml(kMillionJobs);
    auto reply = Request(h.ctx, h.endpoint, submit, 120000);
    worker.join();
    if (!reply.ok()) state.SkipWithError(reply.status().message().c_str());
    if (!started) state.SkipWithError("no job started");
  }
  state.counters["rss_growth_MB"] = static_cast<double>(RssKb() - rss_before) / 1024.0;
  state.counters["peak_rss_growth_MB"] = static_cast<double>(PeakRssKb() - peak_before) / 1024.0;
  state.SetItemsProcessed(state.iterations() * kJobs);
}
BENCHMARK(BM_SubmitAMillionJobsToTheFirstStart)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

// `status` of the million-job sweep: a StatusQuery round trip to that coordinator.
void BM_StatusOfAMillionJobSweep(benchmark::State& state) {
  Held& h = TheCoordinator();
  if (!h.coordinator) return state.SkipWithError("no coordinator");
  for (auto _ : state) {
    wire::Envelope q;
    q.mutable_status_query()->set_sweep_id(1);
    auto reply = Request(h.ctx, h.endpoint, q, 10000);
    if (!reply.ok() || reply->status_reply().sweeps_size() != 1 ||
        reply->status_reply().sweeps(0).queued() + reply->status_reply().sweeps(0).running() !=
            kJobs) {
      state.SkipWithError("wrong status");
    }
  }
}
BENCHMARK(BM_StatusOfAMillionJobSweep)->Unit(benchmark::kMillisecond)->UseRealTime();

// A database of the million jobs done, one episode each (a reward per configuration and seed).
const std::string& DoneMillion() {
  static test::TempDir dir;
  static const std::string path = [] {
    const std::string p = (dir.path() / "done.db").string();
    auto store = Store::Open(p);
    auto parsed = ParseSweepSpec(kMillionJobs, "million.yaml", Algorithms());
    auto jobs = ExpandSweep(*parsed, "million.yaml", Algorithms(), kJobs);
    NewSweep sweep{"million", "qlearning", kMillionJobs, 1, 0, 0, "", {}, {}};
    (void)(*store)->CreateSweep(sweep, *jobs);
    store->reset();
    sqlite3* db = nullptr;
    sqlite3_open(p.c_str(), &db);
    // Each job's episode, then its end as the store writes it: what results reads kept on
    // its row.
    const JobResultsSql kept = JobResultsOf("jobs.id");
    const std::string sql =
        "BEGIN; INSERT INTO episode_blocks (job_id, first_episode, episodes, total_reward, "
        "steps, reached_goal, seconds) SELECT id, 0, 1, json_array(-20.0 + (id % 997) / 100.0), "
        "'[20]', '[0]', '[0.001]' FROM jobs; "
        "UPDATE jobs SET status = 'done', episodes = 1, attempts = 1, last100_mean = " +
        kept.last100_mean + ", best_reward = " + kept.best_reward +
        ", total_seconds = " + kept.total_seconds + ", last_eval = " + kept.last_eval + "; COMMIT;";
    sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr);
    sqlite3_close(db);
    return p;
  }();
  return path;
}

// The bare limit of a results query: every job's reward and parameters in one query.
void BM_BareReadOfAMillionJobResults(benchmark::State& state) {
  const std::string& path = DoneMillion();
  for (auto _ : state) {
    sqlite3* db = nullptr;
    sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(db,
                       "SELECT j.id, j.params, j.seed, e.total_reward FROM jobs j JOIN episodes "
                       "e ON e.job_id = j.id WHERE j.sweep_id = 1",
                       -1, &s, nullptr);
    double sum = 0;
    size_t bytes = 0;
    while (sqlite3_step(s) == SQLITE_ROW) {
      bytes += static_cast<size_t>(sqlite3_column_bytes(s, 1));
      sum += sqlite3_column_double(s, 3);
    }
    benchmark::DoNotOptimize(sum);
    benchmark::DoNotOptimize(bytes);
    sqlite3_finalize(s);
    sqlite3_close(db);
  }
  state.SetItemsProcessed(state.iterations() * kJobs);
}
BENCHMARK(BM_BareReadOfAMillionJobResults)->Unit(benchmark::kMillisecond)->UseRealTime();

// `mcsweep results 1 --db done.db` with --by-config (1,000 rows) or --top 10.
void Results(benchmark::State& state, bool by_config) {
  const std::string& path = DoneMillion();
  for (auto _ : state) {
    ResultsOptions o;
    o.source.db = path;
    o.sweep_id = 1;
    o.by_config = by_config;
    if (!by_config) o.top = 10;
    std::ostringstream out, err;
    if (RunResults(o, out, err) != 0) state.SkipWithError(err.str().c_str());
  }
  state.SetItemsProcessed(state.iterations() * kJobs);
}
void BM_ResultsByConfigOfAMillionJobs(benchmark::State& state) { Results(state, true); }
BENCHMARK(BM_ResultsByConfigOfAMillionJobs)->Unit(benchmark::kMillisecond)->UseRealTime();
void BM_ResultsTop10OfAMillionJobs(benchmark::State& state) { Results(state, false); }
BENCHMARK(BM_ResultsTop10OfAMillionJobs)->Unit(benchmark::kMillisecond)->UseRealTime();

// Simulated workers over loopback TCP, as a fleet on other machines would reach the
// coordinator: mcsweep_fleet_sim processes of at most 5,000 workers each (tests/e2e/fleet_sim.cc,
// the real protocol's heartbeat at the period the coordinator asks), stopped with SIGTERM when
// it goes out of scope.
class FleetProcesses {
 public:
  FleetProcesses(const test::TempDir& dir, const std::string& endpoint, int workers, bool busy) {
    for (int first = 0; first < workers; first += 5000) {
      const int n = std::min(5000, workers - first);
      const std::string tag = "fleet" + std::to_string(first);
      processes_.push_back(std::make_unique<test::Process>(
          MCSWEEP_FLEET_SIM,
          std::vector<std::string>{endpoint, std::to_string(n), "100000", busy ? "busy" : "free"},
          dir.path() / (tag + ".out"), dir.path() / (tag + ".err")));
    }
  }
  // Stops them; the longest period any was asked, in seconds (0 when none says).
  double Stop() {
    double longest = 0;
    for (auto& p : processes_) {
      p->Signal(SIGTERM);
      (void)p->Wait(std::chrono::seconds(30));
      long long sent = 0;
      double period = 0;
      if (std::sscanf(p->out().c_str(), "sent %lld longest_period %lf", &sent, &period) == 2) {
        longest = std::max(longest, period);
      }
    }
    processes_.clear();
    return longest;
  }
  ~FleetProcesses() { (void)Stop(); }

 private:
  std::vector<std::unique_ptr<test::Process>> processes_;
};

// The coordinator at `endpoint` counts `workers` live (asked every 0.5 s for at most `seconds`).
bool WaitForFleet(TransportContext& ctx, const std::string& endpoint, int64_t workers,
                  double seconds) {
  wire::Envelope q;
  q.mutable_status_query();
  for (int i = 0; i < static_cast<int>(2 * seconds); ++i) {
    auto status = Request(ctx, endpoint, q, 10000);
    if (status.ok() && status->status_reply().workers() >= workers) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  return false;
}

// This process's CPU time (user and system, all its threads), in seconds.
double ProcessCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// An idle fleet: `state.range(0)` simulated workers over loopback TCP (FleetProcesses), to a
// real coordinator in this process with nothing to run. The coordinator asks them to beat once a
// second up to 1,000 workers (the default --max-heartbeats), every 10 s at 10,000. What they
// cost it, its thread and ZeroMQ's I/O threads, as a share of one core over 20 s once all have
// joined and heard their period (the counter coordinator_core_share).
void BM_IdleFleet(benchmark::State& state) {
  const int workers = static_cast<int>(state.range(0));
  test::TempDir dir;
  auto store = Store::Open((dir.path() / "fleet.db").string());
  TransportContext ctx;
  Coordinator coordinator(ctx, **store, Algorithms(), CoordinatorOptions{});
  const auto endpoint = coordinator.Bind("tcp://127.0.0.1:*");
  std::atomic<bool> stop{false};
  std::thread loop([&] { (void)coordinator.Run(stop); });
  FleetProcesses fleet(dir, *endpoint, workers, /*busy=*/false);
  if (!WaitForFleet(ctx, *endpoint, workers, 120)) state.SkipWithError("the fleet did not join");
  std::this_thread::sleep_for(std::chrono::seconds(12));  // each heard the period asked of it
  double share = 0;
  for (auto _ : state) {
    const double cpu_before = ProcessCpuSeconds();
    const auto wall_before = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::seconds(20));
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_before).count();
    share = (ProcessCpuSeconds() - cpu_before) / wall;
  }
  if (!WaitForFleet(ctx, *endpoint, workers, 1)) state.SkipWithError("a simulated worker was lost");
  state.counters["coordinator_core_share"] = share;
  state.counters["period_asked_s"] = fleet.Stop();
  stop = true;
  loop.join();
}
BENCHMARK(BM_IdleFleet)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(1);

// A sweep of 10,000 short jobs (one 20-step episode each) run by a real worker of 2 threads
// (inproc), alone or beside `state.range(0)` simulated workers over TCP (FleetProcesses) that
// heartbeat as asked, as busy with jobs of their own: what a large fleet costs the sweep, from the
// submit to its end.
void BM_ShortJobsBesideAFleet(benchmark::State& state) {
  const int simulated = static_cast<int>(state.range(0));
  constexpr int64_t kShort = 10000;
  for (auto _ : state) {
    test::TempDir dir;
    auto store = Store::Open((dir.path() / "beside.db").string());
    TransportContext ctx;
    CoordinatorOptions options;
    options.jobs_ahead = 1;  // as the binary's coordinators
    Coordinator coordinator(ctx, **store, Algorithms(), options);
    const std::string endpoint = "inproc://beside-" + std::to_string(simulated);
    (void)coordinator.Bind(endpoint);
    const auto tcp = coordinator.Bind("tcp://127.0.0.1:*");  // the fleet's
    std::atomic<bool> stop{false}, worker_stop{false};
    std::thread loop([&] { (void)coordinator.Run(stop); });
    std::optional<FleetProcesses> fleet;
    if (simulated > 0) {
      fleet.emplace(dir, *tcp, simulated, /*busy=*/true);
      if (!WaitForFleet(ctx, endpoint, simulated, 120)) state.SkipWithError("no fleet");
      std::this_thread::sleep_for(std::chrono::seconds(12));  // each heard its period
    }
    WorkerOptions wo;
    wo.endpoint = endpoint;
    wo.threads = 2;
    Worker worker(ctx, wo);
    std::thread wt([&] { (void)worker.Run(worker_stop); });
    const auto begin = std::chrono::steady_clock::now();
    wire::Envelope submit;
    submit.mutable_submit()->set_spec_yaml(
        "name: beside\nalgorithm: qlearning\nepisodes: 1\nmax_steps: 20\nrepeats: " +
        std::to_string(kShort) + "\n");
    (void)Request(ctx, endpoint, submit, 60000);
    for (int i = 0; i < 1200000 && worker.jobs_finished() < kShort; ++i) {  // at most 120 s
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());
    if (worker.jobs_finished() < kShort) state.SkipWithError("the sweep did not end");
    worker_stop = true;
    wt.join();
    if (fleet) (void)fleet->Stop();
    stop = true;
    loop.join();
  }
  state.SetItemsProcessed(state.iterations() * kShort);
}
BENCHMARK(BM_ShortJobsBesideAFleet)
    ->Arg(0)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(1);

}  // namespace
}  // namespace mcsweep

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  // A connection a simulated worker: up to the hard limit of open files.
  rlimit files{};
  if (getrlimit(RLIMIT_NOFILE, &files) == 0) {
    files.rlim_cur = files.rlim_max;
    (void)setrlimit(RLIMIT_NOFILE, &files);
  }
  return mcsweep::bench::RunBenchmarksWithRatios(
      argc, argv,
      {
          {"a million jobs: submitted to the first start / bare insert of the rows",
           "BM_SubmitAMillionJobsToTheFirstStart/iterations:1/real_time",
           "BM_BareInsertOfAMillionJobRows/iterations:1"},
          {"results --by-config / the bare read of the same rows",
           "BM_ResultsByConfigOfAMillionJobs/real_time",
           "BM_BareReadOfAMillionJobResults/real_time"},
          {"10,000 short jobs: beside 10,000 busy simulated workers / alone",
           "BM_ShortJobsBesideAFleet/10000/iterations:1/manual_time",
           "BM_ShortJobsBesideAFleet/0/iterations:1/manual_time"},
          {"results --top 10 / the bare read of the same rows",
           "BM_ResultsTop10OfAMillionJobs/real_time", "BM_BareReadOfAMillionJobResults/real_time"},
      });
}
