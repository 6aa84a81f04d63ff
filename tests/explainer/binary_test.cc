// The real xgdrl-explainer process: its own row in resources.csv (its pid,
// plausible figures), the client's answers and exit codes, and a clear
// non-zero exit when the service is down.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.h"
#include "tests/util/child_process.h"

namespace {

// Runs argv, returns (exit code, stdout + stderr).
std::pair<int, std::string> RunCommand(std::vector<std::string> args) {
  std::string command = "exec";
  for (const std::string& a : args) command += " '" + a + "'";
  xgdrl::testing::ChildProcess p({"/bin/sh", "-c", command + " 2>&1"});
  std::optional<std::string> out = p.ReadToEnd(std::chrono::seconds(60));
  const int code = p.Wait(10);
  return {code >= 128 ? -1 : code, out.value_or("")};
}

// xgdrl-explainer with no weights, on a free port, reporting its own
// resources every 0.1 s.
class ExplainerProcess {
 public:
  explicit ExplainerProcess(const std::string& run_dir)
      : process_({XGDRL_EXPLAINER_BIN, "--config",
                  "orchestration/configs/smoke.textproto", "--endpoint",
                  "tcp://127.0.0.1:*", "--weights", "none", "--run-dir",
                  run_dir, "--report-period", "0.1"}) {
    auto line =
        process_.ReadLineWith("listening on ", std::chrono::seconds(30));
    if (line) endpoint_ = xgdrl::testing::TokenAfter(*line, "listening on ");
    pid_ = process_.pid();
  }
  void Stop() { process_.Stop(SIGTERM, 30); }
  const std::string& endpoint() const { return endpoint_; }
  pid_t pid() const { return pid_; }

 private:
  xgdrl::testing::ChildProcess process_;
  std::string endpoint_;
  pid_t pid_ = 0;
};

TEST(ExplainerBinaryTest, LedgerClientAndServiceDown) {
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("xgdrl_explainer_bin_" + std::to_string(getpid())))
                              .string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ExplainerProcess explainer(dir);
  ASSERT_FALSE(explainer.endpoint().empty());
  const std::string pid = std::to_string(explainer.pid());

  // Poll the ledger through the client until the explainer's own reports
  // are in (every 0.1 s).
  std::string out;
  for (int i = 0; i < 100; ++i) {
    auto [code, text] =
        RunCommand({XGDRL_EXPLAIN_BIN, "resources", "--endpoint",
                    explainer.endpoint(), "--json", "--history"});
    ASSERT_EQ(code, 0) << text;
    out = text;
    if (text.find("\"pid\":" + pid) != std::string::npos) break;
  }
  EXPECT_NE(out.find("\"role\":\"explainer\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"pid\":" + pid), std::string::npos) << out;

  auto [why_code, why] = RunCommand({XGDRL_EXPLAIN_BIN, "why", "--actor", "1",
                                     "--endpoint", explainer.endpoint()});
  EXPECT_EQ(why_code, 1) << why;
  EXPECT_NE(why.find("unknown actor 1"), std::string::npos) << why;

  explainer.Stop();
  std::ifstream csv(dir + "/resources.csv");
  std::string line;
  std::getline(csv, line);
  int rows = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
    ASSERT_EQ(cells.size(), 11u) << line;
    EXPECT_FALSE(cells[9].empty()) << line;     // its host name
    EXPECT_EQ(cells[10], "127.0.0.1") << line;  // the address it came from
    EXPECT_EQ(cells[1], "explainer");
    EXPECT_EQ(cells[3], pid);
    const double rss = std::stod(cells[5]), vms = std::stod(cells[7]);
    EXPECT_GT(rss, 1 << 20);
    EXPECT_GE(vms, rss);
    EXPECT_GE(std::stod(cells[8]), 2);  // threads
    EXPECT_GE(std::stod(cells[4]), 0);  // cpu %
    ++rows;
  }
  EXPECT_GE(rows, 1);

  // The service is down now: exit code 2 and a message saying so.
  auto [down_code, down] =
      RunCommand({XGDRL_EXPLAIN_BIN, "why", "--actor", "1", "--endpoint",
                  explainer.endpoint(), "--timeout", "300"});
  EXPECT_EQ(down_code, 2) << down;
  EXPECT_NE(down.find("is xgdrl-explainer running"), std::string::npos) << down;
  std::filesystem::remove_all(dir);
}

}  // namespace
