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

}  // namespace
}  // namespace xgdrl::learner
