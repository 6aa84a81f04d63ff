#include "common/atomic_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <string>

namespace xgdrl {
namespace {

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

bool Exists(const std::string& path) {
  return ::access(path.c_str(), F_OK) == 0;
}

// Readers see the old file until Commit, the new one after; an abandoned
// write leaves the old file and no temporary behind.
TEST(AtomicFileTest, OldFileUntilCommitAndNothingLeftByAnAbandonedWrite) {
  const std::string path =
      ::testing::TempDir() + "/atomic_file_test_" + std::to_string(::getpid());
  ASSERT_TRUE(WriteFileAtomically(path, "old contents").ok());
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    auto file = AtomicFile::Create(path);
    ASSERT_TRUE(file.ok()) << file.status();
    ASSERT_TRUE((*file)->Append("new ", 4).ok());
    EXPECT_TRUE(Exists(tmp));
    EXPECT_EQ(Read(path), "old contents");
  }  // destroyed without Commit
  EXPECT_EQ(Read(path), "old contents");
  EXPECT_FALSE(Exists(tmp));

  auto file = AtomicFile::Create(path);
  ASSERT_TRUE(file.ok());
  ASSERT_TRUE((*file)->Append("new ", 4).ok());
  ASSERT_TRUE((*file)->Append("contents", 8).ok());
  // The running CRC is the CRC of everything appended.
  EXPECT_EQ((*file)->crc(), Crc32(std::string("new contents")));
  EXPECT_EQ((*file)->size(), 12u);
  ASSERT_TRUE((*file)->Commit().ok());
  EXPECT_EQ(Read(path), "new contents");
  EXPECT_FALSE(Exists(tmp));
  EXPECT_EQ((*file)->Commit().code(), StatusCode::kFailedPrecondition);
  ::unlink(path.c_str());
}

TEST(AtomicFileTest, Crc32IsTheIeeeCrcAndContinues) {
  EXPECT_EQ(Crc32(std::string("123456789")), 0xCBF43926u);
  const uint32_t first = Crc32("12345", 5);
  EXPECT_EQ(Crc32("6789", 4, first), 0xCBF43926u);
  EXPECT_EQ(Crc32(std::string()), 0u);
}

TEST(AtomicFileTest, AnUnwritableDirectoryIsUnavailable) {
  EXPECT_EQ(AtomicFile::Create("/nonexistent-dir/x").status().code(),
            StatusCode::kUnavailable);
}

}  // namespace
}  // namespace xgdrl
