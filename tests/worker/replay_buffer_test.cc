#include "worker/replay_buffer.h"

#include <gtest/gtest.h>

#include <set>

namespace mcsweep {
namespace {

void AddNumbered(ReplayBuffer& r, int i) {
  const float s[2] = {float(i), float(-i)}, s2[2] = {float(i + 1), 0};
  r.Add(s, i % 3, float(i) * 10, s2, i % 2 == 0);
}

TEST(ReplayBufferTest, OverwritesTheOldestOnceFull) {
  ReplayBuffer r(3, 2);
  for (int i = 0; i < 5; ++i) AddNumbered(r, i);
  EXPECT_EQ(r.size(), 3);
  EXPECT_EQ(r.next_slot(), 2);
  // Slots hold transitions 3, 4, 2: 0 and 1 were overwritten in order.
  EXPECT_EQ(r.state(0, 0), 3.0f);
  EXPECT_EQ(r.state(1, 0), 4.0f);
  EXPECT_EQ(r.state(2, 0), 2.0f);
  EXPECT_EQ(r.reward(0), 30.0f);
  EXPECT_EQ(r.action(1), 1);
  AddNumbered(r, 5);
  EXPECT_EQ(r.state(2, 0), 5.0f);
  EXPECT_EQ(r.next_slot(), 0);
}

TEST(ReplayBufferTest, SamplesOnlyStoredSlotsUniformly) {
  ReplayBuffer r(100, 2);
  for (int i = 0; i < 4; ++i) AddNumbered(r, i);
  Rng rng(3);
  ReplayBuffer::Matrix s(2, 64), s2(2, 64);
  int actions[64];
  float rewards[64], dones[64];
  int64_t idx[64];
  int counts[4] = {};
  for (int round = 0; round < 200; ++round) {
    r.Sample(64, rng, &s, &s2, actions, rewards, dones, idx);
    for (int b = 0; b < 64; ++b) {
      ASSERT_GE(idx[b], 0);
      ASSERT_LT(idx[b], 4);
      ++counts[idx[b]];
      // The columns are the stored transition of that slot.
      ASSERT_EQ(s(0, b), float(idx[b]));
      ASSERT_EQ(s2(0, b), float(idx[b] + 1));
      ASSERT_EQ(rewards[b], float(idx[b]) * 10);
      ASSERT_EQ(dones[b], idx[b] % 2 == 0 ? 1.0f : 0.0f);
    }
  }
  for (int c : counts) EXPECT_NEAR(c, 200 * 64 / 4, 300);
}

// A checkpoint round trip keeps every field of every slot and the ring's position; a checkpoint
// whose action is out of range for the buffer loading it is refused, the buffer unchanged.
TEST(ReplayBufferTest, CheckpointRoundTripsAndAnActionOutOfRangeIsRefused) {
  ReplayBuffer wide(8, 2, 5);
  for (int i = 0; i < 11; ++i) {
    const float s[2] = {float(i), float(-i)}, s2[2] = {float(i + 1), 0.5f};
    wide.Add(s, i % 5, float(i) * 10, s2, i % 2 == 0);
  }
  CheckpointWriter w;
  wide.Save(w);
  const std::string blob = w.Finish("replay");

  ReplayBuffer same(8, 2, 5);
  auto r = CheckpointReader::Open(blob, "replay");
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(same.Load(*r));
  EXPECT_EQ(same.size(), 8);
  EXPECT_EQ(same.next_slot(), wide.next_slot());
  for (int64_t i = 0; i < 8; ++i) {
    EXPECT_EQ(same.state(i, 0), wide.state(i, 0));
    EXPECT_EQ(same.state(i, 1), wide.state(i, 1));
    EXPECT_EQ(same.action(i), wide.action(i));
    EXPECT_EQ(same.reward(i), wide.reward(i));
  }

  ReplayBuffer narrow(8, 2, 3);  // the stored actions 3 and 4 do not exist here
  AddNumbered(narrow, 1);
  auto r2 = CheckpointReader::Open(blob, "replay");
  ASSERT_TRUE(r2.ok());
  EXPECT_FALSE(narrow.Load(*r2));
  EXPECT_EQ(narrow.size(), 1);
  EXPECT_EQ(narrow.state(0, 0), 1.0f);
}

}  // namespace
}  // namespace mcsweep
