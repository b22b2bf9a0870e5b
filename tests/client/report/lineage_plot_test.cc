// The report's population-based training section: a line per member, a jump where one took
// another's state, and the count of those at each generation.
#include "client/report/lineage_plot.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/testutil.h"

namespace mcsweep {
namespace {

LineageStep Step(int64_t job, int64_t g, int64_t parent, double score) {
  LineageStep s;
  s.job_id = job;
  s.generation = g;
  s.episode = g * 50;
  s.member = job - 1;
  s.parent_job_id = parent;
  s.parent_member = parent == 0 ? -1 : parent - 1;
  s.params_json = "{}";
  s.score = score;
  return s;
}

using test::Count;

TEST(LineagePlotTest, EachMemberALineAndEachTakenStateCounted) {
  // Three members, one seed each: member 2 takes member 0's state at generation 1, member 1
  // takes member 0's at generation 2.
  const std::vector<LineageStep> lineage = {
      Step(1, 0, 0, NAN),  Step(2, 0, 0, NAN),  Step(3, 0, 0, NAN),
      Step(1, 1, 1, -150), Step(2, 1, 2, -200), Step(3, 1, 1, -400),
      Step(1, 2, 1, -140), Step(2, 2, 1, -300), Step(3, 2, 3, -160)};
  std::vector<JobResult> jobs(3);
  for (int i = 0; i < 3; ++i) {
    jobs[i].job_id = i + 1;
    jobs[i].episodes = 150;
    jobs[i].final_moving_average = -130.0 - i;
    jobs[i].scores = {jobs[i].final_moving_average};
  }
  const std::string html = LineageSection(lineage, jobs, Objective());
  EXPECT_NE(html.find("<h2>Population-based training</h2>"), std::string::npos);
  EXPECT_EQ(Count(html, "class=\"series\""), 3u) << html;
  for (const char* member : {"member 0", "member 1", "member 2"}) {
    EXPECT_NE(html.find(std::string("<title>") + member + "</title>"), std::string::npos) << member;
  }
  EXPECT_NE(html.find("3 members; members that took a better one's state: generation 1: 1, "
                      "generation 2: 1."),
            std::string::npos)
      << html;
  EXPECT_EQ(LineageSection({}, jobs, Objective()), "");
}

}  // namespace
}  // namespace mcsweep
