// Records over the wire: what a coordinator sends is what the client reads back.
#include "common/records.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/wire_records.h"

namespace mcsweep {
namespace {

TEST(RecordsTest, SharedTextReadsAsItsStringAndItsCopiesShareIt) {
  const SharedText empty;
  EXPECT_TRUE(empty.empty());
  EXPECT_EQ(empty, "");
  SharedText a = std::string("{\"alpha\":0.5}");
  const SharedText b = a;
  const SharedText c = std::string("{\"alpha\":0.5}");
  EXPECT_TRUE(b.SameCopy(a));
  EXPECT_FALSE(c.SameCopy(a));
  EXPECT_EQ(c, a);  // equal text, two copies
  EXPECT_EQ(a.size(), 13u);
  EXPECT_NE(a.find("alpha"), std::string::npos);
  const std::string& as_string = a;
  EXPECT_EQ(as_string, "{\"alpha\":0.5}");
  EXPECT_EQ(fmt::format("[{}]", a), "[{\"alpha\":0.5}]");
  a = std::string("{}");  // a new text of its own; b keeps the old
  EXPECT_EQ(a, "{}");
  EXPECT_EQ(b, "{\"alpha\":0.5}");
  EXPECT_TRUE(b < a);  // by their text: "{\"" before "{}"
}

// Results read in a row (from the database or a coordinator) share a configuration's parameters
// with the seed before, and only when the text is the same.
TEST(RecordsTest, ParamsAfterSharesThePreviousResultsCopyOnlyWhenEqual) {
  std::vector<JobResult> rows;
  EXPECT_EQ(ParamsAfter(rows, "{\"alpha\":0.1}"), "{\"alpha\":0.1}");
  JobResult first;
  first.params_json = ParamsAfter(rows, "{\"alpha\":0.1}");
  rows.push_back(first);
  const SharedText same = ParamsAfter(rows, "{\"alpha\":0.1}");
  EXPECT_TRUE(same.SameCopy(rows[0].params_json));
  const SharedText other = ParamsAfter(rows, "{\"alpha\":0.2}");
  EXPECT_FALSE(other.SameCopy(rows[0].params_json));
  EXPECT_EQ(other, "{\"alpha\":0.2}");
}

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

// A peer's objective is checked before anything ranks by it: a kind, a window, a metric's name
// a program may report (no longer than 64 characters), an over_seeds mcsweep knows.
TEST(RecordsTest, AnObjectiveFromAPeerIsTakenOnlyWhenItIsOne) {
  Objective distance = ObjectiveOf(Objective::Kind::kMetric, "distance", true);
  distance.window = 20;
  distance = *WithOverSeeds(distance, "quantile(0.25)");
  wire::Objective w;
  ToWire(distance, &w);
  EXPECT_EQ(FromWire(w), distance);
  const auto with = [&](auto change) {
    wire::Objective bad = w;
    change(bad);
    return FromWire(bad).has_value();
  };
  EXPECT_FALSE(with([](wire::Objective& o) { o.set_kind("loss"); }));
  EXPECT_FALSE(with([](wire::Objective& o) { o.set_window(0); }));
  EXPECT_FALSE(with([](wire::Objective& o) { o.set_metric(""); }));
  EXPECT_FALSE(with([](wire::Objective& o) { o.set_metric(std::string(65, 'a')); }));
  EXPECT_FALSE(with([](wire::Objective& o) { o.set_metric("a b"); }));
  EXPECT_FALSE(with([](wire::Objective& o) { o.set_over_seeds("quantile(2)"); }));
  EXPECT_FALSE(with([](wire::Objective& o) { o.set_kind("reward"); }));  // a name without metric
  EXPECT_EQ(WithOverSeeds(Objective(), "quantile(-0)")->OverSeedsName(), "quantile(0)");
}

}  // namespace
}  // namespace mcsweep
