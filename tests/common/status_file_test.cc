// Status files: fields round-trip in order, a rewrite replaces the whole
// file, and bad fields or files are refused.
#include "common/status_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

namespace xgdrl {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/xgdrl_status_file_" +
         std::to_string(::getpid()) + "_" + name;
}

TEST(StatusFileTest, FieldsRoundTripAndARewriteReplacesThemAll) {
  const std::string path = TempPath("ok");
  const StatusFields first = {{"state", "running"},
                              {"endpoint", "tcp://127.0.0.1:5550"},
                              {"note", "with spaces inside"}};
  ASSERT_TRUE(WriteStatusFile(path, first).ok());
  auto read = ReadStatusFile(path);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(*read, first);
  ASSERT_TRUE(WriteStatusFile(path, {{"state", "stopped"}}).ok());
  EXPECT_EQ(*ReadStatusFile(path), (StatusFields{{"state", "stopped"}}));
  std::remove(path.c_str());
}

TEST(StatusFileTest, BadFieldsAndFilesAreRefused) {
  const std::string path = TempPath("bad");
  EXPECT_EQ(WriteStatusFile(path, {{"two words", "x"}}).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteStatusFile(path, {{"", "x"}}).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteStatusFile(path, {{"key", "line\nbreak"}}).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadStatusFile(path).status().code(), StatusCode::kNotFound);
  std::ofstream(path) << "novalue\n";
  EXPECT_EQ(ReadStatusFile(path).status().code(), StatusCode::kDataLoss);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace xgdrl
