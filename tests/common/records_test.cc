// Records over the wire: what a coordinator sends is what the client reads back.
#include "common/records.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mcsweep {
namespace {

TEST(RecordsTest, AJobRowKeepsItsLastEvaluationOrItsAbsence) {
  JobResult j;
  j.job_id = 4;
  j.params_json = "{\"alpha\":0.5}";
  j.seed = 9;
  j.status = JobStatus::kStopped;
  j.episodes = 300;
  j.final_moving_average = -150.5;
  j.best_reward = -98;
  j.error = "below the median at 300";
  j.last_eval = -111.25;
  wire::JobRow row;
  ToWire(j, &row);
  const JobResult back = FromWire(row);
  EXPECT_EQ(back.job_id, 4);
  EXPECT_EQ(back.params_json, j.params_json);
  EXPECT_EQ(back.status, JobStatus::kStopped);
  EXPECT_EQ(back.final_moving_average, -150.5);
  EXPECT_EQ(back.error, j.error);
  EXPECT_EQ(back.last_eval, -111.25);

  // Not evaluated: absent on the wire (not 0), NaN again on the other side.
  j.last_eval = NAN;
  wire::JobRow none;
  ToWire(j, &none);
  EXPECT_FALSE(none.has_last_eval());
  EXPECT_TRUE(std::isnan(FromWire(none).last_eval));
}

}  // namespace
}  // namespace mcsweep
