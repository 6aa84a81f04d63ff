// The resource ledger stays bounded whatever peers report (issue
// "Reliability" finding 7: 200k fake pids grew the explainer by 90 MB and
// resources.csv without bound).
#include "explainer/resource_ledger.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace xgdrl::explainer {
namespace {

proto::ResourceReport Report(const std::string& role, uint32_t pid) {
  proto::ResourceReport r;
  r.set_role(role);
  r.set_pid(pid);
  r.set_cpu_percent(12.5);
  r.set_rss_bytes(1 << 20);
  return r;
}

uint64_t FileBytes(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<uint64_t>(st.st_size) : 0;
}

TEST(ResourceLedgerTest, CurrentRowsHistoryAndTheCsvAreBounded) {
  const std::string csv =
      ::testing::TempDir() + "/ledger_" + std::to_string(::getpid()) + ".csv";
  std::remove(csv.c_str());
  std::remove((csv + ".1").c_str());
  constexpr uint64_t kCsvLimit = 64 << 10;
  auto ledger = ResourceLedger::Open(csv, /*max_history=*/100, kCsvLimit);
  ASSERT_TRUE(ledger.ok()) << ledger.status();
  ASSERT_TRUE((*ledger)->Record(Report("learner", 1), 1.0).ok());
  const size_t fakes = 3 * ResourceLedger::kMaxProcesses;
  for (uint32_t pid = 100; pid < 100 + fakes; ++pid) {
    ASSERT_TRUE((*ledger)->Record(Report("actor", pid), 2.0).ok());
    // The real learner keeps reporting, so it is never the oldest.
    if (pid % 256 == 0) {
      ASSERT_TRUE((*ledger)->Record(Report("learner", 1), 3.0).ok());
    }
  }
  const proto::ResourcesReply reply = (*ledger)->Reply(true, 1000);
  EXPECT_EQ(static_cast<size_t>(reply.current_size()),
            ResourceLedger::kMaxProcesses);
  EXPECT_EQ(reply.history_size(), 100);
  bool learner_current = false;
  for (const proto::ResourceRow& row : reply.current()) {
    learner_current |= row.report().role() == "learner";
  }
  EXPECT_TRUE(learner_current);
  EXPECT_GT(reply.rows_total(), fakes);
  // Rotated: both files under the limit, the live one begins with a header.
  EXPECT_LE(FileBytes(csv), kCsvLimit);
  EXPECT_GT(FileBytes(csv + ".1"), kCsvLimit / 2);
  EXPECT_LE(FileBytes(csv + ".1"), kCsvLimit);
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, ResourceLedger::kCsvHeader);
  std::remove(csv.c_str());
  std::remove((csv + ".1").c_str());
}

// Each row says which host a process names and which address its report
// came from; a host that could break the CSV is refused.
TEST(ResourceLedgerTest, RowsCarryTheHostAndThePeerAddress) {
  const std::string csv = ::testing::TempDir() + "/ledger_host_" +
                          std::to_string(::getpid()) + ".csv";
  std::remove(csv.c_str());
  auto ledger = ResourceLedger::Open(csv);
  ASSERT_TRUE(ledger.ok()) << ledger.status();
  proto::ResourceReport actor = Report("actor", 7);
  actor.set_host("node-2.cluster");
  ASSERT_TRUE((*ledger)->Record(actor, 1.0, "10.77.0.2").ok());
  proto::ResourceReport bad = Report("actor", 8);
  bad.set_host("evil,1,2\n");
  EXPECT_EQ((*ledger)->Record(bad, 2.0, "10.77.0.2").code(),
            StatusCode::kInvalidArgument);
  const proto::ResourcesReply reply = (*ledger)->Reply(false, 0);
  ASSERT_EQ(reply.current_size(), 1);
  EXPECT_EQ(reply.current(0).report().host(), "node-2.cluster");
  EXPECT_EQ(reply.current(0).peer(), "10.77.0.2");
  std::ifstream in(csv);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_EQ(row.substr(row.size() - 25), ",node-2.cluster,10.77.0.2") << row;
  EXPECT_FALSE(std::getline(in, row));  // nothing of the refused one
  std::remove(csv.c_str());
}

}  // namespace
}  // namespace xgdrl::explainer
