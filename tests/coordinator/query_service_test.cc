// The query service on its own: requests answered from an in-memory store, with no coordinator.
#include "coordinator/query_service.h"

#include <gtest/gtest.h>

#include <memory>

#include "coordinator/store.h"
#include "tests/coordinator/test_algorithms.h"

namespace mcsweep {
namespace {

class QueryServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = std::move(Store::Open(":memory:")).value();
    auto params = ResolveParams("qlearning", test::TestAlgorithms()["qlearning"], {});
    ASSERT_TRUE(params.ok());
    ASSERT_TRUE(
        store_->CreateSweep({"s", "qlearning", "x", 30, 0, 0, "", {}, {}}, {{*params, 1}}).ok());
    std::vector<EpisodeResult> rows(30);
    for (int i = 0; i < 30; ++i) rows[i].episode = i, rows[i].total_reward = -i, rows[i].steps = i;
    ASSERT_TRUE(store_->Begin().ok());
    ASSERT_TRUE(store_->InsertEpisodes(1, rows).ok());
    ASSERT_TRUE(store_->Commit().ok());
  }
  std::optional<wire::Envelope> Ask(const wire::Envelope& e) {
    return QueryService(*store_).Answer(e);
  }
  std::unique_ptr<Store> store_;
};

TEST_F(QueryServiceTest, ResultsCarryTheJobsAndTheSweepsObjective) {
  wire::Envelope q;
  q.mutable_results_query()->set_sweep_id(1);
  auto reply = Ask(q);
  ASSERT_TRUE(reply && reply->has_results_reply()) << (reply ? reply->DebugString() : "none");
  ASSERT_EQ(reply->results_reply().jobs_size(), 1);
  EXPECT_EQ(reply->results_reply().jobs(0).episodes(), 30);
  EXPECT_EQ(reply->results_reply().objectives_size(), 1);
}

TEST_F(QueryServiceTest, EpisodesComeInPagesThatSayWhereTheNextStarts) {
  wire::Envelope q;
  q.mutable_episodes_query()->set_job_id(1);
  q.mutable_episodes_query()->set_from_episode(5);
  q.mutable_episodes_query()->set_limit(20);
  auto reply = Ask(q);
  ASSERT_TRUE(reply && reply->has_episodes_reply());
  ASSERT_EQ(reply->episodes_reply().episodes_size(), 20);
  EXPECT_EQ(reply->episodes_reply().episodes(0).episode(), 5);
  EXPECT_EQ(reply->episodes_reply().next_episode(), 25);
  q.mutable_episodes_query()->set_from_episode(25);
  reply = Ask(q);
  ASSERT_TRUE(reply && reply->has_episodes_reply());
  EXPECT_EQ(reply->episodes_reply().episodes_size(), 5);
  EXPECT_EQ(reply->episodes_reply().next_episode(), -1);
}

TEST_F(QueryServiceTest, WhatIsNotThereIsNotFoundAndWhatCannotBeIsABadRequest) {
  wire::Envelope results;
  results.mutable_results_query()->set_sweep_id(9);
  auto reply = Ask(results);
  ASSERT_TRUE(reply && reply->has_error());
  EXPECT_EQ(reply->error().code(), wire::Error::NOT_FOUND);

  wire::Envelope lineage;
  lineage.mutable_lineage_query()->set_sweep_id(1);
  lineage.mutable_lineage_query()->set_offset(-1);
  reply = Ask(lineage);
  ASSERT_TRUE(reply && reply->has_error());
  EXPECT_EQ(reply->error().code(), wire::Error::BAD_REQUEST);

  wire::Envelope ranked;
  ranked.mutable_results_query()->set_sweep_id(1);
  ranked.mutable_results_query()->mutable_ranked_by()->set_metric("no such metric!");
  reply = Ask(ranked);
  ASSERT_TRUE(reply && reply->has_error());
  EXPECT_EQ(reply->error().code(), wire::Error::BAD_REQUEST);
}

TEST_F(QueryServiceTest, WhatIsNotAQueryIsLeftToTheCoordinator) {
  wire::Envelope e;
  e.mutable_heartbeat()->set_slots(1);
  EXPECT_FALSE(Ask(e).has_value());
  e.mutable_submit()->set_spec_yaml("name: x");
  EXPECT_FALSE(Ask(e).has_value());
}

}  // namespace
}  // namespace mcsweep
