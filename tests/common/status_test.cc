#include "common/status.h"

#include <gtest/gtest.h>

namespace mcsweep {
namespace {

TEST(StatusTest, OkMapsToExitZero) {
  EXPECT_TRUE(Status::Ok().ok());
  EXPECT_EQ(Status::Ok().ExitCode(), 0);
}

TEST(StatusTest, BadInputMapsToExitTwoOtherFailuresToOne) {
  EXPECT_EQ(Status::InvalidArgument("x").ExitCode(), 2);
  EXPECT_EQ(Status::NotFound("no sweep 9").ExitCode(), 2);
  EXPECT_EQ(Status::IoError("x").ExitCode(), 1);
  EXPECT_EQ(Status::Unavailable("x").ExitCode(), 1);
}

TEST(StatusTest, WithContextPrefixesTheMessage) {
  const Status s = Status::InvalidArgument("bad").WithContext("sweep.yaml:3");
  EXPECT_EQ(s.message(), "sweep.yaml:3: bad");
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_TRUE(Status::Ok().WithContext("x").ok());
}

Status Fails() { return Status::NotFound("gone"); }
Status Propagates() {
  MCSWEEP_RETURN_IF_ERROR(Fails());
  return Status::Ok();
}

TEST(StatusTest, ReturnIfErrorPropagates) { EXPECT_EQ(Propagates().message(), "gone"); }

TEST(StatusOrTest, HoldsValueOrStatus) {
  StatusOr<int> v = 3;
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(*v, 3);
  StatusOr<int> e = Status::InvalidArgument("no");
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.status().message(), "no");
}

// A bug, not bad input: reading the value of an error aborts with its message, in Release too
// (the suite is built in Release).
TEST(StatusOrDeathTest, ValueOfAnErrorAbortsNamingTheError) {
  StatusOr<std::string> e = Status::NotFound("no sweep 9");
  EXPECT_DEATH((void)e.value(), "value of a StatusOr holding an error: no sweep 9");
  EXPECT_DEATH((void)e->size(), "no sweep 9");
  EXPECT_DEATH((void)*StatusOr<int>(Status::IoError("disk")), "disk");
}

}  // namespace
}  // namespace mcsweep
