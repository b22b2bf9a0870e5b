// CURVE authentication with real processes: keys from `mcsweep keygen`, a coordinator that lets
// in only the listed public keys, and workers and clients with and without them.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <set>

#include "client/query/commands.h"
#include "client/service/commands.h"
#include "common/transport.h"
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
  auto coordinator =
      StartCoordinator(db, {"--curve-secret", base("coordinator") + ".key", "--curve-workers",
                            base("worker") + ".pub", "--curve-clients", base("client") + ".pub",
                            "--heartbeat-ms", "200"});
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
  // Said at once, and why, rather than a timeout.
  EXPECT_NE(refused.err.find("refused our CURVE key: is our .pub among its --curve-clients?"),
            std::string::npos)
      << refused.err;
  const auto plain = RunMcsweep({"status", "--coordinator", endpoint_, "--timeout-ms", "500"});
  EXPECT_EQ(plain.exit_code, 1);
  EXPECT_NE(plain.err.find("does the coordinator there want CURVE keys"), std::string::npos)
      << plain.err;

  const auto submit = RunMcsweep(with({"submit", spec, "--coordinator", endpoint_}, "client"));
  ASSERT_EQ(submit.exit_code, 0) << submit.err << coordinator->err();
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s)) << coordinator->err();

  auto store = ResultsReader::Open(db);
  std::set<std::string> workers;
  const std::vector<JobResult> jobs = *(*store)->Results(1);
  for (const JobResult& j : jobs) workers.insert(j.worker);
  EXPECT_EQ(workers, (std::set<std::string>{"good"}));
  EXPECT_NE(coordinator->err().find("refused a peer"), std::string::npos) << coordinator->err();
  test::ExpectJobsEqualTrain(db, 1, 6, 150);
}

// A peer's key says what it may do. A client's key that claims to be a worker (one heartbeat
// offering 4,096 slots) is given no job; a worker's key cannot submit or query; each gets an
// Error and the refusal is counted. The real worker runs the sweep exactly.
TEST_F(CurveTest, EachKeyMaySendOnlyWhatItsRoleSends) {
  const auto base = [&](const std::string& n) { return (dir_.path() / n).string(); };
  for (const std::string name : {"coordinator", "worker", "client"}) {
    ASSERT_EQ(RunMcsweep({"keygen", base(name)}).exit_code, 0);
  }
  const std::string db = base("r.db");
  auto coordinator =
      StartCoordinator(db, {"--curve-secret", base("coordinator") + ".key", "--curve-workers",
                            base("worker") + ".pub", "--curve-clients", base("client") + ".pub"});
  ASSERT_FALSE(endpoint_.empty()) << coordinator->err();
  auto security = [&](const std::string& key) {
    ClientKeyOptions keys{base("coordinator") + ".pub", base(key) + ".key"};
    return *LoadClientSecurity(keys);
  };
  TransportContext ctx;
  DealerSocket posing_worker(ctx, "posing-worker", security("client"));
  ASSERT_TRUE(posing_worker.Connect(endpoint_).ok());
  DealerSocket posing_client(ctx, "posing-client", security("worker"));
  ASSERT_TRUE(posing_client.Connect(endpoint_).ok());
  wire::Envelope hb;
  hb.mutable_heartbeat()->set_slots(4096);
  hb.mutable_heartbeat()->set_worker("posing");
  ASSERT_TRUE(posing_worker.Send(EncodeEnvelope(hb)));
  auto refused = posing_worker.Receive(5000);
  ASSERT_TRUE(refused.has_value());
  wire::Envelope e;
  ASSERT_TRUE(DecodeEnvelope(*refused, &e));
  EXPECT_EQ(e.error().code(), wire::Error::BAD_REQUEST);
  EXPECT_EQ(e.error().message(), "this key may not send that: it is not a worker key");

  wire::Envelope submit;
  submit.mutable_submit()->set_spec_yaml(test::kSmallGrid);
  ASSERT_TRUE(posing_client.Send(EncodeEnvelope(submit)));
  auto no_submit = posing_client.Receive(5000);
  ASSERT_TRUE(no_submit.has_value());
  ASSERT_TRUE(DecodeEnvelope(*no_submit, &e));
  EXPECT_EQ(e.error().message(), "this key may not send that: it is not a client key");

  const std::string spec = WriteFile(dir_, "grid.yaml", test::kSmallGrid);
  std::vector<std::string> client = {"--curve-server-key", base("coordinator") + ".pub",
                                     "--curve-key", base("client") + ".key"};
  std::vector<std::string> args = {"submit", spec, "--coordinator", endpoint_};
  args.insert(args.end(), client.begin(), client.end());
  ASSERT_EQ(RunMcsweep(args).exit_code, 0);
  // The posing worker keeps offering its slots: still nothing for it.
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(posing_worker.Send(EncodeEnvelope(hb)));
    while (auto frame = posing_worker.Receive(100)) {
      ASSERT_TRUE(DecodeEnvelope(*frame, &e));
      EXPECT_FALSE(e.has_assignment());
    }
  }
  auto good = StartWorker("good", {"--curve-server-key", base("coordinator") + ".pub",
                                   "--curve-key", base("worker") + ".key"});
  ASSERT_TRUE(WaitUntilFinished(db, 1, 60s)) << coordinator->err();
  test::ExpectJobsEqualTrain(db, 1, 6, 150);
  EXPECT_NE(coordinator->err().find("dropped a message only a worker may send, from a client key"),
            std::string::npos)
      << coordinator->err();
}

TEST(CurveKeysTest, MismatchedKeyOptionsAreBadInput) {
  test::TempDir dir;
  ASSERT_EQ(RunMcsweep({"keygen", (dir.path() / "k").string()}).exit_code, 0);
  const auto half = RunMcsweep(
      {"worker", "--connect", "tcp://127.0.0.1:9", "--curve-key", (dir.path() / "k.key").string()});
  EXPECT_EQ(half.exit_code, 2);
  EXPECT_NE(half.err.find("--curve-server-key and --curve-key go together"), std::string::npos);
  const auto pub_as_secret = RunMcsweep({"coordinator", "--db", (dir.path() / "x.db").string(),
                                         "--curve-secret", (dir.path() / "k.pub").string()});
  EXPECT_EQ(pub_as_secret.exit_code, 2);
  EXPECT_NE(pub_as_secret.err.find("no secret key"), std::string::npos) << pub_as_secret.err;
  ASSERT_EQ(RunMcsweep({"keygen", (dir.path() / "c").string()}).exit_code, 0);
  const auto old = RunMcsweep({"coordinator", "--db", (dir.path() / "x.db").string(),
                               "--curve-secret", (dir.path() / "c.key").string(), "--curve-allow",
                               (dir.path() / "k.pub").string()});
  EXPECT_EQ(old.exit_code, 2);
  EXPECT_NE(old.err.find("--curve-allow: keys are given by role now"), std::string::npos)
      << old.err;
  const auto both = RunMcsweep({"coordinator", "--db", (dir.path() / "x.db").string(),
                                "--curve-secret", (dir.path() / "c.key").string(),
                                "--curve-workers", (dir.path() / "k.pub").string(),
                                "--curve-clients", (dir.path() / "k.pub").string()});
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("a key has one role"), std::string::npos) << both.err;
}

}  // namespace
}  // namespace mcsweep
