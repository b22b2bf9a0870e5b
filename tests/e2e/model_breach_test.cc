// A trained model is believed only as far as its bytes go, with real processes: a model that
// claims a network its bytes do not hold is refused before anything is allocated for it, and a
// model of another trainer than its job's is refused, whether a worker sends it to a coordinator
// or a database holds it (play, evaluate, export-model, the dashboard).
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "client/dashboard/dashboard.h"
#include "common/transport.h"
#include "tests/e2e/e2e_util.h"
#include "worker/checkpoint.h"
#include "worker/model.h"

namespace mcsweep {
namespace {

using namespace std::chrono_literals;
using test::RunMcsweep;
using test::WriteFile;

class ModelBreachTest : public test::E2eTest {
 protected:
  // `mcsweep run` of a one-job sweep of `algorithm` that keeps its model, into `db`.
  void RunOne(const std::string& db, const std::string& algorithm) {
    const std::string body = algorithm == "qlearning"
                                 ? "episodes: 30\nparameters:\n  bins: 12\n"
                                 : "episodes: 2\nmax_steps: 200\nparameters:\n  hidden: [16]\n"
                                   "  batch_size: 16\n";
    const std::string spec =
        WriteFile(dir_, algorithm + ".yaml",
                  "name: " + algorithm + "\nalgorithm: " + algorithm + "\nmodels: all\n" + body);
    const auto run = RunMcsweep({"run", spec, "--db", db});
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  static std::string ModelOf(const std::string& db, int64_t job) {
    auto reader = ResultsReader::Open(db);
    EXPECT_TRUE(reader.ok());
    auto model = (*reader)->Model(job);
    EXPECT_TRUE(model.ok() && model->has_value()) << job;
    return model.ok() && model->has_value() ? (*model)->data : "";
  }
  static void SetModel(const std::string& db, int64_t job, const std::string& bytes) {
    sqlite3* handle = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &handle), SQLITE_OK);
    sqlite3_stmt* s = nullptr;
    ASSERT_EQ(
        sqlite3_prepare_v2(handle, "UPDATE models SET data = ? WHERE job_id = ?", -1, &s, nullptr),
        SQLITE_OK);
    sqlite3_bind_blob(s, 1, bytes.data(), static_cast<int>(bytes.size()), SQLITE_TRANSIENT);
    sqlite3_bind_int64(s, 2, job);
    EXPECT_EQ(sqlite3_step(s), SQLITE_DONE);
    sqlite3_finalize(s);
    EXPECT_EQ(sqlite3_changes(handle), 1);
    sqlite3_close(handle);
  }
};

// A DQN model whose checksum is right, claiming layers [2, 16380, 16380, 3] (1 GiB of weights)
// and holding none of them.
std::string ClaimsAGigabyte() {
  ModelWriter w("dqn");
  w.body().PutVector(std::vector<int>{2, 16380, 16380, 3});
  w.body().Put<uint8_t>(1);  // its activations
  w.body().Put<uint8_t>(0);
  return w.Finish();
}

TEST_F(ModelBreachTest, AStoredModelOfAnotherTrainerOrClaimingWhatItLacksIsRefusedEverywhere) {
  const std::string db = (dir_.path() / "r.db").string();
  RunOne(db, "qlearning");  // job 1
  RunOne(db, "dqn");        // job 2
  SetModel(db, 1, ModelOf(db, 2));
  SetModel(db, 2, ClaimsAGigabyte());
  const std::string npz = (dir_.path() / "out.npz").string();
  const std::vector<std::pair<std::string, std::string>> jobs = {
      {"1", "job 1: its stored model is a dqn agent, but the job is of qlearning"},
      {"2", "job 2: model: not a Q-network of Mountain Car's 2 inputs and 3 actions"},
  };
  for (const auto& [job, reason] : jobs) {
    for (std::vector<std::string> args : std::vector<std::vector<std::string>>{
             {"play", job},
             {"evaluate", job, "--jobs", job, "--seeds", "1-2"},
             {"export-model", job, "--format", "npz", "--out", npz}}) {
      if (args[0] == "evaluate") args[1] = job;  // sweep N holds job N
      args.insert(args.end(), {"--db", db});
      // Within 512 MiB of address space: the claimed gigabyte is never asked for.
      args.insert(args.begin(), {"--as=536870912", MCSWEEP_BINARY});
      const auto r = test::RunCommand("/usr/bin/prlimit", args);
      EXPECT_EQ(r.exit_code, 2) << args[2] << " " << job << "\n" << r.err;
      EXPECT_NE(r.err.find(reason), std::string::npos) << r.err;
    }
    // The dashboard answers with the reason, as JSON.
    const HttpReply reply = HandleDashboardRequest(db, "/api/jobs/" + job + "/agent", {});
    EXPECT_EQ(reply.status, 404) << reply.body;
    const auto body = nlohmann::json::parse(reply.body, nullptr, false);
    ASSERT_TRUE(body.is_object()) << reply.body;
    EXPECT_NE(body.value("error", "").find(reason), std::string::npos) << reply.body;
  }
  EXPECT_FALSE(std::filesystem::exists(npz));
}

// A peer speaking the worker's side of the protocol to a real coordinator process sends, with a
// Q-learning job's end, a DQN agent, then a model claiming a gigabyte: neither is stored, each
// attempt fails as a false claim, and the job runs again.
TEST_F(ModelBreachTest, ACoordinatorStoresNoModelThatIsNotItsJobsTrainers) {
  const std::string dqn_db = (dir_.path() / "dqn.db").string();
  RunOne(dqn_db, "dqn");
  const std::vector<std::string> models = {ModelOf(dqn_db, 1), ClaimsAGigabyte()};
  const std::string db = (dir_.path() / "r.db").string();
  auto coordinator = StartCoordinator(db);
  const std::string spec = WriteFile(dir_, "q.yaml",
                                     "name: q\nalgorithm: qlearning\nepisodes: 2\nmodels: all\n"
                                     "parameters:\n  bins: 12\n");
  ASSERT_EQ(RunMcsweep({"submit", spec, "--coordinator", endpoint_}).exit_code, 0);
  TransportContext ctx;
  DealerSocket peer(ctx, "liar");
  ASSERT_TRUE(peer.Connect(endpoint_).ok());
  uint64_t seq = 0;
  for (size_t attempt = 1; attempt <= models.size(); ++attempt) {
    wire::Envelope hb;
    hb.mutable_heartbeat()->set_slots(1);
    hb.mutable_heartbeat()->set_worker("liar");
    std::optional<wire::JobAssignment> assigned;
    for (int i = 0; i < 100 && !assigned; ++i) {
      ASSERT_TRUE(peer.Send(EncodeEnvelope(hb)));
      while (auto frame = peer.Receive(100)) {
        wire::Envelope e;
        if (DecodeEnvelope(*frame, &e) && e.has_assignment()) assigned = e.assignment();
      }
    }
    ASSERT_TRUE(assigned) << coordinator->err();
    ASSERT_EQ(assigned->attempt(), static_cast<int>(attempt));
    wire::Envelope batch;
    wire::EpisodeBatch* b = batch.mutable_batch();
    b->set_job_id(assigned->job_id());
    b->set_attempt(assigned->attempt());
    b->set_batch_seq(++seq);
    for (int64_t i = 0; i < 2; ++i) {  // at the goal after 200 steps, -1 a step
      wire::Episode* ep = b->add_episodes();
      ep->set_episode(i);
      ep->set_total_reward(-200);
      ep->set_steps(200);
      ep->set_reached_goal(true);
      ep->set_epsilon(0.1);
      ep->set_eval_reward(std::nan(""));
    }
    ASSERT_TRUE(peer.Send(EncodeEnvelope(batch)));
    wire::Envelope end;
    wire::JobFinished* f = end.mutable_finished();
    f->set_job_id(assigned->job_id());
    f->set_attempt(assigned->attempt());
    f->set_ok(true);
    f->set_episodes(2);
    f->set_seq(++seq);
    f->set_model(models[attempt - 1]);
    ASSERT_TRUE(peer.Send(EncodeEnvelope(end)));
  }
  bool refused = false;
  for (int i = 0; i < 100 && !refused; ++i) {
    std::this_thread::sleep_for(50ms);
    const std::string log = coordinator->err();
    refused = log.find("sent a model that is a dqn agent; the job is of qlearning") !=
                  std::string::npos &&
              log.find("sent a model that is not one: model: not a Q-network") != std::string::npos;
  }
  EXPECT_TRUE(refused) << coordinator->err();
  auto reader = ResultsReader::Open(db);
  ASSERT_TRUE(reader.ok());
  EXPECT_FALSE((*reader)->Model(1)->has_value());
  EXPECT_NE((*(*reader)->Results(1))[0].status, JobStatus::kDone);
}

// A Q-table of 1,000 bins a dimension is 24,000,070 bytes as a model, over the 8 MiB a worker
// sends with a job's end: none is kept under models: all, and play says that, not the rule.
TEST_F(ModelBreachTest, AModelTooBigToSendIsNotKeptAndPlaySaysWhy) {
  const std::string db = (dir_.path() / "big.db").string();
  const std::string spec =
      WriteFile(dir_, "big.yaml",
                "name: big\nalgorithm: qlearning\nepisodes: 1\nmax_steps: 200\nmodels: all\n"
                "parameters:\n  bins: 1000\n");
  ASSERT_EQ(RunMcsweep({"run", spec, "--db", db}).exit_code, 0);
  const auto play = RunMcsweep({"play", "1", "--db", db});
  EXPECT_EQ(play.exit_code, 2);
  EXPECT_NE(play.err.find("job 1 has no stored model (its trained agent is 24000070 bytes, over "
                          "the 8388608 a worker sends with a job's end"),
            std::string::npos)
      << play.err;
}

}  // namespace
}  // namespace mcsweep
