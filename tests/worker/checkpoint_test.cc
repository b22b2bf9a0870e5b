// Checkpoints resume every trainer bit for bit: N episodes in one run equal k episodes, a save,
// a restore into a fresh trainer (another seed even: every stream is in the checkpoint) and N - k
// more, in every column but the wall time. And a checkpoint that is cut, flipped or foreign is
// refused, never half used.
#include "worker/checkpoint.h"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "worker/trainer.h"

namespace mcsweep {
namespace {

struct Case {
  const char* algorithm;
  std::vector<std::pair<std::string, ParamValue>> params;
  int episodes;
  std::vector<int> ks;  // where to save and resume
  // New values of parameters that can change during a run (Trainer::Mutate).
  std::vector<std::pair<std::string, ParamValue>> changes = {};
};

std::unique_ptr<Trainer> Make(const Case& c, uint64_t seed) {
  const TrainerInfo* info = *FindTrainer(c.algorithm);
  auto params = ResolveParams(info->name, info->params, c.params);
  EXPECT_TRUE(params.ok()) << params.status().message();
  return info->create(*params, seed);
}

void ExpectSameEpisode(const EpisodeResult& a, const EpisodeResult& b, const std::string& where) {
  EXPECT_EQ(a.episode, b.episode) << where;
  EXPECT_EQ(std::memcmp(&a.total_reward, &b.total_reward, sizeof(double)), 0) << where;
  EXPECT_EQ(a.steps, b.steps) << where;
  EXPECT_EQ(a.reached_goal, b.reached_goal) << where;
  EXPECT_EQ(std::memcmp(&a.epsilon, &b.epsilon, sizeof(double)), 0) << where;
  EXPECT_EQ(std::memcmp(&a.eval_reward, &b.eval_reward, sizeof(double)), 0) << where;
}

class CheckpointTest : public ::testing::TestWithParam<Case> {};

TEST_P(CheckpointTest, ResumesBitForBitAtEveryK) {
  const Case& c = GetParam();
  std::vector<EpisodeResult> straight;
  auto t = Make(c, 11);
  for (int e = 0; e < c.episodes; ++e) straight.push_back(t->TrainEpisode());
  for (const int k : c.ks) {
    auto first = Make(c, 11);
    for (int e = 0; e < k; ++e) ExpectSameEpisode(first->TrainEpisode(), straight[e], "before");
    const std::string checkpoint = first->SaveCheckpoint();
    first.reset();
    auto resumed = Make(c, 99);  // another seed: the checkpoint holds every stream
    ASSERT_TRUE(resumed->RestoreCheckpoint(checkpoint).ok()) << c.algorithm << " k=" << k;
    for (int e = k; e < c.episodes; ++e) {
      ExpectSameEpisode(
          resumed->TrainEpisode(), straight[e],
          std::string(c.algorithm) + " k=" + std::to_string(k) + " episode " + std::to_string(e));
    }
    // Short runs can score the same whatever the weights: the whole state must match too
    // (networks, moments, replay memory, streams), byte for byte.
    EXPECT_TRUE(resumed->SaveCheckpoint() == t->SaveCheckpoint()) << c.algorithm << " k=" << k;
  }
}

TEST_P(CheckpointTest, ACutFlippedOrForeignCheckpointIsRefused) {
  const Case& c = GetParam();
  auto t = Make(c, 3);
  t->TrainEpisode();
  const std::string good = t->SaveCheckpoint();
  for (const size_t cut : {size_t{0}, size_t{7}, good.size() / 2, good.size() - 1}) {
    EXPECT_FALSE(Make(c, 3)->RestoreCheckpoint(good.substr(0, cut)).ok()) << "cut at " << cut;
  }
  for (const size_t at : {size_t{9}, good.size() / 3, good.size() - 9}) {
    std::string flipped = good;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x10);
    const Status s = Make(c, 3)->RestoreCheckpoint(flipped);
    EXPECT_FALSE(s.ok()) << "flipped at " << at;
  }
  // Another trainer's checkpoint is not this one's.
  const Case other =
      std::string(c.algorithm) == "qlearning"
          ? Case{"a2c", {{"episodes", int64_t{2}}, {"max_steps", int64_t{20}}}, 0, {}}
          : Case{"qlearning", {{"max_steps", int64_t{50}}}, 0, {}};
  auto stranger = Make(other, 1);
  stranger->TrainEpisode();
  const Status foreign = Make(c, 3)->RestoreCheckpoint(stranger->SaveCheckpoint());
  EXPECT_FALSE(foreign.ok());
  EXPECT_NE(foreign.message().find("not a " + std::string(c.algorithm) + " checkpoint"),
            std::string::npos)
      << foreign.message();
  EXPECT_TRUE(Make(c, 3)->RestoreCheckpoint(good).ok());
}

// Population-based training copies a run's checkpoint into a trainer built with other values of
// what can change; a replay of its schedule changes them in the run that saved it. The two must
// be one run.
TEST_P(CheckpointTest, ARunRestoredWithChangedParametersEqualsTheRunChangedInPlace) {
  const Case& c = GetParam();
  ASSERT_FALSE(c.changes.empty());
  const TrainerInfo* info = *FindTrainer(c.algorithm);
  auto before = ResolveParams(info->name, info->params, c.params);
  std::vector<std::pair<std::string, ParamValue>> changed = c.params;
  for (const auto& change : c.changes) changed.push_back(change);
  auto after = ResolveParams(info->name, info->params, changed);
  ASSERT_TRUE(before.ok() && after.ok());
  ASSERT_TRUE(CheckParamChange(info->params, *before, *after).ok());
  const int k = c.ks[1];
  auto kept = info->create(*before, 5);  // never changed: the change must matter
  auto in_place = info->create(*before, 5);
  for (int e = 0; e < k; ++e) {
    kept->TrainEpisode();
    in_place->TrainEpisode();
  }
  const std::string checkpoint = in_place->SaveCheckpoint();
  ASSERT_TRUE(in_place->Mutate(*after).ok());
  auto restored = info->create(*after, 77);
  ASSERT_TRUE(restored->RestoreCheckpoint(checkpoint).ok());
  for (int e = k; e < c.episodes; ++e) {
    const EpisodeResult a = in_place->TrainEpisode();
    ExpectSameEpisode(restored->TrainEpisode(), a,
                      std::string(c.algorithm) + " episode " + std::to_string(e));
    kept->TrainEpisode();
  }
  EXPECT_TRUE(restored->SaveCheckpoint() == in_place->SaveCheckpoint()) << c.algorithm;
  EXPECT_FALSE(kept->SaveCheckpoint() == in_place->SaveCheckpoint()) << c.algorithm;
  // What cannot change is refused before it reaches a trainer.
  std::vector<std::pair<std::string, ParamValue>> longer = c.params;
  longer.emplace_back("max_steps", int64_t{7});
  const Status refused =
      CheckParamChange(info->params, *before, *ResolveParams(info->name, info->params, longer));
  EXPECT_EQ(refused.message(), "max_steps cannot change during a run");
}

INSTANTIATE_TEST_SUITE_P(
    EveryTrainer, CheckpointTest,
    ::testing::Values(Case{"qlearning",
                           {{"max_steps", int64_t{400}}, {"eval_every", int64_t{3}}},
                           12,
                           {1, 5, 11},
                           {{"alpha", 0.9},
                            {"gamma", 0.95},
                            {"epsilon", 0.3},
                            {"epsilon_decay", 0.01},
                            {"epsilon_min", 0.05}}},
                      // Replay warm-up of 300 steps: k = 1 saves inside it (fewer than 300 stored,
                      // no update yet).
                      Case{"dqn",
                           {{"max_steps", int64_t{200}},
                            {"learning_starts", int64_t{300}},
                            {"replay_size", int64_t{500}},
                            {"batch_size", int64_t{16}},
                            {"target_update", int64_t{50}},
                            {"eval_every", int64_t{2}}},
                           6,
                           {1, 3, 5},
                           {{"lr", 0.004},
                            {"gamma", 0.9},
                            {"epsilon", 0.2},
                            {"epsilon_min", 0.05},
                            {"max_grad_norm", 1.0}}},
                      // epsilon on a line over env steps: a change moves the line.
                      Case{"dqn",
                           {{"max_steps", int64_t{200}},
                            {"replay_size", int64_t{500}},
                            {"batch_size", int64_t{16}},
                            {"exploration_steps", int64_t{1500}}},
                           6,
                           {1, 3, 5},
                           {{"epsilon", 0.8}, {"epsilon_min", 0.1}}},
                      Case{"a2c",
                           {{"max_steps", int64_t{150}},
                            {"actor_hidden", std::vector<int64_t>{8}},
                            {"critic_hidden", std::vector<int64_t>{16}},
                            {"eval_every", int64_t{2}}},
                           5,
                           {1, 2, 4},
                           {{"actor_lr", 0.003},
                            {"critic_lr", 0.001},
                            {"gamma", 0.9},
                            {"entropy", 0.1},
                            {"max_std", 2.0}}}),
    [](const ::testing::TestParamInfo<Case>& info) {
      return std::string(info.param.algorithm) + "_" + std::to_string(info.index);
    });

TEST(CheckpointFormatTest, ReadsBackWhatWasWrittenAndNoMore) {
  CheckpointWriter w;
  w.Put<int64_t>(-7);
  w.PutVector(std::vector<float>{1.5f, -2.0f});
  const std::string blob = w.Finish("test");
  auto r = CheckpointReader::Open(blob, "test");
  ASSERT_TRUE(r.ok()) << r.status().message();
  int64_t v = 0;
  std::vector<float> f;
  ASSERT_TRUE(r->Get(&v));
  EXPECT_EQ(v, -7);
  EXPECT_FALSE(r->GetVector(&f, 1)) << "more than asked for";
  auto again = CheckpointReader::Open(blob, "test");
  ASSERT_TRUE(again->Get(&v));
  ASSERT_TRUE(again->GetVector(&f, 2));
  EXPECT_EQ(f, (std::vector<float>{1.5f, -2.0f}));
  EXPECT_TRUE(again->AtEnd());
  EXPECT_FALSE(again->Get(&v)) << "nothing past the end";
  EXPECT_EQ(CheckpointReader::Open(blob, "other").status().message(),
            "checkpoint: not a other checkpoint");
  EXPECT_EQ(CheckpointReader::Open("garbage", "test").status().message(),
            "checkpoint: not a checkpoint (no magic)");
}

}  // namespace
}  // namespace mcsweep
