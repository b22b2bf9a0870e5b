// The real disk through the file interface: a whole write read back, replaced, bounded, and
// failures that name the file.
#include "common/file_system.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include "tests/testutil.h"

namespace mcsweep {
namespace {

TEST(FileSystemTest, AWriteReplacesTheFileAndReadsBackWhole) {
  test::TempDir dir;
  const std::string path = (dir.path() / "f").string();
  FileSystem& disk = RealFileSystem();
  const std::string big(100000, 'x');  // many reads of the 4 KiB chunk
  ASSERT_TRUE(disk.WriteFile(path, big).ok());
  ASSERT_TRUE(disk.WriteFile(path, "short").ok());  // truncated, not overlaid
  auto read = disk.ReadFile(path, 1 << 20);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(*read, "short");
  struct stat st;
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 077, 0u);  // private to its user
  ASSERT_TRUE(disk.WriteFile(path, big).ok());
  auto bounded = disk.ReadFile(path, 4096);
  ASSERT_FALSE(bounded.ok());
  EXPECT_EQ(bounded.status().code(), Status::Code::kInvalidArgument);
}

TEST(FileSystemTest, FailuresNameTheFileAndTheReason) {
  test::TempDir dir;
  const std::string missing = (dir.path() / "no" / "such").string();
  auto read = RealFileSystem().ReadFile(missing, 10);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), Status::Code::kIoError);
  EXPECT_NE(read.status().message().find(missing), std::string::npos);
  EXPECT_NE(read.status().message().find("No such file"), std::string::npos);
  const Status write = RealFileSystem().WriteFile(missing, "x");
  EXPECT_EQ(write.code(), Status::Code::kIoError);
  EXPECT_NE(write.message().find(missing), std::string::npos);
}

}  // namespace
}  // namespace mcsweep
