// The one table of status names, and what is made from it: SQL literals, the schema's CHECK,
// and the protocol's JobStatusCode that clients without the binary read the names from.
#include "common/job_status.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <string>

#include "proto/mcsweep.pb.h"

namespace mcsweep {
namespace {

TEST(JobStatusTest, EveryNameParsesBackAndTheSqlLiteralsQuoteIt) {
  for (const JobStatus s : kJobStatusesShown) {
    EXPECT_EQ(ParseJobStatus(JobStatusName(s)), s);
    EXPECT_EQ(SqlName(s), "'" + std::string(JobStatusName(s)) + "'");
  }
  EXPECT_EQ(SqlName(SweepStatus::kActive), "'active'");
  EXPECT_EQ(SqlNames({JobStatus::kStopped, JobStatus::kFailed}), "('stopped', 'failed')");
  EXPECT_EQ(SqlAllJobStatuses(),
            "('queued', 'running', 'paused', 'done', 'failed', 'cancelled', 'stopped')");
}

// The protocol's enum names the same statuses, in the order `status` shows them: a client that
// reads the names from it reads this table's.
TEST(JobStatusTest, TheProtocolsJobStatusCodeSpellsTheTablesNamesInTheShownOrder) {
  const google::protobuf::EnumDescriptor* codes = wire::JobStatusCode_descriptor();
  ASSERT_EQ(static_cast<size_t>(codes->value_count()), std::size(kJobStatusesShown));
  for (int i = 0; i < codes->value_count(); ++i) {
    std::string name = codes->value(i)->name().substr(4);  // after JOB_
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    EXPECT_EQ(name, JobStatusName(kJobStatusesShown[i])) << codes->value(i)->name();
    EXPECT_EQ(codes->value(i)->number(), i);
  }
}

}  // namespace
}  // namespace mcsweep
