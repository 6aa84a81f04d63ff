#include "learner/metrics.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace xgdrl::learner {
namespace {

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A file begun by an older build (fewer trailing columns) is appended to
// with rows cut to its header, so it stays well-formed; a current file
// gets whole rows.
TEST(CsvFileTest, AppendingToAnOlderHeaderKeepsItsColumns) {
  const std::string path = ::testing::TempDir() + "/xgdrl_csv_" +
                           std::to_string(::getpid()) + ".csv";
  {
    std::ofstream out(path);
    out << "a,b\n1,2\n";
  }
  {
    CsvFile f;
    ASSERT_TRUE(f.Open(path, "a,b,c", /*append=*/true).ok());
    ASSERT_TRUE(f.WriteRow("3,4,5").ok());
    ASSERT_TRUE(f.Flush().ok());
  }
  EXPECT_EQ(Read(path), "a,b\n1,2\n3,4\n");
  {
    CsvFile f;
    ASSERT_TRUE(f.Open(path, "a,b", /*append=*/false).ok());
    ASSERT_TRUE(f.WriteRow("6,7").ok());
  }
  {
    CsvFile f;
    ASSERT_TRUE(f.Open(path, "a,b", /*append=*/true).ok());
    ASSERT_TRUE(f.WriteRow("8,9").ok());
  }
  EXPECT_EQ(Read(path), "a,b\n6,7\n8,9\n");
  std::remove(path.c_str());
}

// A learner killed after its checkpoint at 2 episodes had counted 4: the
// resumed one continues after episode 4, with their frames.
TEST(EpisodesAfterCheckpointTest, FindsTheEpisodesCountedSinceTheCheckpoint) {
  const std::string path = ::testing::TempDir() + "/xgdrl_episodes_" +
                           std::to_string(::getpid()) + ".csv";
  {
    std::ofstream out(path);
    out << "episode,actor,frames\n1,0,300\n2,1,330\n3,0,900\n4,1,120\n";
  }
  StatusOr<EpisodesAfter> after = EpisodesAfterCheckpoint(path, 2);
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(after->last_episode, 4u);
  EXPECT_EQ(after->frames, 1020u);
  after = EpisodesAfterCheckpoint(path, 4);
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->last_episode, 4u);
  EXPECT_EQ(after->frames, 0u);
  EXPECT_EQ(EpisodesAfterCheckpoint(path + ".missing", 7)->last_episode, 7u);
  {
    std::ofstream out(path, std::ios::app);
    out << "x5,0,1\n";
  }
  EXPECT_EQ(EpisodesAfterCheckpoint(path, 2).status().code(),
            StatusCode::kDataLoss);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace xgdrl::learner
