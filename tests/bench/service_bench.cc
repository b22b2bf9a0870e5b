// The sweep service's throughput, each beside its limit measured in the same run:
// - episodes stored per second by a real coordinator from many concurrent worker streams
//   (DEALER sockets over loopback TCP), against a bare SQLite insert of the same episodes as
//   blocks (schema 8), and as a row each (schema 7's shape, the limit before blocks);
// - expanding and storing a 100,000-job sweep (time, and peak memory in the counters);
// - a CPU-bound sweep on 2 worker threads against 1, through the real coordinator and worker.
#include <benchmark/benchmark.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "common/database/episode_blocks.h"
#include "common/sweep_expansion.h"
#include "common/transport.h"
#include "coordinator/coordinator.h"
#include "coordinator/store.h"
#include "tests/bench/ratio_reporter.h"
#include "tests/testutil.h"
#include "worker/child_process.h"
#include "worker/program_run.h"
#include "worker/trainer.h"
#include "worker/worker_loop.h"

namespace mcsweep {
namespace {

constexpr int kRowsPerBatch = 100;
constexpr int kStreams = 8;
constexpr int kBatchesPerStream = 50;  // per benchmark iteration

AlgorithmParams Algorithms() {
  AlgorithmParams out;
  for (const TrainerInfo& t : Trainers()) out[t.name] = t.params;
  return out;
}

// What a trainer's episodes hold: an exploration rate decaying by a factor an episode and a
// wall time measured to the nanosecond, doubles of all their digits (a whole reward is cheap to
// write, these are not).
double EpsilonAt(int64_t episode) {
  return 0.1 * std::pow(0.999, static_cast<double>(episode % 4096));
}
double SecondsAt(int64_t episode) { return 0.001 + 1e-9 * static_cast<double>(episode % 997); }

// The same episodes as the streams below send (a built-in trainer's: reward, steps, goal,
// epsilon, time), `kRowsPerBatch` a batch.
std::vector<EpisodeResult> BatchRows(int64_t first) {
  std::vector<EpisodeResult> rows(kRowsPerBatch);
  for (int r = 0; r < kRowsPerBatch; ++r) {
    rows[r].episode = first + r;
    rows[r].total_reward = -150.0;
    rows[r].steps = 150;
    rows[r].reached_goal = true;
    rows[r].epsilon = EpsilonAt(first + r);
    rows[r].seconds = SecondsAt(first + r);
  }
  return rows;
}

// The threads of this process now, by id.
std::set<pid_t> Threads() {
  std::set<pid_t> out;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/task")) {
    out.insert(static_cast<pid_t>(std::stol(e.path().filename().string())));
  }
  return out;
}

// The CPU seconds thread `tid` of this process has used, from its CPU clock (the clock id
// pthread_getcpuclockid makes of a thread's id).
double ThreadSeconds(pid_t tid) {
  const clockid_t clock = static_cast<clockid_t>((~static_cast<unsigned>(tid) << 3) | 6);
  timespec t{};
  if (clock_gettime(clock, &t) != 0) return 0;
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The limit of a row an episode (the shape of schema 7 and before): the same episodes through
// one prepared INSERT into a table of that shape, one transaction per 100 batches (about what
// the coordinator commits per round under load).
void BM_BareSqliteBatchedInsert(benchmark::State& state) {
  test::TempDir dir;
  sqlite3* db = nullptr;
  sqlite3_open((dir.path() / "bare.db").string().c_str(), &db);
  sqlite3_exec(db,
               "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; CREATE TABLE episodes ("
               "job_id INTEGER NOT NULL, episode INTEGER NOT NULL, total_reward REAL NOT NULL, "
               "steps INTEGER NOT NULL, reached_goal INTEGER NOT NULL, epsilon REAL, seconds "
               "REAL NOT NULL, eval_reward REAL, PRIMARY KEY (job_id, episode)) WITHOUT ROWID",
               nullptr, nullptr, nullptr);
  sqlite3_stmt* ins = nullptr;
  sqlite3_prepare_v2(db,
                     "INSERT OR IGNORE INTO episodes (job_id, episode, total_reward, steps, "
                     "reached_goal, epsilon, seconds, eval_reward) VALUES (?,?,?,?,?,?,?,?)",
                     -1, &ins, nullptr);
  int64_t episode = 0;
  for (auto _ : state) {
    sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
    for (int s = 0; s < kStreams; ++s) {
      for (int b = 0; b < kBatchesPerStream; ++b) {
        for (const EpisodeResult& r : BatchRows(episode + b * kRowsPerBatch)) {
          sqlite3_reset(ins);
          sqlite3_bind_int64(ins, 1, s + 1);
          sqlite3_bind_int64(ins, 2, r.episode);
          sqlite3_bind_double(ins, 3, r.total_reward);
          sqlite3_bind_int64(ins, 4, r.steps);
          sqlite3_bind_int(ins, 5, r.reached_goal ? 1 : 0);
          sqlite3_bind_double(ins, 6, r.epsilon);
          sqlite3_bind_double(ins, 7, r.seconds);
          sqlite3_bind_null(ins, 8);
          sqlite3_step(ins);
        }
      }
    }
    sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
    episode += kBatchesPerStream * kRowsPerBatch;
  }
  sqlite3_finalize(ins);
  sqlite3_close(db);
  state.SetItemsProcessed(state.iterations() * kStreams * kBatchesPerStream * kRowsPerBatch);
}
BENCHMARK(BM_BareSqliteBatchedInsert)->Unit(benchmark::kMillisecond)->UseRealTime();

// The limit of schema 8's blocks: the same episodes encoded (EncodeEpisodeBlock) and inserted a
// block a batch, by one prepared INSERT into the store's own table, 100 batches a transaction.
void BM_BareSqliteBlockInsert(benchmark::State& state) {
  test::TempDir dir;
  auto store = Store::Open((dir.path() / "bare.db").string());  // same schema and pragmas
  store->reset();
  sqlite3* db = nullptr;
  sqlite3_open((dir.path() / "bare.db").string().c_str(), &db);
  sqlite3_exec(db, "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL", nullptr, nullptr, nullptr);
  sqlite3_stmt* ins = nullptr;
  sqlite3_prepare_v2(db,
                     "INSERT INTO episode_blocks (job_id, first_episode, episodes, total_reward, "
                     "steps, reached_goal, epsilon, seconds, eval_reward, metrics) VALUES "
                     "(?,?,?,?,?,?,?,?,?,?)",
                     -1, &ins, nullptr);
  int64_t episode = 0;
  EpisodeBlockText text;
  const double cpu0 = ThreadSeconds(gettid());
  for (auto _ : state) {
    sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
    for (int s = 0; s < kStreams; ++s) {
      for (int b = 0; b < kBatchesPerStream; ++b) {
        const auto rows = BatchRows(episode + b * kRowsPerBatch);
        (void)EncodeEpisodeBlock(rows.data(), rows.size(), &text);
        sqlite3_reset(ins);
        sqlite3_bind_int64(ins, 1, s + 1);
        sqlite3_bind_int64(ins, 2, rows[0].episode);
        sqlite3_bind_int64(ins, 3, kRowsPerBatch);
        BindEpisodeBlock(ins, 4, text);
        sqlite3_step(ins);
      }
    }
    sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
    episode += kBatchesPerStream * kRowsPerBatch;
  }
  sqlite3_finalize(ins);
  sqlite3_close(db);
  const int64_t episodes = state.iterations() * kStreams * kBatchesPerStream * kRowsPerBatch;
  state.SetItemsProcessed(episodes);
  // One thread does it all: its rate on a core of its own.
  state.counters["per_core"] = static_cast<double>(episodes) / (ThreadSeconds(gettid()) - cpu0);
}
BENCHMARK(BM_BareSqliteBlockInsert)->Unit(benchmark::kMillisecond)->UseRealTime();

// A fake worker stream: registers, takes one job, then sends batches and counts acks.
class Stream {
 public:
  // `metrics`: named metrics on every episode, as a user's program (named "bench") reports them.
  Stream(TransportContext& ctx, const std::string& endpoint, int index, int metrics = 0)
      : socket_(ctx, "bench-" + std::to_string(index)), metrics_(metrics) {
    (void)socket_.Connect(endpoint);
    wire::Envelope hb;
    hb.mutable_heartbeat()->set_slots(1);
    if (metrics > 0) hb.mutable_heartbeat()->add_programs("bench");
    hb.mutable_heartbeat()->set_worker("bench-" + std::to_string(index));
    socket_.Send(EncodeEnvelope(hb));
  }
  // Waits for the assignment.
  bool Assigned(int timeout_ms) {
    while (auto frame = socket_.Receive(timeout_ms)) {
      wire::Envelope e;
      if (DecodeEnvelope(*frame, &e) && e.has_assignment()) {
        job_ = e.assignment().job_id();
        attempt_ = e.assignment().attempt();
        return true;
      }
    }
    return false;
  }
  // Encodes the next `n` batches, to be sent by SendPrepared: a worker's cost of making them is
  // not the coordinator's, and is left out of the timing.
  void PrepareBatches(int n) {
    prepared_.clear();
    for (int b = 0; b < n; ++b) {
      wire::Envelope e;
      wire::EpisodeBatch* batch = e.mutable_batch();
      batch->set_job_id(job_);
      batch->set_attempt(attempt_);
      batch->set_batch_seq(++seq_);
      for (int r = 0; r < kRowsPerBatch; ++r) {
        wire::Episode* ep = batch->add_episodes();
        ep->set_episode(next_episode_++);
        ep->set_total_reward(-150.0);
        ep->set_steps(150);
        ep->set_seconds(SecondsAt(next_episode_ - 1));
        ep->set_eval_reward(std::nan(""));
        if (metrics_ > 0) {
          ep->set_epsilon(std::nan(""));
          for (int m = 0; m < metrics_; ++m) {
            wire::Metric* metric = ep->add_metrics();
            metric->set_name(m == 0 ? "loss" : "entropy");
            metric->set_value(0.25 * (m + 1) + SecondsAt(next_episode_));
          }
        } else {
          ep->set_reached_goal(true);
          ep->set_epsilon(EpsilonAt(next_episode_ - 1));
        }
      }
      prepared_.push_back(EncodeEnvelope(e));
    }
  }
  void SendPrepared() {
    for (const std::string& frame : prepared_) socket_.Send(frame);
    pending_ += static_cast<int>(prepared_.size());
  }
  // Receives acks until none are pending; false on timeout.
  bool AwaitAcks(int timeout_ms) {
    while (pending_ > 0) {
      auto frame = socket_.Receive(timeout_ms);
      if (!frame) return false;
      wire::Envelope e;
      if (DecodeEnvelope(*frame, &e) && e.has_ack()) --pending_;
    }
    return true;
  }

 private:
  DealerSocket socket_;
  int64_t job_ = 0;
  int attempt_ = 0;
  uint64_t seq_ = 0;
  int64_t next_episode_ = 0;
  int pending_ = 0;
  int metrics_ = 0;
  std::vector<std::string> prepared_;
};

// Streams of episodes into a real coordinator (TCP, its store): a built-in trainer's, or with
// `metrics` named metrics a user's program's (its episodes checked as a program's, its metrics
// stored with them). The coordinator has a ZeroMQ context of its own, so that its threads (its
// loop, its I/O thread, its store's checkpointer) are told apart from the streams': `per_core` is
// the episodes stored for each CPU second those threads used, the rate of a coordinator on a core
// of its own, with the simulated workers elsewhere.
void StoreEpisodeStreams(benchmark::State& state, int metrics) {
  test::TempDir dir;
  const std::set<pid_t> before = Threads();  // the store's WAL checkpointer is the coordinator's
  auto store = Store::Open((dir.path() / "coord.db").string());
  TransportContext coordinator_ctx;
  Coordinator coordinator(coordinator_ctx, **store, Algorithms(), CoordinatorOptions{});
  const std::string endpoint = *coordinator.Bind("tcp://127.0.0.1:*");
  std::atomic<bool> stop{false};
  std::thread loop([&] { (void)coordinator.Run(stop); });
  pthread_setname_np(loop.native_handle(), "coordinator");  // as profilers show it
  std::vector<pid_t> coordinator_threads;
  for (pid_t t : Threads()) {
    if (!before.count(t)) coordinator_threads.push_back(t);
  }
  TransportContext ctx;
  // One long job per stream.
  const std::string spec =
      std::string(metrics > 0 ? "name: bench\nalgorithm: program\nprogram: bench\n"
                              : "name: bench\nalgorithm: qlearning\n") +
      "episodes: 100000000\nrepeats: " + std::to_string(kStreams) + "\n";
  wire::Envelope submit;
  submit.mutable_submit()->set_spec_yaml(spec);
  (void)Request(ctx, endpoint, submit, 10000);
  std::vector<std::unique_ptr<Stream>> streams;
  for (int s = 0; s < kStreams; ++s) {
    streams.push_back(std::make_unique<Stream>(ctx, endpoint, s, metrics));
  }
  for (auto& s : streams) {
    if (!s->Assigned(10000)) state.SkipWithError("no assignment");
  }
  const auto coordinator_seconds = [&coordinator_threads] {
    double sum = 0;
    for (pid_t t : coordinator_threads) sum += ThreadSeconds(t);
    return sum;
  };
  const double cpu_before = coordinator_seconds();
  for (auto _ : state) {
    state.PauseTiming();
    for (auto& s : streams) s->PrepareBatches(kBatchesPerStream);
    state.ResumeTiming();
    std::vector<std::thread> senders;
    for (auto& s : streams) {
      senders.emplace_back([&s] {
        s->SendPrepared();
        s->AwaitAcks(30000);
      });
    }
    for (auto& t : senders) t.join();
  }
  const double cpu = coordinator_seconds() - cpu_before;
  stop = true;
  loop.join();
  const double episodes =
      static_cast<double>(state.iterations() * kStreams * kBatchesPerStream * kRowsPerBatch);
  state.SetItemsProcessed(static_cast<int64_t>(episodes));
  state.counters["per_core"] = cpu > 0 ? episodes / cpu : 0;
  state.counters["coordinator_cpu_s"] = cpu;
}

void BM_CoordinatorStoresEpisodeStreams(benchmark::State& state) { StoreEpisodeStreams(state, 0); }
BENCHMARK(BM_CoordinatorStoresEpisodeStreams)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same streams as a program's episodes, each with two named metrics.
void BM_CoordinatorStoresProgramEpisodesWithMetrics(benchmark::State& state) {
  StoreEpisodeStreams(state, 2);
}
BENCHMARK(BM_CoordinatorStoresProgramEpisodesWithMetrics)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

long MaxRssKb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// Parse, validate, expand and store a 100,000-job grid in one transaction.
void BM_ExpandAndStore100kJobSweep(benchmark::State& state) {
  const std::string spec =
      "name: big\nalgorithm: qlearning\nrepeats: 100\nparameters:\n"
      "  alpha: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]\n"
      "  gamma: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]\n"
      "  bins: [10, 12, 14, 16, 18, 20, 22, 24, 26, 28]\n";
  const AlgorithmParams algorithms = Algorithms();
  const long rss_before = MaxRssKb();
  for (auto _ : state) {
    test::TempDir dir;
    auto store = Store::Open((dir.path() / "big.db").string());
    auto parsed = ParseSweepSpec(spec, "big.yaml", algorithms);
    auto jobs = ExpandSweep(*parsed, "big.yaml", algorithms, 100000);
    if (!jobs.ok() || jobs->size() != 100000) state.SkipWithError("expansion failed");
    NewSweep sweep{"big", "qlearning", spec, 5000, 0, 0, "", {}, {}};
    auto id = (*store)->CreateSweep(sweep, *jobs);
    if (!id.ok()) state.SkipWithError(id.status().message().c_str());
  }
  state.counters["peak_rss_growth_MB"] = static_cast<double>(MaxRssKb() - rss_before) / 1024.0;
  state.SetItemsProcessed(state.iterations() * 100000);
}
BENCHMARK(BM_ExpandAndStore100kJobSweep)->Unit(benchmark::kMillisecond)->Iterations(1);

// The core a short job's trainer runs on, in the service and in the bare loop alike: the last
// this process may use. The cores of a virtual machine need not be equal (on the 2-core
// machines of docs/performance.md one runs this loop 1.23x slower than the other), and a bare
// loop alone lands on the free one, a trainer beside the coordinator on either.
int TrainerCore() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) != 0) return -1;
  int last = -1;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) last = c;
  }
  return last;
}

// The calling thread on one core while it lives (none: as it was).
class PinnedTo {
 public:
  explicit PinnedTo(int core) {
    if (core < 0 || pthread_getaffinity_np(pthread_self(), sizeof(before_), &before_) != 0) return;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(core, &one);
    pinned_ = pthread_setaffinity_np(pthread_self(), sizeof(one), &one) == 0;
  }
  ~PinnedTo() {
    if (pinned_) pthread_setaffinity_np(pthread_self(), sizeof(before_), &before_);
  }
  PinnedTo(const PinnedTo&) = delete;
  PinnedTo& operator=(const PinnedTo&) = delete;

 private:
  cpu_set_t before_{};
  bool pinned_ = false;
};

// Runs `spec` through a real coordinator and worker (inproc) with `threads` trainer threads,
// once, until `jobs` jobs have finished; returns the seconds from the first job's end to the
// last's (what the jobs cost, without the sweep's submission). With `trainer_core` >= 0 the
// worker pins its trainer there (its --cpus); the coordinator's threads go where the kernel puts
// them.
double RunThroughTheService(const std::string& spec, int64_t jobs, int threads,
                            int trainer_core = -1) {
  double seconds = 0;
  {
    test::TempDir dir;
    auto store = Store::Open((dir.path() / "cpu.db").string());
    TransportContext ctx;
    CoordinatorOptions options;
    options.jobs_ahead = 1;  // as the binary's coordinators
    Coordinator coordinator(ctx, **store, Algorithms(), options);
    static int runs = 0;
    const std::string endpoint = "inproc://bench-" + std::to_string(++runs);
    (void)coordinator.Bind(endpoint);
    std::atomic<bool> stop{false}, worker_stop{false};
    std::thread loop([&] { (void)coordinator.Run(stop); });
    WorkerOptions wo;
    wo.endpoint = endpoint;
    wo.threads = threads;
    wo.heartbeat_interval = 0.05;
    if (trainer_core >= 0) wo.cpu_ids = {trainer_core};
    Worker worker(ctx, wo);
    std::thread wt([&] { (void)worker.Run(worker_stop); });
    wire::Envelope submit;
    submit.mutable_submit()->set_spec_yaml(spec);
    (void)Request(ctx, endpoint, submit, 60000);
    while (worker.jobs_finished() < 1) std::this_thread::sleep_for(std::chrono::microseconds(100));
    const auto first = std::chrono::steady_clock::now();
    // Looked at every millisecond: a watcher waking 10,000 times a second took a few percent
    // of the core the coordinator runs on.
    while (worker.jobs_finished() < jobs) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - first).count();
    worker_stop = true;
    wt.join();
    stop = true;
    loop.join();
  }
  return seconds;
}

// A CPU-bound sweep through the real coordinator and worker (inproc), on 1 or 2 threads.
void BM_CpuBoundSweepOnThreads(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  // alpha 1 never reaches the goal: every episode runs the full step limit.
  const std::string spec =
      "name: cpu\nalgorithm: qlearning\nepisodes: 200\nrepeats: 8\nparameters:\n  alpha: 1.0\n";
  for (auto _ : state) RunThroughTheService(spec, 8, threads);
  state.SetItemsProcessed(state.iterations() * 8);
}
BENCHMARK(BM_CpuBoundSweepOnThreads)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Many short jobs (2 episodes of 25,000 steps, about 1.2 ms each) on one trainer thread: what
// the service costs per job (assignment, start and end written, results streamed and stored,
// the default models: rule, the slot refilled), against the same jobs trained in a bare loop on
// the same core. Timed whole: the database made, the sweep submitted, every job run, the
// coordinator and worker stopped. Arg 0: the trainer unpinned, beside a bare loop unpinned.
constexpr int64_t kShortJobs = 2000;
std::string ShortJobsSpec(int64_t jobs) {
  return "name: short\nalgorithm: qlearning\nepisodes: 2\nrepeats: " + std::to_string(jobs) +
         "\nparameters:\n  alpha: 1.0\n";
}

void BM_ShortJobsThroughTheService(benchmark::State& state) {
  const int core = state.range(0) == 1 ? TrainerCore() : -1;
  const std::string spec = ShortJobsSpec(kShortJobs);
  for (auto _ : state) RunThroughTheService(spec, kShortJobs, 1, core);
  state.SetItemsProcessed(state.iterations() * kShortJobs);
}
BENCHMARK(BM_ShortJobsThroughTheService)
    ->ArgName("pinned")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// 200 of the same short jobs, timed from the first one's end, alone and as the first of a sweep
// of 100,000 jobs (the rest queued behind them): a round of the coordinator should cost what
// runs, not what waits.
constexpr int64_t kFirstJobs = 200;
void BM_ShortJobsFirstOf(benchmark::State& state) {
  const std::string spec = ShortJobsSpec(state.range(0));
  const int core = TrainerCore();
  for (auto _ : state) state.SetIterationTime(RunThroughTheService(spec, kFirstJobs, 1, core));
  state.SetItemsProcessed(state.iterations() * (kFirstJobs - 1));
}
BENCHMARK(BM_ShortJobsFirstOf)
    ->Arg(kFirstJobs)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(3);

void BM_ShortJobsBare(benchmark::State& state) {
  const TrainerInfo* info = *FindTrainer("qlearning");
  const PinnedTo pinned(state.range(0) == 1 ? TrainerCore() : -1);
  for (auto _ : state) {
    for (int64_t seed = 0; seed < kShortJobs; ++seed) {
      auto params =
          ResolveParams("qlearning", info->params, {{"episodes", int64_t{2}}, {"alpha", 1.0}});
      auto trainer = info->create(*params, static_cast<uint64_t>(seed));
      RunTrainer(*trainer, 2, [](const EpisodeResult& r) {
        benchmark::DoNotOptimize(r.total_reward);
        return true;
      });
    }
  }
  state.SetItemsProcessed(state.iterations() * kShortJobs);
}
BENCHMARK(BM_ShortJobsBare)
    ->ArgName("pinned")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// A user's program's episode lines (a line with a named metric, written by awk as fast as it
// can) taken by a worker: through RunProgram (read, parsed, checked, handed on) against the same
// lines only read (ChildProcess::ReadLine): what the protocol costs a line.
constexpr int64_t kProgramLines = 500000;
const std::string kLinesProgram =
    "awk 'BEGIN{for(i=0;i<" + std::to_string(kProgramLines) +
    ";i++) printf \"{\\\"episode\\\": %d, \\\"reward\\\": -1.5, \\\"steps\\\": 10, "
    "\\\"metrics\\\": {\\\"loss\\\": 0.25}}\\n\", i}'";

void BM_ProgramLinesThroughRunProgram(benchmark::State& state) {
  ProgramRunOptions o;
  o.command = kLinesProgram;
  o.working_dir = std::filesystem::temp_directory_path().string();
  o.job.episodes = kProgramLines;
  o.job.params_json = "{}";
  o.max_bytes_per_second = int64_t{1} << 40;
  for (auto _ : state) {
    int64_t n = 0;
    const ProgramRunResult r = RunProgram(
        o,
        [&n](const ProgramEpisode& e) {
          benchmark::DoNotOptimize(e.reward);
          ++n;
          return true;
        },
        [](const ProgramCheckpoint&) { return Status::Ok(); });
    if (!r.status.ok() || n != kProgramLines) state.SkipWithError(r.status.message().c_str());
  }
  state.SetItemsProcessed(state.iterations() * kProgramLines);
}
BENCHMARK(BM_ProgramLinesThroughRunProgram)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ProgramLinesReadOnly(benchmark::State& state) {
  for (auto _ : state) {
    auto child = ChildProcess::Start(kLinesProgram, std::filesystem::temp_directory_path());
    int64_t n = 0;
    while (true) {
      auto line = (*child)->ReadLine(10);
      if (!line.ok() || !line->has_value()) break;
      benchmark::DoNotOptimize((*line)->data());
      ++n;
    }
    if (n != kProgramLines) state.SkipWithError("lines lost");
  }
  state.SetItemsProcessed(state.iterations() * kProgramLines);
}
BENCHMARK(BM_ProgramLinesReadOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same program's lines as one job of a sweep, through a real coordinator and worker (inproc):
// read, checked, batched, sent, checked again, stored with their metrics, acknowledged. Timed
// from the submit to the job's end.
void BM_ProgramJobThroughTheService(benchmark::State& state) {
  const std::string spec = "name: lines\nalgorithm: program\nprogram: lines\nepisodes: " +
                           std::to_string(kProgramLines) + "\n";
  for (auto _ : state) {
    test::TempDir dir;
    auto store = Store::Open((dir.path() / "lines.db").string());
    TransportContext ctx;
    Coordinator coordinator(ctx, **store, Algorithms(), CoordinatorOptions{});
    (void)coordinator.Bind("inproc://bench-lines");
    std::atomic<bool> stop{false}, worker_stop{false};
    std::thread loop([&] { (void)coordinator.Run(stop); });
    WorkerOptions wo;
    wo.endpoint = "inproc://bench-lines";
    wo.heartbeat_interval = 0.05;
    wo.programs = {{"lines", kLinesProgram}};
    wo.work_dir = (dir.path() / "work").string();
    Worker worker(ctx, wo);
    std::thread wt([&] { (void)worker.Run(worker_stop); });
    const auto start = std::chrono::steady_clock::now();
    wire::Envelope submit;
    submit.mutable_submit()->set_spec_yaml(spec);
    (void)Request(ctx, "inproc://bench-lines", submit, 60000);
    // Until the store says the job is done (read through a reader of its own: the coordinator's
    // store is its thread's).
    auto reader = ResultsReader::Open((dir.path() / "lines.db").string());
    while (reader.ok()) {
      auto counts = (*reader)->Counts(1);
      if (counts.ok() && !counts->empty() && counts->front().done == 1) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    worker_stop = true;
    wt.join();
    stop = true;
    loop.join();
    auto counts = (*reader)->Counts(1);
    if (!counts.ok() || counts->front().episodes_stored != kProgramLines) {
      state.SkipWithError("episodes lost");
    }
  }
  state.SetItemsProcessed(state.iterations() * kProgramLines);
}
BENCHMARK(BM_ProgramJobThroughTheService)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(3);

}  // namespace
}  // namespace mcsweep

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  return mcsweep::bench::RunBenchmarksWithRatios(
      argc, argv,
      {
          {"coordinator episodes/s / bare SQLite block insert",
           "BM_CoordinatorStoresEpisodeStreams/real_time", "BM_BareSqliteBlockInsert/real_time"},
          {"coordinator episodes per CPU second of its threads / bare block insert's of its one",
           "BM_CoordinatorStoresEpisodeStreams/real_time", "BM_BareSqliteBlockInsert/real_time",
           "per_core"},
          {"coordinator episodes/s / bare SQLite row-an-episode insert (schema 7's limit)",
           "BM_CoordinatorStoresEpisodeStreams/real_time", "BM_BareSqliteBatchedInsert/real_time"},
          {"CPU-bound sweep: 2 worker threads / 1", "BM_CpuBoundSweepOnThreads/2/real_time",
           "BM_CpuBoundSweepOnThreads/1/real_time"},
          {"short jobs: through the service / bare loop, the trainer on the same core",
           "BM_ShortJobsThroughTheService/pinned:1/real_time",
           "BM_ShortJobsBare/pinned:1/real_time"},
          {"short jobs: through the service / bare loop, both unpinned",
           "BM_ShortJobsThroughTheService/pinned:0/real_time",
           "BM_ShortJobsBare/pinned:0/real_time"},
          {"a program's episode lines: taken by RunProgram / only read",
           "BM_ProgramLinesThroughRunProgram/real_time", "BM_ProgramLinesReadOnly/real_time"},
          {"coordinator: a program's episodes with 2 metrics / a built-in trainer's",
           "BM_CoordinatorStoresProgramEpisodesWithMetrics/real_time",
           "BM_CoordinatorStoresEpisodeStreams/real_time"},
          {"a program's job through the service / its lines only read",
           "BM_ProgramJobThroughTheService/iterations:3/manual_time",
           "BM_ProgramLinesReadOnly/real_time"},
          {"short jobs: with 100,000 queued behind them / alone",
           "BM_ShortJobsFirstOf/100000/iterations:3/manual_time",
           "BM_ShortJobsFirstOf/200/iterations:3/manual_time"},
      });
}
