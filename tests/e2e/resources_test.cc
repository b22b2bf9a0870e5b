// Jobs that ask for CPUs, GPUs and memory (a sweep's resources:), with a real coordinator and
// real workers on loopback. GPUs are fake device ids (MCSWEEP_GPUS_UNCHECKED=1: no GPU is here):
// a program records the CUDA_VISIBLE_DEVICES, the cores and the job line it got
// (tests/e2e/record_resources.sh). What holds: no two jobs at once share a GPU or a core, each
// got what it asked for, a job that fits no worker waits and status says why, a memory bound
// holds, and the same sweep stores the same episodes on one worker of 2 CPUs or two of 1.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

#include "client/dashboard/dashboard.h"
#include "common/text.h"
#include "tests/e2e/e2e_util.h"
#include "tests/e2e/program_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::WriteFile;
using namespace test::programs;

// What one job recorded: when it ran, and what it was given.
struct Record {
  double start = 0, end = 0;
  std::string gpus, cores, mcsweep_cpus, omp, line;
};

std::map<int64_t, Record> ReadRecords(const std::filesystem::path& dir) {
  std::map<int64_t, Record> out;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("job-", 0) != 0 || entry.path().extension() != ".txt") continue;
    Record r;
    std::ifstream in(entry.path());
    std::string key;
    while (in >> key) {
      std::string rest;
      std::getline(in, rest);
      if (!rest.empty() && rest[0] == ' ') rest.erase(0, 1);
      if (key == "start") r.start = std::stod(rest);
      if (key == "end") r.end = std::stod(rest);
      if (key == "gpus") r.gpus = rest;
      if (key == "cores") r.cores = rest;
      if (key == "mcsweep_cpus") r.mcsweep_cpus = rest;
      if (key == "omp") r.omp = rest;
      if (key == "line") r.line = rest;
    }
    out[std::stoll(name.substr(4))] = r;
  }
  return out;
}

std::vector<std::string> Ids(const std::string& list) { return Split(list, ','); }

bool Overlap(const Record& a, const Record& b) { return a.start < b.end && b.start < a.end; }

class ResourcesTest : public test::E2eTest {
 protected:
  void SetUp() override { setenv("MCSWEEP_GPUS_UNCHECKED", "1", 1); }
  void TearDown() override { unsetenv("MCSWEEP_GPUS_UNCHECKED"); }

  std::string Recorder(const std::filesystem::path& logs) {
    std::filesystem::create_directories(logs);
    return std::string("rec=sh ") + MCSWEEP_SOURCE_DIR + "/tests/e2e/record_resources.sh " +
           logs.string();
  }
  // A worker that offers what `extra` says (no --threads: its CPUs are its --cpu-set's).
  std::unique_ptr<test::Process> StartOffering(const std::string& name,
                                               std::vector<std::string> extra) {
    std::vector<std::string> args = {"worker", "--connect", endpoint_, "--name", name};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<test::Process>(MCSWEEP_BINARY, args, dir_.path() / (name + ".out"),
                                           dir_.path() / (name + ".err"));
  }
  int64_t Submit(const std::string& name, const std::string& text) {
    const auto submitted =
        test::RunMcsweep({"submit", WriteFile(dir_, name, text), "--coordinator", endpoint_});
    EXPECT_EQ(submitted.exit_code, 0) << submitted.err;
    return std::stoll(submitted.out);
  }
};

TEST_F(ResourcesTest, NoTwoJobsShareAGpuOrACoreAndEachGetsWhatItAsked) {
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db);
  const std::filesystem::path logs = dir_.path() / "logs";
  auto worker =
      // Heartbeats every 100 ms: a running job is listed (and status sees where it runs) well
      // within its 1.2 s, however slow the machine is to start each status command.
      StartOffering("w", {"--cpu-set", "0,1", "--gpus", "0,1,2", "--heartbeat-ms", "100",
                          "--program", Recorder(logs)});
  // Six jobs of one CPU and one GPU: two at a time (two cores), each on its own core and GPU.
  const int64_t one = Submit("one.yaml",
                             "name: one\nalgorithm: program\nprogram: rec\nepisodes: 12\n"
                             "timeout: 30\nresources: {cpus: 1, gpus: 1}\n"
                             "parameters:\n  x: [1, 2, 3, 4, 5, 6]\n");
  // While they run, status says where each runs: its worker, its core and its GPU.
  std::string running;
  for (int i = 0; i < 200 && running.find("  running: job ") == std::string::npos; ++i) {
    running = test::RunMcsweep({"status", "--coordinator", endpoint_}).out;
    if (running.find("  running: job ") == std::string::npos) std::this_thread::sleep_for(20ms);
  }
  const size_t at = running.find("  running: job ");
  ASSERT_NE(at, std::string::npos) << running;
  const std::string line = running.substr(at, running.find('\n', at) - at);
  EXPECT_NE(line.find(fmt::format("(sweep {}) on w: core ", one)), std::string::npos) << line;
  EXPECT_NE(line.find(", GPU "), std::string::npos) << line;
  ASSERT_TRUE(WaitUntilFinished(db, one, 120s)) << coordinator->err() << worker->err();
  std::map<int64_t, Record> records = ReadRecords(logs);
  ASSERT_EQ(records.size(), 6u);
  for (const auto& [id, r] : records) {
    ASSERT_EQ(Ids(r.gpus).size(), 1u) << id << ": " << r.gpus;
    EXPECT_TRUE(r.gpus == "0" || r.gpus == "1" || r.gpus == "2") << r.gpus;
    EXPECT_TRUE(r.cores == "0" || r.cores == "1") << id << ": pinned to " << r.cores;
    EXPECT_EQ(r.mcsweep_cpus, "1");
    EXPECT_EQ(r.omp, "1");
    EXPECT_NE(r.line.find("\"resources\":{\"cpu_ids\":[" + r.cores + "],\"cpus\":1,\"gpus\":[" +
                          r.gpus + "],\"memory_mib\":null}"),
              std::string::npos)
        << r.line;
    EXPECT_NE(r.line.find("\"version\":2"), std::string::npos) << r.line;
  }
  int overlapping = 0;
  for (const auto& [a, ra] : records) {
    for (const auto& [b, rb] : records) {
      if (a >= b || !Overlap(ra, rb)) continue;
      ++overlapping;
      EXPECT_NE(ra.gpus, rb.gpus) << "jobs " << a << " and " << b << " shared a GPU";
      EXPECT_NE(ra.cores, rb.cores) << "jobs " << a << " and " << b << " shared a core";
    }
  }
  EXPECT_GT(overlapping, 0) << "no two jobs ran at once: the test proves nothing";
  // Where each ran is kept with it: results and the dashboard's jobs say its worker and devices.
  const auto csv =
      test::RunMcsweep({"results", std::to_string(one), "--db", db, "--format", "csv"});
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  const std::vector<std::string> rows = test::Lines(csv.out);
  ASSERT_EQ(rows.size(), 7u) << csv.out;
  EXPECT_NE(rows[0].find(",worker,devices"), std::string::npos) << rows[0];
  for (size_t i = 1; i < rows.size(); ++i) {
    const int64_t id = std::stoll(rows[i].substr(0, rows[i].find(',')));
    const Record& r = records.at(id);
    EXPECT_NE(rows[i].find(",w,\"core " + r.cores + ", GPU " + r.gpus + "\""), std::string::npos)
        << rows[i];
  }
  const HttpReply page = HandleDashboardRequest(db, "/api/sweeps/" + std::to_string(one), {});
  ASSERT_EQ(page.status, 200) << page.body;
  EXPECT_EQ(test::Count(page.body, "\"devices\":\"core "), 6u) << page.body.substr(0, 400);

  // Two CPUs and two GPUs each: one at a time, on both cores.
  std::filesystem::remove_all(logs);
  std::filesystem::create_directories(logs);
  const int64_t two = Submit("two.yaml",
                             "name: two\nalgorithm: program\nprogram: rec\nepisodes: 4\n"
                             "timeout: 30\nresources: {cpus: 2, gpus: 2}\n"
                             "parameters:\n  x: [1, 2, 3]\n");
  ASSERT_TRUE(WaitUntilFinished(db, two, 120s)) << coordinator->err() << worker->err();
  records = ReadRecords(logs);
  ASSERT_EQ(records.size(), 3u);
  for (const auto& [id, r] : records) {
    EXPECT_EQ(Ids(r.gpus).size(), 2u) << r.gpus;
    EXPECT_EQ(r.cores, "0-1") << r.cores;
    EXPECT_EQ(r.omp, "2");
    for (const auto& [other, ro] : records) {
      EXPECT_TRUE(other == id || !Overlap(r, ro)) << id << " and " << other << " ran at once";
    }
  }

  // Four GPUs on a worker of three: it waits, and status says what it lacks.
  const int64_t four = Submit("four.yaml",
                              "name: four\nalgorithm: program\nprogram: rec\nepisodes: 2\n"
                              "resources: {gpus: 4}\nparameters:\n  x: 1\n");
  std::string status;
  for (int i = 0; i < 100 && status.find("ask up to") == std::string::npos &&
                  status.find("asks up to") == std::string::npos;
       ++i) {
    std::this_thread::sleep_for(100ms);
    status = test::RunMcsweep({"status", std::to_string(four), "--coordinator", endpoint_}).out;
  }
  EXPECT_NE(status.find(fmt::format("sweep {}: 1 queued job asks up to 1 CPU, 4 GPUs; the most a "
                                    "live worker offers: 2 CPUs, 3 GPUs, no memory bound",
                                    four)),
            std::string::npos)
      << status;
  EXPECT_EQ(RunSql(db, fmt::format("SELECT status FROM jobs WHERE sweep_id = {}", four)), "queued");
}

TEST_F(ResourcesTest, AProgramPastItsMemoryFailsSayingSoAndTheWorkerGoesOn) {
  const std::string db = (dir_.path() / "m.db").string();
  auto coordinator = StartCoordinator(db, {"--max-attempts", "1"});
  const std::string hog =
      "hog=/usr/bin/python3 -c \"import sys; sys.stdin.readline(); b = bytearray(600 << 20); "
      "print('{\\\"episode\\\": 0, \\\"reward\\\": 1, \\\"steps\\\": 1}')\"";
  auto worker = StartWorker("w", {"--program", hog, "--memory-mib", "2000"});
  const int64_t sweep = Submit("hog.yaml",
                               "name: hog\nalgorithm: program\nprogram: hog\nepisodes: 1\n"
                               "resources: {memory_mib: 100}\n"
                               "parameters:\n  x: 1\n");
  ASSERT_TRUE(WaitUntilFinished(db, sweep, 60s)) << coordinator->err() << worker->err();
  const std::string error = RunSql(db, "SELECT error FROM jobs WHERE id = 1");
  EXPECT_NE(error.find("MemoryError"), std::string::npos) << error;
  EXPECT_NE(error.find("(it was held to 100 MiB of address space: its resources.memory_mib)"),
            std::string::npos)
      << error;
}

TEST_F(ResourcesTest, TheSameSweepStoresTheSameOnOneWorkerOfTwoCpusOrTwoOfOne) {
  const std::string src = MCSWEEP_SOURCE_DIR;
  const std::string quadratic = "quadratic=sh " + src + "/deploy/examples/shell/noisy_quadratic.sh";
  const std::string text =
      "name: q\nalgorithm: program\nprogram: quadratic\nepisodes: 20\nseeds: [1, 2]\n"
      "resources: {cpus: 1}\nparameters:\n  x: [0, 1.5, 3]\n";
  std::string digests[2];
  for (int run = 0; run < 2; ++run) {
    const std::string db = (dir_.path() / fmt::format("d{}.db", run)).string();
    auto coordinator = StartCoordinator(db);
    std::vector<std::unique_ptr<test::Process>> workers;
    if (run == 0) {
      workers.push_back(StartOffering("both", {"--cpu-set", "0,1", "--program", quadratic}));
    } else {
      workers.push_back(StartOffering("first", {"--cpu-set", "0", "--program", quadratic}));
      workers.push_back(StartOffering("second", {"--cpu-set", "1", "--program", quadratic}));
    }
    const auto submitted =
        test::RunMcsweep({"submit", WriteFile(dir_, fmt::format("q{}.yaml", run), text),
                          "--coordinator", endpoint_});
    ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
    ASSERT_TRUE(WaitUntilFinished(db, 1, 120s)) << coordinator->err();
    digests[run] = Digest(ReadSweep(db, 1));
  }
  EXPECT_EQ(digests[0], digests[1]);
  EXPECT_NE(digests[0].find("job 6"), std::string::npos) << digests[0];
}

}  // namespace
}  // namespace mcsweep
