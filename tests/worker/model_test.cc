// A trained agent's model: what it loads acts as the trainer's greedy policy did, at every state
// of a grid, bit for bit; it holds none of what only learning needs; anything but a whole model
// of this version is refused, saying why.
#include "worker/model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "worker/a2c.h"
#include "worker/dqn.h"
#include "worker/qlearning.h"

namespace mcsweep {
namespace {

// A grid of states over Mountain Car's whole box, the corners included.
std::vector<CarState> Grid(int n) {
  std::vector<CarState> out;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      CarState s;
      s.position =
          MountainCarBounds::kMinPosition +
          (MountainCarBounds::kMaxPosition - MountainCarBounds::kMinPosition) * i / (n - 1);
      s.velocity = -MountainCarBounds::kMaxSpeed + 2 * MountainCarBounds::kMaxSpeed * j / (n - 1);
      out.push_back(s);
    }
  }
  return out;
}

std::unique_ptr<AgentModel> Load(const std::string& bytes) {
  auto model = LoadModel(bytes);
  EXPECT_TRUE(model.ok()) << model.status().message();
  return model.ok() ? std::move(model).value() : nullptr;
}

TEST(ModelTest, AQTableActsAndValuesAsItsTrainer) {
  QLearningConfig c;
  c.bins = 12;
  c.max_steps = 2000;
  QLearning q(c, 7);
  for (int e = 0; e < 30; ++e) q.TrainEpisode();
  const std::string bytes = q.SaveModel();
  auto model = Load(bytes);
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->algorithm(), "qlearning");
  EXPECT_EQ(model->environment(), MountainCar::kName);
  int nonzero = 0;
  for (const CarState& s : Grid(50)) {
    const int state = q.StateIndex(s);
    const int greedy = q.GreedyAction(state);
    EXPECT_EQ(model->Act(s), greedy);
    EXPECT_EQ(model->Value(s), q.q(state, greedy));
    nonzero += q.q(state, greedy) != 0;
  }
  EXPECT_GT(nonzero, 100) << "a table that learnt something";
  // The table and its bins: 12 x 12 x 3 doubles and a header.
  EXPECT_LT(bytes.size(), 12u * 12 * 3 * 8 + 100);
  std::printf("model sizes: qlearning (12 bins) %zu B, its checkpoint %zu B\n", bytes.size(),
              q.SaveCheckpoint().size());
}

TEST(ModelTest, AQNetworkActsAndValuesAsItsTrainerWithoutItsReplayMemory) {
  for (const bool scaled : {false, true}) {
    DqnConfig c;
    c.hidden = {16, 16};
    c.scale_inputs = scaled;
    c.max_steps = 300;
    Dqn dqn(c, 3);
    for (int e = 0; e < 4; ++e) dqn.TrainEpisode();
    const std::string bytes = dqn.SaveModel();
    auto model = Load(bytes);
    ASSERT_NE(model, nullptr);
    EXPECT_EQ(model->algorithm(), "dqn");
    Mlp<float>::Matrix in(2, 1);
    for (const CarState& s : Grid(40)) {
      EXPECT_EQ(model->Act(s), dqn.GreedyAction(s)) << s.position << " " << s.velocity;
      in(0, 0) = static_cast<float>(scaled ? ScaledPosition(s.position) : s.position);
      in(1, 0) = static_cast<float>(scaled ? ScaledVelocity(s.velocity) : s.velocity);
      EXPECT_EQ(model->Value(s), dqn.network().Forward(in).col(0).maxCoeff());
    }
    const std::string checkpoint = dqn.SaveCheckpoint();
    EXPECT_LT(bytes.size() * 10, checkpoint.size()) << "no replay memory, no optimiser";
    if (scaled) {
      std::printf("model sizes: dqn ([16, 16]) %zu B, its checkpoint %zu B\n", bytes.size(),
                  checkpoint.size());
    }
  }
}

TEST(ModelTest, AnActorCriticActsAsItsMeanActionAndValuesAsItsCritic) {
  for (const int how : {0, 1, 2}) {  // raw, clipped, squashed actions
    A2cConfig c;
    c.actor_hidden = {8};
    c.critic_hidden = {8};
    c.clip_actions = how == 1;
    c.tanh_actions = how == 2;
    c.scale_inputs = how != 0;
    c.max_steps = 200;
    A2c a2c(c, 5);
    for (int e = 0; e < 2; ++e) a2c.TrainEpisode();
    const std::string bytes = a2c.SaveModel();
    auto model = Load(bytes);
    ASSERT_NE(model, nullptr);
    EXPECT_EQ(model->environment(), MountainCarContinuous::kName);
    Mlp<float>::Matrix in(2, 1);
    for (const CarState& s : Grid(30)) {
      EXPECT_EQ(model->Act(s), a2c.MeanAction(s));
      in(0, 0) = static_cast<float>(c.scale_inputs ? ScaledPosition(s.position) : s.position);
      in(1, 0) = static_cast<float>(c.scale_inputs ? ScaledVelocity(s.velocity) : s.velocity);
      EXPECT_EQ(model->Value(s), a2c.critic().Forward(in)(0, 0));
    }
    if (how == 2) {
      EXPECT_LE(std::abs(model->Act(Grid(2)[0])), 1.0);  // squashed into the force range
      std::printf("model sizes: a2c ([8], [8]) %zu B, its checkpoint %zu B\n", bytes.size(),
                  a2c.SaveCheckpoint().size());
    }
  }
}

// eval_keep_best: a run keeps the agent of its first best evaluation, whose model is the one the
// same run without it had then; the episodes are the same either way; a checkpoint carries the
// best agent, so a run resumed from one keeps what the run straight through keeps; without an
// evaluation the last agent is kept.
template <typename Make>
void KeepsItsBestEvaluatedAgent(Make make, int episodes, int resume_at) {
  auto kept = make(true, 2), plain = make(false, 2);
  std::vector<std::string> snapshots;
  std::vector<double> evals;
  for (int e = 0; e < episodes; ++e) {
    const EpisodeResult a = kept->TrainEpisode(), b = plain->TrainEpisode();
    ASSERT_EQ(a.total_reward, b.total_reward) << e;
    ASSERT_EQ(a.steps, b.steps) << e;
    ASSERT_EQ(std::isnan(a.eval_reward), std::isnan(b.eval_reward)) << e;
    if (!std::isnan(b.eval_reward)) {
      EXPECT_EQ(a.eval_reward, b.eval_reward) << e;
      evals.push_back(b.eval_reward);
      snapshots.push_back(plain->SaveModel());
    }
  }
  ASSERT_EQ(evals.size(), static_cast<size_t>(episodes / 2));
  const size_t best =
      static_cast<size_t>(std::max_element(evals.begin(), evals.end()) - evals.begin());
  EXPECT_EQ(kept->SaveModel(), snapshots[best]) << "evaluation " << best;
  EXPECT_NE(best, evals.size() - 1)
      << "choose a run whose last evaluation is not its best: " << testing::PrintToString(evals);
  EXPECT_TRUE(kept->SaveModel() != plain->SaveModel());
  ASSERT_NE(Load(kept->SaveModel()), nullptr);

  auto first = make(true, 2);
  for (int e = 0; e < resume_at; ++e) first->TrainEpisode();
  auto resumed = make(true, 2);
  ASSERT_TRUE(resumed->RestoreCheckpoint(first->SaveCheckpoint()).ok());
  for (int e = resume_at; e < episodes; ++e) resumed->TrainEpisode();
  EXPECT_EQ(resumed->SaveModel(), kept->SaveModel());
  EXPECT_EQ(resumed->SaveCheckpoint(), kept->SaveCheckpoint());
  // A checkpoint of the run without it restores into one with it, with no best agent yet.
  auto switched = make(true, 2);
  ASSERT_TRUE(switched->RestoreCheckpoint(plain->SaveCheckpoint()).ok());
  EXPECT_EQ(switched->SaveModel(), plain->SaveModel());

  auto never = make(true, 0), last = make(false, 0);
  for (int e = 0; e < 3; ++e) {
    never->TrainEpisode();
    last->TrainEpisode();
  }
  EXPECT_EQ(never->SaveModel(), last->SaveModel());
}

TEST(ModelTest, EvalKeepBestKeepsTheAgentOfItsBestEvaluationThroughACheckpoint) {
  {
    SCOPED_TRACE("qlearning");
    KeepsItsBestEvaluatedAgent(
        [](bool keep, int every) {
          QLearningConfig c;
          c.bins = 12;
          c.max_steps = 3000;
          c.eval.every = every;
          c.eval.episodes = 5;
          c.eval.keep_best = keep;
          return std::make_unique<QLearning>(c, 11);
        },
        40, 17);
  }
  {
    SCOPED_TRACE("dqn");
    KeepsItsBestEvaluatedAgent(
        [](bool keep, int every) {
          DqnConfig c;
          c.hidden = {16, 16};
          c.scale_inputs = true;
          c.max_steps = 400;
          c.eval.every = every;
          c.eval.episodes = 3;
          c.eval.keep_best = keep;
          return std::make_unique<Dqn>(c, 3);
        },
        12, 5);
  }
  {
    SCOPED_TRACE("a2c");
    KeepsItsBestEvaluatedAgent(
        [](bool keep, int every) {
          A2cConfig c;
          c.actor_hidden = {8};
          c.critic_hidden = {8};
          c.tanh_actions = true;
          c.scale_inputs = true;
          c.max_steps = 300;
          c.eval.every = every;
          c.eval.episodes = 3;
          c.eval.keep_best = keep;
          return std::make_unique<A2c>(c, 2);
        },
        12, 5);
  }
}

TEST(ModelTest, AnythingButAWholeModelOfThisVersionIsRefusedSayingWhy) {
  QLearningConfig c;
  c.bins = 4;
  QLearning q(c, 1);
  const std::string good = q.SaveModel();
  ASSERT_TRUE(LoadModel(good).ok());
  auto message = [](std::string_view bytes) { return LoadModel(bytes).status().message(); };

  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 1;
  EXPECT_NE(message(flipped).find("checksum mismatch"), std::string::npos) << message(flipped);
  EXPECT_NE(message(good.substr(0, good.size() - 3)).find("model: "), std::string::npos);
  EXPECT_NE(message(q.SaveCheckpoint()).find("not a model checkpoint"), std::string::npos)
      << message(q.SaveCheckpoint());
  EXPECT_NE(message("").find("model: "), std::string::npos);

  CheckpointWriter newer;  // a later format
  newer.Put<uint32_t>(kModelVersion + 1);
  EXPECT_EQ(message(newer.Finish("model")),
            "model: format version 2; this mcsweep reads version 1");
  ModelWriter other("ppo");
  EXPECT_EQ(message(other.Finish()), "model: of an unknown algorithm 'ppo'");
  ModelWriter short_table("qlearning");
  short_table.body().Put<int32_t>(4);
  short_table.body().PutVector(std::vector<double>(4 * 4 * 3 - 1, 0.0));
  EXPECT_NE(message(short_table.Finish()).find("not a Q-table"), std::string::npos);
  ModelWriter huge_net("dqn");  // a shape over the bound, refused before anything is allocated
  huge_net.body().PutVector(std::vector<int>{2, 65536, 65536, 3});
  huge_net.body().Put<uint8_t>(1);
  huge_net.body().Put<uint8_t>(0);
  EXPECT_NE(message(huge_net.Finish()).find("not a Q-network"), std::string::npos);
  // Under the bound but not in the bytes: [2, 16380, 16380, 3] is 1 GiB of weights, and the
  // payload holds none; a real network one float short is refused the same way.
  ModelWriter empty_net("dqn");
  empty_net.body().PutVector(std::vector<int>{2, 16380, 16380, 3});
  empty_net.body().Put<uint8_t>(1);
  empty_net.body().Put<uint8_t>(0);
  EXPECT_LT(empty_net.Finish().size(), 100u);
  EXPECT_NE(message(empty_net.Finish()).find("not a Q-network"), std::string::npos);
  ModelWriter short_net("dqn");
  short_net.body().PutVector(std::vector<int>{2, 4, 3});
  short_net.body().Put<uint8_t>(1);
  short_net.body().Put<uint8_t>(0);
  short_net.body().PutVector(std::vector<float>((2 + 1) * 4 + (4 + 1) * 3 - 1, 0.0f));
  short_net.body().Put<uint8_t>(0);
  EXPECT_NE(message(short_net.Finish()).find("not a Q-network"), std::string::npos);
  ModelWriter trailing("qlearning");
  trailing.body().Put<int32_t>(4);
  trailing.body().PutVector(std::vector<double>(4 * 4 * 3, 0.0));
  trailing.body().Put<uint8_t>(9);
  EXPECT_FALSE(LoadModel(trailing.Finish()).ok());
}

}  // namespace
}  // namespace mcsweep
