// CURVE authentication with real processes: keys from `mcsweep keygen`, a coordinator that lets
// in only the listed public keys, and workers and clients with and without them.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <set>

#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::RunMcsweep;
using test::WriteFile;
using CurveTest = test::E2eTest;

TEST_F(CurveTest, OnlyAllowedKeysGetJobsOrAnswers) {
  const auto base = [&](const std::string& n) { return (dir_.path() / n).string(); };
  for (const std::string name : {"coordinator", "worker", "client", "stranger"}) {
    const auto r = RunMcsweep({"keygen", base(name)});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  struct stat st {};
  ASSERT_EQ(stat((base("worker") + ".key").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);  // the secret is private

  const std::string db = base("r.db");
  auto coordinator = StartCoordinator(
      db, {"--curve-secret", base("coordinator") + ".key", "--curve-allow", base("worker") + ".pub",
           "--curve-allow", base("client") + ".pub", "--heartbeat-ms", "200"});
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  const std::vector<std::string> server = {"--curve-server-key", base("coordinator") + ".pub"};
  auto with = [&](std::vector<std::string> args, const std::string& key) {
    args.insert(args.end(), server.begin(), server.end());
    args.push_back("--curve-key");
    args.push_back(base(key) + ".key");
    return args;
  };
  auto good = StartWorker("good", with({"--heartbeat-ms", "200"}, "worker"));
  auto stranger = StartWorker("stranger", with({"--heartbeat-ms", "200"}, "stranger"));
  auto keyless = StartWorker("keyless", {"--heartbeat-ms", "200"});

  const std::string spec = WriteFile(dir_, "grid.yaml", test::kSmallGrid);
  const auto refused = RunMcsweep(
      with({"submit", spec, "--coordinator", endpoint_, "--timeout-ms", "700"}, "stranger"));
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("did not answer"), std::string::npos) << refused.err;
  const auto plain = RunMcsweep({"status", "--coordinator", endpoint_, "--timeout-ms", "500"});
  EXPECT_EQ(plain.exit_code, 1);

  const auto submit = RunMcsweep(with({"submit", spec, "--coordinator", endpoint_}, "client"));
  ASSERT_EQ(submit.exit_code, 0) << submit.err << coordinator->err();
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s)) << coordinator->err();

  auto store = Store::Open(db, true);
  std::set<std::string> workers;
  const std::vector<JobResult> jobs = *(*store)->Results(1);
  for (const JobResult& j : jobs) workers.insert(j.worker);
  EXPECT_EQ(workers, (std::set<std::string>{"good"}));
  EXPECT_NE(coordinator->err().find("refused a peer"), std::string::npos) << coordinator->err();
  test::ExpectJobsEqualTrain(db, 1, 6, 150);
}

TEST(CurveKeysTest, MismatchedKeyOptionsAreBadInput) {
  test::TempDir dir;
  ASSERT_EQ(RunMcsweep({"keygen", (dir.path() / "k").string()}).exit_code, 0);
  const auto half = RunMcsweep({"worker", "--connect", "tcp://127.0.0.1:9", "--curve-key",
                                (dir.path() / "k.key").string()});
  EXPECT_EQ(half.exit_code, 2);
  EXPECT_NE(half.err.find("--curve-server-key and --curve-key go together"), std::string::npos);
  const auto pub_as_secret = RunMcsweep(
      {"coordinator", "--db", (dir.path() / "x.db").string(), "--curve-secret",
       (dir.path() / "k.pub").string()});
  EXPECT_EQ(pub_as_secret.exit_code, 2);
  EXPECT_NE(pub_as_secret.err.find("no secret key"), std::string::npos) << pub_as_secret.err;
}

}  // namespace
}  // namespace mcsweep
