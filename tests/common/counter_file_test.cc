// CounterFile: values written by a process are in the file after it is
// killed with SIGKILL; malformed files are refused.
#include "common/counter_file.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <string>

namespace xgdrl {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/xgdrl_counter_file_" +
         std::to_string(::getpid()) + "_" + name;
}

TEST(CounterFileTest, ValuesReadBackFromTheFile) {
  const std::string path = TempPath("plain");
  {
    auto counters = CounterFile::Create(path, 3);
    ASSERT_TRUE(counters.ok()) << counters.status();
    (*counters)->Set(0, 7);
    (*counters)->Set(2, uint64_t{1} << 40);
    EXPECT_EQ((*counters)->Get(2), uint64_t{1} << 40);
    auto live = ReadCounterFile(path);  // while the writer holds it
    ASSERT_TRUE(live.ok()) << live.status();
    EXPECT_EQ(*live, (std::vector<uint64_t>{7, 0, uint64_t{1} << 40}));
  }
  auto after = ReadCounterFile(path);
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(after->at(0), 7u);
  // Create truncates: a new writer starts from zeros.
  ASSERT_TRUE(CounterFile::Create(path, 2).ok());
  EXPECT_EQ(*ReadCounterFile(path), (std::vector<uint64_t>{0, 0}));
  std::remove(path.c_str());
}

// The reason the file exists: the accounting of a killed actor.
TEST(CounterFileTest, ValuesSurviveSigkillOfTheWriter) {
  const std::string path = TempPath("killed");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto counters = CounterFile::Create(path, 2);
    if (!counters.ok()) ::_exit(3);
    for (uint64_t i = 1; i <= 100000; ++i) (*counters)->Set(0, i);
    (*counters)->Set(1, 42);
    ::raise(SIGKILL);
    ::_exit(4);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << status;
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  auto values = ReadCounterFile(path);
  ASSERT_TRUE(values.ok()) << values.status();
  EXPECT_EQ(*values, (std::vector<uint64_t>{100000, 42}));
  std::remove(path.c_str());
}

TEST(CounterFileTest, MalformedFilesAndCountsAreRefused) {
  EXPECT_EQ(CounterFile::Create(TempPath("zero"), 0).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(CounterFile::Create(TempPath("huge"), CounterFile::kMaxCounters + 1)
                .status()
                .code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadCounterFile(TempPath("missing")).status().code(),
            StatusCode::kNotFound);
  const std::string path = TempPath("bad");
  std::ofstream(path) << "not a counter file at all";
  EXPECT_EQ(ReadCounterFile(path).status().code(), StatusCode::kDataLoss);
  // A valid file cut short.
  ASSERT_TRUE(CounterFile::Create(path, 4).ok());
  ASSERT_EQ(::truncate(path.c_str(), 8 * 5), 0);
  EXPECT_EQ(ReadCounterFile(path).status().code(), StatusCode::kDataLoss);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace xgdrl
