// The dashboard's JSON API on a database of a real sweep, and its server over real HTTP on
// loopback: routes, incremental curves, bad queries, the token, read-only methods.
#include "client/dashboard/dashboard.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>

#include "tests/testutil.h"

namespace mcsweep {
namespace {

using Json = nlohmann::json;
using test::TempDir;

// A name and a parameter value that would be markup if pasted into HTML unescaped.
constexpr const char* kSweep = R"(name: "<script>alert(1)</script>"
algorithm: qlearning
episodes: 40
max_steps: 300
seeds: [1, 2]
parameters:
  alpha: [0.1, 0.5]
  eval_every: 10
  eval_episodes: 2
)";

class DashboardTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    db_ = (dir_->path() / "d.db").string();
    const std::string spec = (dir_->path() / "s.yaml").string();
    std::ofstream(spec) << kSweep;
    const auto run = test::RunMcsweep({"run", spec, "--db", db_, "--threads", "2"});
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  static void TearDownTestSuite() { delete dir_; }

  static Json Get(const std::string& path,
                  const std::vector<std::pair<std::string, std::string>>& query = {},
                  int status = 200) {
    const HttpReply r = HandleDashboardRequest(db_, path, query);
    EXPECT_EQ(r.status, status) << path << ": " << r.body;
    return Json::parse(r.body, nullptr, false);
  }

  static TempDir* dir_;
  static std::string db_;
};
TempDir* DashboardTest::dir_ = nullptr;
std::string DashboardTest::db_;

DashboardOptions Options(const std::string& db, const std::string& listen,
                         const std::string& token) {
  DashboardOptions o;
  o.db = db;
  o.listen = listen;
  o.token = token;
  return o;
}

TEST_F(DashboardTest, ListsSweepsAndJobsWithTheirSweptParameters) {
  const Json sweeps = Get("/api/sweeps");
  ASSERT_EQ(sweeps["sweeps"].size(), 1u);
  const Json& s = sweeps["sweeps"][0];
  EXPECT_EQ(s["name"], "<script>alert(1)</script>");  // data, for the page to show as text
  EXPECT_EQ(s["done"], 4);
  EXPECT_EQ(s["episodes_stored"], 160);

  const Json sweep = Get("/api/sweeps/1");
  EXPECT_EQ(sweep["swept"], Json::array({"alpha"}));
  ASSERT_EQ(sweep["jobs"].size(), 4u);
  const Json& job = sweep["jobs"][0];
  EXPECT_EQ(job["params"]["alpha"], 0.1);
  EXPECT_EQ(job["episodes"], 40);
  EXPECT_TRUE(job["last_eval"].is_number());
  EXPECT_GE(job["last_eval"].get<double>(), -200.0);

  // What the file says, and the search as `results --history` and `--importance` give it.
  EXPECT_EQ(sweep["spec"]["method"], "grid");
  EXPECT_EQ(sweep["spec"]["log_params"], Json::array());
  EXPECT_TRUE(sweep["spec"]["scheduler"].is_null());
  const Json& search = sweep["search"];
  // Every job evaluates: the objective is eval; each job's score is its last evaluation.
  EXPECT_EQ(search["objective"]["metric"], "eval");
  EXPECT_EQ(search["objective"]["column"], "eval");
  EXPECT_FALSE(search["objective"]["minimize"].get<bool>());
  EXPECT_EQ(sweep["jobs"][0]["score"], sweep["jobs"][0]["last_eval"]);
  ASSERT_EQ(search["history"].size(), 2u);
  const double mean =
      (sweep["jobs"][0]["last_eval"].get<double>() + sweep["jobs"][1]["last_eval"].get<double>()) /
      2;
  EXPECT_NEAR(search["history"][0]["score"].get<double>(), mean, 1e-9);
  EXPECT_EQ(search["history"][0]["params"]["alpha"], 0.1);
  ASSERT_EQ(search["importance"].size(), 1u);
  EXPECT_EQ(search["importance"][0]["parameter"], "alpha");
}

// A sweep too large to send whole (3,000 jobs: 30 configurations x 100 seeds, one episode each):
// its reply holds its chart's rows, and its table comes in pages the server sorts and filters.
TEST(DashboardPagedTest, ALargeSweepIsSentByItsChartsRowsAndItsTableInPages) {
  TempDir dir;
  const std::string db = (dir.path() / "large.db").string();
  const std::string spec = (dir.path() / "large.yaml").string();
  std::string alphas;
  for (int k = 1; k <= 30; ++k) alphas += (k > 1 ? ", " : "") + std::to_string(k / 100.0);
  std::ofstream(spec) << "name: large\nalgorithm: qlearning\nepisodes: 1\nmax_steps: 30\n"
                         "repeats: 100\nmodels: none\nparameters:\n  alpha: ["
                      << alphas << "]\n";
  const auto run = test::RunMcsweep({"run", spec, "--db", db, "--threads", "2"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto get = [&db](const std::string& path,
                         const std::vector<std::pair<std::string, std::string>>& query,
                         int status = 200) {
    const HttpReply r = HandleDashboardRequest(db, path, query);
    EXPECT_EQ(r.status, status) << path << ": " << r.body;
    return Json::parse(r.body, nullptr, false);
  };
  const Json sweep = get("/api/sweeps/1", {});
  EXPECT_TRUE(sweep["paged"].get<bool>());
  EXPECT_EQ(sweep["jobs_total"], 3000);
  EXPECT_EQ(sweep["search"]["configurations"], 30);
  ASSERT_EQ(sweep["search"]["best_first"].size(), 20u);
  // The rows sent are the best configurations' first 50 seeds each (1,000 at most).
  ASSERT_EQ(sweep["jobs"].size(), 1000u);
  std::set<int64_t> best;
  for (const Json& id : sweep["search"]["best_first"][0]) best.insert(id.get<int64_t>());
  EXPECT_EQ(best.size(), 100u);
  size_t of_the_best = 0;
  for (const Json& j : sweep["jobs"]) of_the_best += best.count(j["id"].get<int64_t>());
  EXPECT_EQ(of_the_best, 50u);

  // By id: a page read as it is, either way, and the last page short.
  const Json first = get("/api/sweeps/1/jobs", {{"limit", "50"}});
  EXPECT_EQ(first["total"], 3000);
  ASSERT_EQ(first["rows"].size(), 50u);
  EXPECT_EQ(first["rows"][0]["id"], 1);
  EXPECT_EQ(first["rows"][49]["id"], 50);
  const Json last = get("/api/sweeps/1/jobs", {{"offset", "2990"}, {"limit", "50"}});
  ASSERT_EQ(last["rows"].size(), 10u);
  EXPECT_EQ(last["rows"][9]["id"], 3000);
  const Json backwards = get("/api/sweeps/1/jobs", {{"desc", "1"}, {"limit", "3"}});
  ASSERT_EQ(backwards["rows"].size(), 3u);
  EXPECT_EQ(backwards["rows"][0]["id"], 3000);
  EXPECT_EQ(backwards["rows"][2]["id"], 2998);

  // Sorted by a figure: the same order as every row sorted here, ties by id.
  std::vector<std::pair<double, int64_t>> all;
  for (int offset = 0; offset < 3000; offset += 1000) {
    const Json page =
        get("/api/sweeps/1/jobs", {{"offset", std::to_string(offset)}, {"limit", "1000"}});
    for (const Json& j : page["rows"]) {
      all.emplace_back(-j["final_moving_average"].get<double>(), j["id"].get<int64_t>());
    }
  }
  ASSERT_EQ(all.size(), 3000u);
  std::stable_sort(all.begin(), all.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  const Json top =
      get("/api/sweeps/1/jobs",
          {{"sort", "final_moving_average"}, {"desc", "1"}, {"offset", "10"}, {"limit", "20"}});
  ASSERT_EQ(top["rows"].size(), 20u);
  for (size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(top["rows"][i]["id"].get<int64_t>(), all[10 + i].second) << "row " << 10 + i;
  }
  // Filtered by a parameter: its 100 seeds, each with it.
  const Json one = get("/api/sweeps/1/jobs", {{"where", "alpha=0.01"}, {"sort", "seed"}});
  EXPECT_EQ(one["total"], 100);
  ASSERT_EQ(one["rows"].size(), 100u);
  for (const Json& j : one["rows"]) EXPECT_EQ(j["params"]["alpha"], 0.01);
  EXPECT_LT(one["rows"][0]["seed"].get<uint64_t>(), one["rows"][99]["seed"].get<uint64_t>());
  // Bounded: a page of at most 1,000 rows, a filter with its '='.
  get("/api/sweeps/1/jobs", {{"limit", "5000"}}, 400);
  get("/api/sweeps/1/jobs", {{"where", "alpha"}}, 400);
  get("/api/sweeps/1/jobs", {{"page", "2"}}, 400);
}

TEST_F(DashboardTest, CurvesComeInBucketsAndIncrementallyFromAGivenBucket) {
  const Json all = Get("/api/sweeps/1/curves", {{"width", "16"}});
  EXPECT_EQ(all["width"], 16);
  ASSERT_EQ(all["jobs"].size(), 4u);
  const Json& first = all["jobs"][0];
  EXPECT_EQ(first["bucket"], Json::array({0, 1, 2}));  // 40 episodes: 16, 16, 8
  EXPECT_EQ(first["count"], Json::array({16, 16, 8}));
  // The bucket means are those of the stored episodes.
  const Json episodes = Get("/api/jobs/" + first["id"].dump() + "/episodes", {{"limit", "40"}});
  ASSERT_EQ(episodes["episodes"].size(), 40u);
  double sum = 0;
  for (int e = 32; e < 40; ++e) sum += episodes["episodes"][e]["total_reward"].get<double>();
  EXPECT_NEAR(first["reward"][2].get<double>(), sum / 8, 1e-9);
  // Evaluations after episodes 9, 19, ...: every bucket of 16 holds one or two.
  EXPECT_TRUE(first["eval"][0].is_number());

  // What a chart with buckets 0 and 1 of the first job still lacks: bucket 2 of that job only.
  const std::string id = first["id"].dump();
  const Json tail = Get("/api/sweeps/1/curves", {{"width", "16"}, {"jobs", id}, {"from", "2"}});
  ASSERT_EQ(tail["jobs"].size(), 1u);
  EXPECT_EQ(tail["jobs"][0]["bucket"], Json::array({2}));
  EXPECT_EQ(tail["jobs"][0]["reward"][0], first["reward"][2]);

  // Episodes after a given one, in pages.
  const Json page = Get("/api/jobs/" + id + "/episodes", {{"after", "37"}});
  ASSERT_EQ(page["episodes"].size(), 2u);
  EXPECT_EQ(page["episodes"][0]["episode"], 38);
}

TEST_F(DashboardTest, UnknownPathsAre404AndBadQueries400NamingTheParameter) {
  Get("/api/nothing", {}, 404);
  Get("/etc/passwd", {}, 404);
  Get("/api/sweeps/../../etc/passwd", {}, 404);
  Get("/api/sweeps/7", {}, 404);
  Get("/api/sweeps/x", {}, 404);
  Get("/api/jobs/999/episodes", {}, 404);
  const Json no_width = Get("/api/sweeps/1/curves", {}, 400);
  EXPECT_EQ(no_width["error"], "width: required");
  EXPECT_EQ(Get("/api/sweeps/1/curves", {{"width", "0"}}, 400)["error"],
            "width: expected an integer in [1, 1000000000]");
  Get("/api/sweeps/1/curves", {{"width", "1e9"}}, 400);
  Get("/api/sweeps/1/curves", {{"width", "4"}, {"width", "5"}}, 400);
  Get("/api/sweeps/1/curves", {{"width", "4"}, {"jobs", "1,2"}, {"from", "0"}}, 400);
  Get("/api/sweeps/1/curves", {{"width", "4"}, {"jobs", "1;drop"}, {"from", "0"}}, 400);
  Get("/api/sweeps/1/curves", {{"width", "4"}, {"jobs", "99"}, {"from", "0"}}, 404);
  EXPECT_EQ(Get("/api/sweeps", {{"sql", "1"}}, 400)["error"], "unknown query parameter 'sql'");
  Get("/api/jobs/1/episodes", {{"limit", "100001"}}, 400);
  Get("/api/sweeps/1/curves", {{"width", std::string(20000, '1')}}, 400);
  std::string many = "1";
  for (int i = 0; i < 10000; ++i) many += ",1";
  Get("/api/sweeps/1/curves", {{"width", "4"}, {"jobs", many}, {"from", many}}, 400);
}

TEST_F(DashboardTest, ThePageIsServedAndNeedsNothingFromTheNetwork) {
  const HttpReply page = HandleDashboardRequest(db_, "/", {});
  EXPECT_EQ(page.status, 200);
  EXPECT_EQ(page.content_type, "text/html; charset=utf-8");
  // No address off this server (the SVG namespace is a name, not a fetch) ...
  std::string body = page.body;
  for (size_t at; (at = body.find("http://www.w3.org/2000/svg")) != std::string::npos;) {
    body.erase(at, 26);
  }
  EXPECT_EQ(body.find("http://"), std::string::npos);
  EXPECT_EQ(body.find("https://"), std::string::npos);
  // ... and what it loads, it loads from here, embedded in the binary.
  for (const std::string attr : {"src=\"", "href=\""}) {
    for (size_t at = body.find(attr); at != std::string::npos; at = body.find(attr, at + 1)) {
      EXPECT_EQ(body[at + attr.size()], '/') << body.substr(at, 40);
    }
  }
  EXPECT_EQ(HandleDashboardRequest(db_, "/static/uplot.js", {}).status, 200);
  EXPECT_GT(HandleDashboardRequest(db_, "/static/uplot.js", {}).body.size(), 40000u);
  EXPECT_EQ(HandleDashboardRequest(db_, "/static/uplot.css", {}).content_type, "text/css");
  EXPECT_EQ(HandleDashboardRequest(db_, "/static/other.js", {}).status, 404);
  EXPECT_EQ(page.body.find("innerHTML"), std::string::npos);  // text goes in as text
}

// A job's page: its stored agent driving from a seed's start state, with its maps: the same
// episode and maps as `mcsweep play --format json`; refused with the reason where there is none.
// The page's script compares statuses by the names it is served, every one the binary's.
TEST_F(DashboardTest, ThePageIsServedTheStatusNamesFromTheOneTable) {
  const std::string body = HandleDashboardRequest(db_, "/", {}).body;
  EXPECT_EQ(body.find("/*@STATUS@*/"), std::string::npos);
  const size_t at = body.find("const STATUS = {");
  ASSERT_NE(at, std::string::npos);
  const std::string table = body.substr(at, body.find('}', at) - at);
  for (const JobStatus s : kJobStatusesShown) {
    const std::string name(JobStatusName(s));
    EXPECT_NE(table.find(name + ": \"" + name + "\""), std::string::npos) << table;
  }
}

TEST_F(DashboardTest, AJobsPageShowsItsStoredAgentAsPlayDoes) {
  const Json agent = Get("/api/jobs/2/agent", {{"seed", "3"}});
  const auto play = test::RunMcsweep({"play", "2", "--db", db_, "--seed", "3", "--format", "json"});
  ASSERT_EQ(play.exit_code, 0) << play.err;
  const Json played = Json::parse(play.out);
  for (const char* key : {"positions", "velocities", "actions", "rewards", "map", "environment"}) {
    EXPECT_EQ(agent[key], played[key]) << key;
  }
  EXPECT_GT(agent["positions"].size(), 2u);
  EXPECT_EQ(agent["map"]["actions"].size(), 100u * 100u);
  EXPECT_EQ(agent["map"]["values"].size(), 100u * 100u);
  EXPECT_EQ(agent["title"].get<std::string>().rfind("job 2 (qlearning", 0), 0u);
  EXPECT_EQ(Get("/api/jobs/999/agent", {}, 404)["error"], "no job 999");
  EXPECT_EQ(Get("/api/jobs/2/agent", {{"seed", "-1"}}, 400)["error"],
            "seed: expected a non-negative integer");
  Get("/api/jobs/2/agent", {{"speed", "1"}}, 400);
  const HttpReply page = HandleDashboardRequest(db_, "/job", {{"id", "2"}});
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("function mcsweepAgentView"), std::string::npos);
  EXPECT_EQ(page.body.find("/*AGENT_VIEW_JS*/"), std::string::npos);
  EXPECT_EQ(page.body.find("http://"), std::string::npos);
  EXPECT_EQ(page.body.find("innerHTML"), std::string::npos);
}

TEST(DashboardProgramTest, AProgramsMetricsAreColumnsOfItsJobs) {
  TempDir dir;
  const std::string db = (dir.path() / "p.db").string();
  const auto run = test::RunMcsweep(
      {"run", std::string(MCSWEEP_SOURCE_DIR) + "/deploy/examples/shell/noisy_quadratic.yaml",
       "--db", db, "--program",
       std::string("quadratic=sh ") + MCSWEEP_SOURCE_DIR +
           "/deploy/examples/shell/noisy_quadratic.sh"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const HttpReply r = HandleDashboardRequest(db, "/api/sweeps/1", {});
  ASSERT_EQ(r.status, 200) << r.body;
  const Json sweep = Json::parse(r.body);
  EXPECT_EQ(sweep["metrics"], Json::array({"distance", "noise"}));
  for (const Json& job : sweep["jobs"]) {
    // The distance from 3 is the same every episode: its mean is it.
    EXPECT_DOUBLE_EQ(job["final_distance"].get<double>(),
                     std::abs(job["params"]["x"].get<double>() - 3))
        << job.dump();
  }
}

TEST(DashboardServerTest, RefusesAnAddressOffLoopbackWithoutAToken) {
  auto open = DashboardServer::Create(Options("x.db", "0.0.0.0:8080", ""));
  ASSERT_FALSE(open.ok());
  EXPECT_NE(open.status().message().find("--token-file"), std::string::npos);
  EXPECT_FALSE(DashboardServer::Create(Options("x.db", "127.0.0.1:8080", "short")).ok());
  EXPECT_TRUE(DashboardServer::Create(Options("x.db", "0.0.0.0:0", std::string(16, 'k'))).ok());
  for (const char* bad : {"8080", "127.0.0.1", "127.0.0.1:x", "127.0.0.1:70000", ":80", "[::1"}) {
    EXPECT_FALSE(ParseListenAddress(bad).ok()) << bad;
  }
  EXPECT_EQ(*ParseListenAddress("[::1]:9"), std::make_pair(std::string("::1"), 9));
  EXPECT_TRUE(IsLoopbackHost("127.0.0.2"));
  EXPECT_FALSE(IsLoopbackHost("10.0.0.1"));
}

// A server on loopback with a token, over real HTTP.
TEST_F(DashboardTest, OverHttpEveryRequestMustCarryTheToken) {
  const std::string token = "0123456789abcdef-secret";
  auto server = DashboardServer::Create(Options(db_, "127.0.0.1:0", token));
  ASSERT_TRUE(server.ok()) << server.status().message();
  auto port = (*server)->Bind();
  ASSERT_TRUE(port.ok()) << port.status().message();
  std::atomic<bool> stop{false};
  std::thread serving([&] { EXPECT_TRUE((*server)->Serve(stop).ok()); });

  httplib::Client client("127.0.0.1", *port);
  client.set_connection_timeout(5);
  client.set_read_timeout(5);
  auto bare = client.Get("/api/sweeps");
  ASSERT_TRUE(bare);
  EXPECT_EQ(bare->status, 401);
  EXPECT_EQ(bare->body, "{\"error\":\"unauthorized\"}");
  auto wrong = client.Get("/api/sweeps", {{"Authorization", "Bearer 0123456789abcdef-secreT"}});
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 401);
  auto page = client.Get("/?token=" + token);
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  auto sweeps = client.Get("/api/sweeps", {{"Authorization", "Bearer " + token}});
  ASSERT_TRUE(sweeps);
  EXPECT_EQ(sweeps->status, 200);
  EXPECT_EQ(Json::parse(sweeps->body)["sweeps"][0]["done"], 4);
  EXPECT_EQ(sweeps->get_header_value("Cache-Control"), "no-store");
  // Nothing changes anything: other methods are refused, even with the token.
  auto post =
      client.Post("/api/sweeps", {{"Authorization", "Bearer " + token}}, "{}", "application/json");
  ASSERT_TRUE(post);
  EXPECT_GE(post->status, 400);

  stop.store(true);
  serving.join();
}

// A TCP connection to 127.0.0.1:`port` from the loopback address `from`; -1 on failure.
int RawConnect(int port, const char* from = "127.0.0.1") {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  inet_pton(AF_INET, from, &local.sin_addr);
  sockaddr_in remote{};
  remote.sin_family = AF_INET;
  remote.sin_port = htons(static_cast<uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &remote.sin_addr);
  if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof(local)) != 0 ||
      connect(fd, reinterpret_cast<sockaddr*>(&remote), sizeof(remote)) != 0) {
    if (fd >= 0) close(fd);
    return -1;
  }
  return fd;
}

// Everything the server sends on `fd` until it closes it, waiting at most `seconds` in all;
// nullopt when it is still open then.
std::optional<std::string> ReadUntilClosed(int fd, double seconds) {
  std::string got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 50) <= 0) continue;
    char buffer[4096];
    const ssize_t n = recv(fd, buffer, sizeof(buffer), 0);
    if (n <= 0) return got;
    got.append(buffer, static_cast<size_t>(n));
  }
  return std::nullopt;
}

// GET `path` over a raw connection from `from`: the whole reply.
std::string RawGet(int port, const std::string& path, const char* from = "127.0.0.1") {
  const int fd = RawConnect(port, from);
  if (fd < 0) return "no connection";
  const std::string request = "GET " + path + " HTTP/1.1\r\nHost: x\r\n\r\n";
  send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  const auto reply = ReadUntilClosed(fd, 5);
  close(fd);
  return reply.value_or("no reply within 5 s");
}

// A server of `db` on a free loopback port, serving from a thread until destroyed.
class Served {
 public:
  Served(const std::string& db, const HttpLimits& limits) {
    DashboardOptions o = Options(db, "127.0.0.1:0", "");
    o.limits = limits;
    server_ = std::move(DashboardServer::Create(o)).value();
    port_ = *server_->Bind();
    thread_ = std::thread([this] { EXPECT_TRUE(server_->Serve(stop_).ok()); });
  }
  ~Served() {
    stop_ = true;
    thread_.join();
  }
  int port() const { return port_; }

 private:
  std::unique_ptr<DashboardServer> server_;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// 64 connections that send half a request and then nothing: they froze the dashboard (every
// handler thread waited on one of them). Now they hold no thread, and a normal client is
// answered at once.
TEST_F(DashboardTest, SlowClientsHoldNoThreadAndANormalClientIsAnswered) {
  Served served(db_, HttpLimits{});
  std::vector<int> slow;
  for (int i = 0; i < 64; ++i) {
    const int fd = RawConnect(served.port());
    ASSERT_GE(fd, 0);
    const std::string part = "GET /api/sweeps HTTP/1.1\r\nHost: x\r\n";
    send(fd, part.data(), part.size(), MSG_NOSIGNAL);
    slow.push_back(fd);
  }
  httplib::Client client("127.0.0.1", served.port());
  client.set_connection_timeout(3);
  client.set_read_timeout(3);
  double slowest = 0;
  for (int i = 0; i < 10; ++i) {
    const auto start = std::chrono::steady_clock::now();
    auto reply = client.Get("/api/sweeps");
    slowest = std::max(
        slowest, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    ASSERT_TRUE(reply) << "request " << i << " beside 64 slow clients got no reply within 3 s";
    EXPECT_EQ(reply->status, 200);
  }
  std::printf("slowest of 10 requests beside 64 slow clients: %.3f s\n", slowest);
  for (const int fd : slow) close(fd);
}

// How many of `fds` the server closes within `seconds` (each read until it closes or time is up).
int ClosedWithin(const std::vector<int>& fds, double seconds) {
  int closed = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  std::vector<bool> done(fds.size(), false);
  while (std::chrono::steady_clock::now() < deadline) {
    for (size_t i = 0; i < fds.size(); ++i) {
      if (done[i]) continue;
      pollfd p{fds[i], POLLIN, 0};
      char byte;
      if (poll(&p, 1, 0) > 0 && recv(fds[i], &byte, 1, 0) <= 0) {
        done[i] = true;
        ++closed;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return closed;
}

// The caps, counted whatever order the server takes connections in: of 6 from one address with
// room for 4 from each, 2 are closed at once, and another address is still served; of 7 with
// room for 6 in all, 1 is.
TEST_F(DashboardTest, ConnectionsAreCappedPerPeerAndInAll) {
  HttpLimits limits;
  limits.threads = 2;
  limits.max_connections = 100;
  limits.max_per_peer = 4;
  limits.head_seconds = 60;  // nothing expires during the test
  {
    Served served(db_, limits);
    std::vector<int> slow;
    for (int i = 0; i < 6; ++i) slow.push_back(RawConnect(served.port()));
    EXPECT_EQ(ClosedWithin(slow, 2), 2);
    EXPECT_EQ(RawGet(served.port(), "/api/sweeps", "127.0.0.2").rfind("HTTP/1.1 200", 0), 0u);
    for (const int fd : slow) close(fd);
  }
  limits.max_connections = 6;
  limits.max_per_peer = 100;
  {
    Served served(db_, limits);
    std::vector<int> slow;
    for (int i = 0; i < 7; ++i)
      slow.push_back(RawConnect(served.port(), i % 2 ? "127.0.0.3" : "127.0.0.1"));
    EXPECT_EQ(ClosedWithin(slow, 2), 1);
    for (const int fd : slow) close(fd);
  }
}

// A head that does not arrive in time, or is over its size, is closed without a reply, and the
// room it held is free again.
TEST_F(DashboardTest, AHeadMustArriveInTimeAndWithinItsSize) {
  HttpLimits limits;
  limits.max_connections = 1;
  limits.head_seconds = 0.5;
  Served served(db_, limits);
  const int slow = RawConnect(served.port());
  const std::string part = "GET /api/sweeps HTTP/1.1\r\n";
  send(slow, part.data(), part.size(), MSG_NOSIGNAL);
  const auto cut = ReadUntilClosed(slow, 10);
  close(slow);
  ASSERT_TRUE(cut.has_value()) << "still open after 10 s";
  EXPECT_EQ(*cut, "");
  EXPECT_EQ(RawGet(served.port(), "/api/sweeps").rfind("HTTP/1.1 200", 0), 0u);
  const int big = RawConnect(served.port());
  const std::string huge = "GET /" + std::string(limits.max_head_bytes + 10, 'a');
  send(big, huge.data(), huge.size(), MSG_NOSIGNAL);
  const auto oversized = ReadUntilClosed(big, 10);
  close(big);
  ASSERT_TRUE(oversized.has_value());
  EXPECT_EQ(*oversized, "");
  EXPECT_EQ(RawGet(served.port(), "/api/sweeps").rfind("HTTP/1.1 200", 0), 0u);
}

}  // namespace
}  // namespace mcsweep
